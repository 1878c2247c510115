"""What the skills share: what the robot knows, and a recorder that runs phases and keeps the
trial's phase log and signals.

A skill only ever sees what a real robot would: the F/T signal and the joint state (through the
phases' logs: tool pose from the arm's kinematics, the compensated wrench), the nominal geometry
of the screw and the tool, and the noisy estimate of the head centre. Ground truth is for
scoring, after the fact, in :mod:`screwsim.trial`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import _validate as v
from .. import control as C
from .._native import core as _core
from ..kinematics import JOINT_VELOCITY_LIMITS
from ..scene import ToolSpec
from ..screws import ScrewSpec
from ..trial import PhaseRecord

UP = np.array([0.0, 0.0, 1.0])
JOINT7_LIMIT = 3.05433  # rad, the iiwa's A7 (+-175 deg; models/iiwa14.xml)


@dataclass(frozen=True)
class Knowledge:
    """What the robot is told about the task: the camera's estimate and the part's drawing.

    Made in one place, :meth:`screwsim.trial.TrialSetup.knowledge`, from the estimate and the
    nominal geometry only. The height of the head's top face is only an estimate here
    (``height_error``): the skills find the head by touch and measure its plane.

    Attributes:
        head_estimate: estimated centre of the head's top face in {w} (3,), m.
        axis: unit screw axis in {w}, pointing out of the hole (3,) (the substrate's normal).
        screw: nominal geometry of the screw (head radius, slot width and depth, pitch).
        tool: the screwdriver's geometry (blade width, thickness, edge radius).
        substrate: a point of the substrate's top face in {w} (3,), m, placed from the
            estimate by the drawing (nominal head height and premount gap); None if not needed.
        error_bound: the in-plane error bound of ``head_estimate`` (m), >= 0.
        height_error: the bound of its error along ``axis`` (m), >= 0.
        substrate_error: the bound of the substrate plane's error along ``axis`` (m), >= 0
            (the estimate's height error plus the premount gap's spread of half a pitch).
    """

    head_estimate: np.ndarray
    axis: np.ndarray
    screw: ScrewSpec
    tool: ToolSpec
    substrate: np.ndarray | None = None
    error_bound: float = 0.0
    height_error: float = 0.0
    substrate_error: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "head_estimate", v.vector("head_estimate", self.head_estimate, 3))
        a = v.vector("axis", self.axis, 3)
        n = np.linalg.norm(a)
        if not abs(n - 1.0) < 1e-6:
            raise ValueError(f"axis must be a unit vector, got norm {n}")
        object.__setattr__(self, "axis", a / n)
        if self.substrate is not None:
            object.__setattr__(self, "substrate", v.vector("substrate", self.substrate, 3))
        if not isinstance(self.screw, ScrewSpec):
            raise TypeError(f"screw must be a ScrewSpec, got {type(self.screw).__name__}")
        if not isinstance(self.tool, ToolSpec):
            raise TypeError(f"tool must be a ToolSpec, got {type(self.tool).__name__}")
        v.real("error_bound", self.error_bound, low=0.0, high=0.05)
        v.real("height_error", self.height_error, low=0.0, high=0.02)
        v.real("substrate_error", self.substrate_error, low=0.0, high=0.05)

    @property
    def corner(self) -> np.ndarray:
        """The blade's leading corner (the paper's tip point c) in the tip frame {t} (3,), m."""
        return np.array([self.tool.blade_width / 2 - self.tool.edge_radius, 0.0, 0.0])

    def horizontal(self, x: np.ndarray) -> np.ndarray:
        """The unit projection of x on the head plane."""
        h = x - (x @ self.axis) * self.axis
        return h / np.linalg.norm(h)

    def depth(self, p: np.ndarray) -> float:
        """How far the point p is below the *estimated* head plane, m (uncertain by
        ``height_error``: skills measure the plane by touch, see the mounting skill)."""
        return float((self.head_estimate - p) @ self.axis)


class SkillAbort(Exception):
    """A phase ended in a way the skill cannot recover from; ``failure`` labels it."""

    def __init__(self, failure: str, detail: str = ""):
        super().__init__(f"{failure}: {detail}" if detail else failure)
        self.failure = failure
        self.detail = detail


@dataclass
class Recorder:
    """Runs the phases of one trial on a runner with one shared controller state, keeps the
    phase records and the decimated signals, and turns a divergence, a joint limit or a joint
    speed beyond the iiwa's (``kinematics.JOINT_VELOCITY_LIMITS``) into a :class:`SkillAbort`.

    Signals (every ``decimation`` ticks): time, the compensated wrench in {w} about the control
    point (``wrench``), the control point's position (``tip``), joint angles (``q``), the screw's
    true pose (``screw_pos``, ``screw_quat``) and the control point's true position
    (``tip_true``) -- those two for scoring only -- and the phase index (``phase``).
    """

    runner: object
    decimation: int = 10
    joint_margin: float = 0.02
    time_limit: float = 60.0
    state: object = field(default_factory=C.new_state)
    phases: list = field(default_factory=list)
    last: C.PhaseResult | None = None
    # a test hook: called as before_phase(recorder, phase) before each phase runs (fault
    # injection: forces on bodies, model changes); None in normal use
    before_phase: object = None
    _chunks: list = field(default_factory=list)

    def run(self, phase: C.Phase, *, control_point=None, extra_monitors=()) -> C.PhaseResult:
        """Run one phase (adding the joint-limit monitor), record it, and return its result."""
        if control_point is not None:
            self.runner.control_point = control_point
        limit = _core.JointLimitMonitor(label="joint_limit", margin=self.joint_margin)
        speed = _core.JointVelocityMonitor(label="joint_velocity_limit",
                                           limits=JOINT_VELOCITY_LIMITS)
        ph = phase.replace(monitors=tuple(phase.monitors) + tuple(extra_monitors)
                           + (limit, speed))
        if self.before_phase is not None:
            self.before_phase(self, ph)
        res = C.run_phase(self.runner, ph, state=self.state)
        self.last = res
        o = res.outcome
        lg = res.log
        detail = o.detail
        if o.label == "joint_velocity_limit":
            over = np.abs(lg.qd[-1]) / JOINT_VELOCITY_LIMITS
            j = int(np.argmax(over))
            detail = (f"j{j + 1} at {over[j]:.3f} x its "
                      f"{math.degrees(JOINT_VELOCITY_LIMITS[j]):.0f} deg/s")
        self.phases.append(
            PhaseRecord(phase.label, o.t_start, o.t_end, o.reason, o.label, detail))
        idx = np.arange(0, len(lg), self.decimation)
        self._chunks.append((lg.data[idx], len(self.phases) - 1))
        if o.reason == "diverged":
            raise SkillAbort("diverged", o.detail)
        if o.label == "joint_limit":
            raise SkillAbort("joint_limit", f"in phase {phase.label}")
        if o.label == "joint_velocity_limit":
            raise SkillAbort("joint_velocity_limit", f"in phase {phase.label}: {detail}")
        if o.t_end > self.time_limit:
            raise SkillAbort("timeout", f"{o.t_end:.1f} s > {self.time_limit:.1f} s")
        return res

    def tare(self, ticks: int = 80) -> np.ndarray:
        """Zero the F/T signal on the last phase's final ``ticks`` ticks (the tool must have
        been still and free: no contact), as a real sensor is zeroed before contact work: the
        mean compensated wrench there joins the adapter's offset (a sensor bias or drift is
        constant in the sensor's frame). Returns the offset now in use, {a} (6,)."""
        F = self.last.log.F_ext_A[-ticks:].mean(axis=0)
        a = self.runner.adapter
        a.wrench_offset = a.wrench_offset + F
        return a.wrench_offset

    @property
    def time(self) -> float:
        return self.phases[-1].t_end if self.phases else 0.0

    @property
    def position(self) -> np.ndarray:
        """Control point position at the end of the last phase, {w} (3,)."""
        return self.last.log.p_WP[-1].copy()

    @property
    def rotation(self) -> np.ndarray:
        """Tool orientation R_WT at the end of the last phase (3, 3)."""
        return self.last.log.R_WP()[-1]

    def mean_wrench(self, ticks: int = 50) -> np.ndarray:
        """Mean compensated wrench (6,) in {w} about the control point over the last ticks."""
        return self.last.log.F_ext_P_W[-ticks:].mean(axis=0)

    def signals(self) -> dict[str, np.ndarray]:
        """The decimated signals of all phases so far (arrays with a common first axis)."""
        if not self._chunks:
            return {}
        data = np.concatenate([c for c, _ in self._chunks])
        phase = np.concatenate([np.full(len(c), i) for c, i in self._chunks])
        lg = C.Log(data)
        return {"time": lg.time, "wrench": lg.F_ext_P_W, "tip": lg.p_WP, "q": lg.q,
                "quat": lg.quat_WP, "screw_pos": lg.data[:, 41:44], "screw_quat": lg.data[:, 44:48],
                "tip_true": lg.p_WP_true, "contact_force_true": lg.F_contact_W_true,
                "phase": phase}
