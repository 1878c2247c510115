"""Task-space control phases: describe one, run it in the C++ runner, get its log as arrays.

A :class:`Phase` is one hybrid control law in a world-fixed task frame {f} (``TaskFrame``):
each of the six task axes ``(x, y, z, rx, ry, rz)`` of {f} is under ``"position"`` (paper
eq. 1), ``"impedance"`` (eq. 2-3), ``"force"`` (II-B.1) or ``"admittance"`` (III-B) control,
following a reference :class:`Motion` (constant-velocity lines and rotations with smooth
blends), with null-space joint-limit avoidance (III-C) and exit monitors. The maths is in
``cpp/include/screwsim/control/hybrid.hpp``; see ``docs/CONTROL.md``.

Consecutive phases of one trial share a :class:`~screwsim._core.HybridState` so the
integrators, the F/T filter and the last torque carry across: the switch is bumpless.

Example::

    scene = screwsim.build_scene()
    runner = screwsim._core.Runner(scene.model, scene.data)
    state = screwsim.control.new_state()
    slide = Phase(frame=TaskFrame.tool(R_WT, p), modes=("position",) * 2 + ("force",)
                  + ("position",) * 3, motion=Motion.line(direction=(1, 0, 0), distance=0.03,
                  speed=0.005), force=(0, 0, 1, 0, 0, 0), duration=7.0)
    result = run_phase(runner, slide, state=state)
    result.log.rho_F[:, 2]      # filtered normal force on the tool the controller saw, N

Units are SI; wrenches are [f; tau]; ``force`` entries are what the tool applies to its
surroundings along the axes of {f} (so pressing along a z that points into the part is +).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from numbers import Real

import numpy as np

from . import _validate as v
from ._native import core as _core

AXES = ("x", "y", "z", "rx", "ry", "rz")
MODES = ("position", "impedance", "force", "admittance")

_ORIENTATION = {
    "rotation_vector": _core.OrientationCoordinates.ROTATION_VECTOR,
    "euler_zyx": _core.OrientationCoordinates.EULER_ZYX,
}
_DYNAMICS = {
    "operational_space": _core.TaskDynamicsForm.OPERATIONAL_SPACE,
    "pseudoinverse": _core.TaskDynamicsForm.PSEUDOINVERSE,
}
_PROJECTOR = {
    "dynamically_consistent": _core.NullSpaceProjector.DYNAMICALLY_CONSISTENT,
    "pseudoinverse": _core.NullSpaceProjector.PSEUDOINVERSE,
}


def _axes(value) -> np.ndarray:
    """A scalar broadcast to (6,), else the array as given (C++ checks its shape)."""
    if isinstance(value, Real) and not isinstance(value, bool):
        return np.full(6, float(value))
    return np.asarray(value, dtype=float)


def _choice(name: str, value: str, table: dict):
    if value not in table:
        raise ValueError(f"{name} must be one of {sorted(table)}, got {value!r}")
    return table[value]


def _rotation(name: str, R) -> np.ndarray:
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3):
        raise ValueError(f"{name} must have shape (3, 3), got {R.shape}")
    if not np.all(np.isfinite(R)) or np.abs(R.T @ R - np.eye(3)).max() > 1e-9 \
            or np.linalg.det(R) < 0:
        raise ValueError(f"{name} must be a rotation matrix (orthonormal, det +1)")
    return R


# ---- frames ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class TaskFrame:
    """A world-fixed task frame {f}: orientation ``R_WF`` (3, 3) and origin ``p_WF`` (3,), m.

    The paper's frames are all of this kind: {w} (:meth:`world`), the screw frame {s} and hole
    frame {h} (from the estimated screw pose or a site, :meth:`from_site`), the contact frame
    {c} at an edge (:meth:`from_axes`) and the insertion frame {d} at the tip with the
    screwdriver's orientation (:meth:`at_control_point`: fixed where {p} is when the phase
    starts).
    """

    R_WF: np.ndarray = field(default_factory=lambda: np.eye(3))
    p_WF: np.ndarray = field(default_factory=lambda: np.zeros(3))
    name: str = "w"
    at_start: bool = False

    def __post_init__(self):
        object.__setattr__(self, "R_WF", _rotation("R_WF", self.R_WF))
        object.__setattr__(self, "p_WF", v.vector("p_WF", self.p_WF, 3))

    @classmethod
    def world(cls) -> TaskFrame:
        """{w}."""
        return cls()

    @classmethod
    def from_pose(cls, R_WF, p_WF, *, name: str = "f") -> TaskFrame:
        """A frame with orientation R_WF (3, 3) and origin p_WF (3,) in {w}."""
        return cls(R_WF=R_WF, p_WF=p_WF, name=name)

    @classmethod
    def from_axes(cls, *, x, z, origin, name: str = "c") -> TaskFrame:
        """A frame from its x and z axes in {w} (z is kept, x is orthogonalized), origin (3,)."""
        z = v.vector("z", z, 3)
        x = v.vector("x", x, 3)
        z = z / np.linalg.norm(z)
        x = x - (x @ z) * z
        if np.linalg.norm(x) < 1e-9:
            raise ValueError("x must not be parallel to z")
        x = x / np.linalg.norm(x)
        return cls(R_WF=np.column_stack([x, np.cross(z, x), z]), p_WF=origin, name=name)

    @classmethod
    def from_site(cls, model, data, site: str, *, name: str | None = None) -> TaskFrame:
        """The current pose of a site (e.g. ``"hole"`` for {h}); needs data's kinematics."""
        sid = model.site(site).id
        return cls(R_WF=data.site_xmat[sid].reshape(3, 3).copy(), p_WF=data.site_xpos[sid].copy(),
                   name=site if name is None else name)

    @classmethod
    def at_control_point(cls, *, name: str = "d") -> TaskFrame:
        """{d}: the pose of the control point {p} when the phase starts (paper II-C)."""
        return cls(name=name, at_start=True)


# ---- reference motions -----------------------------------------------------------------------

@dataclass(frozen=True)
class Motion:
    """Reference motion of a phase in its frame {f} (``trajectory.hpp``).

    ``p_ref(t) = p_0 + s(t) dp``, ``R_ref(t) = exp([s(t) dr]x) R_0`` with ``s`` going 0 -> 1
    over ``duration`` at constant speed between smoothstep blends of ``blend`` seconds.
    ``(p_0, R_0)`` is the pose of {p} at the phase start, or ``start = (p_0_F, R_0_F)``, moved by
    ``offset`` (6,) = [m; rotation vector rad] in {f} (e.g. an impedance equilibrium below a
    surface).
    """

    dp: np.ndarray = field(default_factory=lambda: np.zeros(3))
    dr: np.ndarray = field(default_factory=lambda: np.zeros(3))
    duration: float = 0.0
    blend: float = 0.0
    offset: np.ndarray = field(default_factory=lambda: np.zeros(6))
    start: tuple | None = None

    def __post_init__(self):
        object.__setattr__(self, "dp", v.vector("dp", self.dp, 3))
        object.__setattr__(self, "dr", v.vector("dr", self.dr, 3))
        object.__setattr__(self, "offset", v.vector("offset", self.offset, 6))
        v.real("duration", self.duration, low=0.0)
        v.real("blend", self.blend, low=0.0, high=self.duration / 2)
        if self.start is not None:
            p0, R0 = self.start
            object.__setattr__(self, "start", (v.vector("start[0]", p0, 3),
                                               _rotation("start[1]", R0)))

    @classmethod
    def hold(cls, *, offset=(0, 0, 0, 0, 0, 0)) -> Motion:
        """Stay at the start pose (moved by ``offset``)."""
        return cls(offset=offset)

    @classmethod
    def line(cls, *, direction, distance: float, speed: float, blend: float = 0.1,
             offset=(0, 0, 0, 0, 0, 0)) -> Motion:
        """A straight line of ``distance`` (m) along ``direction`` (3,) in {f} at ``speed``
        (m/s), with velocity blends of ``blend`` (s) at both ends; duration distance/speed +
        blend."""
        d = v.vector("direction", direction, 3)
        n = np.linalg.norm(d)
        if n == 0:
            raise ValueError("direction must be non-zero")
        distance = v.positive("distance", distance)
        speed = v.positive("speed", speed)
        blend = v.real("blend", blend, low=0.0)
        T = distance / speed + blend
        return cls(dp=d / n * distance, duration=T, blend=blend, offset=offset)

    @classmethod
    def rotation(cls, *, axis, angle: float, speed: float, blend: float = 0.2,
                 offset=(0, 0, 0, 0, 0, 0)) -> Motion:
        """A rotation by ``angle`` (rad, any sign) about ``axis`` (3,) of {f} through the control
        point at angular ``speed`` (rad/s), blends of ``blend`` (s)."""
        a = v.vector("axis", axis, 3)
        n = np.linalg.norm(a)
        if n == 0:
            raise ValueError("axis must be non-zero")
        angle = v.real("angle", angle)
        speed = v.positive("speed", speed)
        blend = v.real("blend", blend, low=0.0)
        T = abs(angle) / speed + blend
        return cls(dr=a / n * angle, duration=T, blend=blend, offset=offset)

    @property
    def speed(self) -> float:
        """Peak linear speed (m/s)."""
        return 0.0 if self.duration == 0 else float(np.linalg.norm(self.dp)) / (
            self.duration - self.blend)


# ---- gains (paper values as defaults) -------------------------------------------------------

@dataclass(frozen=True)
class PositionGains:
    """PID pose servo, eq. (1): acceleration gains kp (1/s^2), kv (1/s), ki (1/s^3); scalars or
    (6,). ``integral_limit`` bounds |int e dt| (m s, rad s)."""

    kp: object = 400.0
    kv: object = 35.0
    ki: object = 500.0
    integral_limit: object = math.inf


@dataclass(frozen=True)
class ImpedanceGains:
    """Impedance, eq. (2): m_o (kg), k_d (N s/m), k_s (N/m); scalars or (6,)."""

    m_o: object = 10.0
    k_d: object = 200.0
    k_s: object = 50.0


@dataclass(frozen=True)
class ForceGains:
    """Force servo, II-B.1: f_cmd = f_d + kp f_e + ki int f_e; kv (1/s) damps motion along the
    force axes (not in the paper, which sets the axis' acceleration to 0). Scalars or (6,)."""

    ki: object = 0.5
    kp: object = 0.0
    kv: object = 20.0
    integral_limit: object = math.inf


@dataclass(frozen=True)
class AdmittanceGains:
    """Admittance, III-B: M_o (kg), K_d (N s/m), K_s (N/m); scalars or (6,)."""

    M_o: object = 10.0
    K_d: object = 4000.0
    K_s: object = 100.0


@dataclass(frozen=True)
class NullSpace:
    """Null-space joint-limit avoidance, III-C: tau_null = P (-grad V - d qd),
    V = k sum (q - q_mid)^2. ``posture=False`` keeps only the damping. ``projector``:
    ``"dynamically_consistent"`` (no task leak) or ``"pseudoinverse"`` (the paper's I - J^+ J)."""

    posture: bool = True
    k: float = 10.0
    d: float = 2.0
    projector: str = "dynamically_consistent"


# ---- phases ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class Phase:
    """One control phase: frame, per-axis modes, reference, gains, exit monitors, duration.

    Attributes:
        frame: the task frame {f}.
        modes: 6 of ``"position"``, ``"impedance"``, ``"force"``, ``"admittance"`` for the axes
            (x, y, z, rx, ry, rz) of {f}.
        motion: the reference (position/admittance reference, impedance equilibrium).
        force: (6,) f_d on force axes (N, N m), applied by the tool, in {f}.
        force_ramp: s; f_d ramps from the applied force at the phase start (0: a step).
        duration: s; the phase ends after it unless a monitor ends it first.
        monitors: ``screwsim._core.Monitor`` objects (first to trigger ends the phase).
        orientation: ``"rotation_vector"`` (default) or ``"euler_zyx"`` (the paper's state).
        dynamics: ``"operational_space"`` (default) or ``"pseudoinverse"`` (paper eq. 1).
        wrench_feedforward: (6,) bools: the paper's -J^T rho term on non-force axes.
        force_filter_hz: cut-off of the first-order F/T filter the laws see (0: raw).
        screw_pitch: m per turn; couples z to the rotation about z (eq. 4); 0 off.
        decouple_force_axes: the motion axes' accelerations cancel what the force axes'
            net wrench gives them through the arm's coupled task-space inertia. Off (default):
            the paper's law, under which a force axis moving in free space drags the others
            (on the iiwa ~1 mm sideways per 2 mm travelled on impedance axes).
        admittance_uses_estimate: admittance axes yield to the ``estimate`` given to
            :func:`run_phase` (a modelled wrench) instead of the F/T reading.
        blend_time: s over which the torque jump at the phase start is blended away (0 off).
        reset_integrals: start the PID, force and admittance integrals at zero instead of
            carrying them over from the previous phase (e.g. after a fast free-space move whose
            tracking lag they hold).
        saturate: clamp torques to the actuator limits.
        label: a name for logs.
    """

    frame: TaskFrame = field(default_factory=TaskFrame.world)
    modes: tuple = ("position",) * 6
    motion: Motion = field(default_factory=Motion.hold)
    force: object = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    force_ramp: float = 0.0
    duration: float = 1.0
    monitors: tuple = ()
    position: PositionGains = field(default_factory=PositionGains)
    impedance: ImpedanceGains = field(default_factory=ImpedanceGains)
    force_gains: ForceGains = field(default_factory=ForceGains)
    admittance: AdmittanceGains = field(default_factory=AdmittanceGains)
    null_space: NullSpace = field(default_factory=NullSpace)
    orientation: str = "rotation_vector"
    dynamics: str = "operational_space"
    wrench_feedforward: object = (True,) * 6
    force_filter_hz: float = 20.0
    screw_pitch: float = 0.0
    decouple_force_axes: bool = False
    admittance_uses_estimate: bool = False
    blend_time: float = 0.02
    reset_integrals: bool = False
    saturate: bool = True
    label: str = "phase"

    def __post_init__(self):
        object.__setattr__(self, "modes", tuple(self.modes))
        object.__setattr__(self, "monitors", tuple(self.monitors))
        v.positive("duration", self.duration)
        for m in self.monitors:
            if not isinstance(m, _core.Monitor):
                raise TypeError(f"monitors must be screwsim._core.Monitor objects, got "
                                f"{type(m).__name__}")
        # build once to validate everything with the C++ messages
        self.params().validate()
        self.trajectory().validate()

    def params(self) -> _core.HybridParams:
        """The C++ parameters of this phase."""
        p = _core.HybridParams()
        p.R_WF = self.frame.R_WF
        p.p_WF = self.frame.p_WF
        p.frame_at_control_point = self.frame.at_start
        p.modes = list(self.modes)
        p.orientation = _choice("orientation", self.orientation, _ORIENTATION)
        p.dynamics = _choice("dynamics", self.dynamics, _DYNAMICS)
        g = p.position
        g.kp, g.kv, g.ki = _axes(self.position.kp), _axes(self.position.kv), _axes(self.position.ki)
        g.integral_limit = _axes(self.position.integral_limit)
        p.position = g
        g = p.impedance
        g.m_o, g.k_d, g.k_s = (_axes(self.impedance.m_o), _axes(self.impedance.k_d),
                               _axes(self.impedance.k_s))
        p.impedance = g
        g = p.force
        g.ki, g.kp, g.kv = (_axes(self.force_gains.ki), _axes(self.force_gains.kp),
                            _axes(self.force_gains.kv))
        g.integral_limit = _axes(self.force_gains.integral_limit)
        p.force = g
        g = p.admittance
        g.M_o, g.K_d, g.K_s = (_axes(self.admittance.M_o), _axes(self.admittance.K_d),
                               _axes(self.admittance.K_s))
        p.admittance = g
        ns = p.null_space
        ns.posture = bool(self.null_space.posture)
        ns.k = v.real("null_space.k", self.null_space.k)
        ns.d = v.real("null_space.d", self.null_space.d)
        ns.projector = _choice("null_space.projector", self.null_space.projector, _PROJECTOR)
        p.null_space = ns
        ff = self.wrench_feedforward
        p.wrench_feedforward = np.asarray(ff, dtype=float) if not isinstance(ff, bool) \
            else np.full(6, float(ff))
        p.force_filter_hz = v.real("force_filter_hz", self.force_filter_hz)
        p.screw_pitch = v.real("screw_pitch", self.screw_pitch)
        p.decouple_force_axes = bool(self.decouple_force_axes)
        p.admittance_uses_estimate = bool(self.admittance_uses_estimate)
        p.blend_time = v.real("blend_time", self.blend_time)
        p.reset_integrals = bool(self.reset_integrals)
        p.saturate = bool(self.saturate)
        return p

    def trajectory(self) -> _core.TaskTrajectory:
        """The C++ reference of this phase."""
        t = _core.TaskTrajectory()
        m = self.motion
        if m.start is not None:
            t.start_given = True
            t.p_0_F, t.R_0_F = m.start
        t.offset = m.offset
        t.dp_F = m.dp
        t.dr_F = m.dr
        t.duration = m.duration
        t.blend = m.blend
        t.force = _axes(self.force)
        t.force_ramp = v.real("force_ramp", self.force_ramp)
        return t

    def controller(self, *, state=None, estimate=None) -> _core.HybridController:
        """A C++ controller for this phase sharing ``state`` (a new one if None)."""
        return _core.HybridController(params=self.params(), trajectory=self.trajectory(),
                                      state=state, estimate=estimate)

    def replace(self, **changes) -> Phase:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def virtual_wall(cls, frame: TaskFrame, **kwargs) -> Phase:
        """Paper II-B.2: impedance on the translations of the contact frame {c} (equilibrium:
        where the phase starts), orientation under position control."""
        kwargs.setdefault("label", "virtual_wall")
        return cls(frame=frame, modes=("impedance",) * 3 + ("position",) * 3, **kwargs)


def new_state() -> _core.HybridState:
    """Per-trial controller state, to share between the phases of one trial."""
    return _core.HybridState()


# ---- exit monitors ---------------------------------------------------------------------------

_SIGNALS = {"sensor": _core.WrenchSignal.SENSOR, "world": _core.WrenchSignal.CONTROL_POINT_WORLD}


def wrench_above(component: int, threshold: float, *, signal: str = "world", hold_ticks: int = 1,
                 label: str = "wrench_above") -> _core.Monitor:
    """Ends a phase when the raw external wrench component (0..5; -1 |force|, -2 |torque|) is
    above ``threshold`` (N, N m) for ``hold_ticks`` ticks. ``signal``: ``"world"`` (F_ext_P_W,
    {w} about {p}) or ``"sensor"`` (rho_a in {a})."""
    return _core.WrenchThresholdMonitor(label=label, signal=_choice("signal", signal, _SIGNALS),
                                        component=v.integer("component", component, low=-2, high=5),
                                        threshold=v.real("threshold", threshold), above=True,
                                        hold_ticks=v.integer("hold_ticks", hold_ticks, low=1))


def wrench_below(component: int, threshold: float, *, signal: str = "world", hold_ticks: int = 1,
                 label: str = "wrench_below") -> _core.Monitor:
    """Like :func:`wrench_above`, for a component below ``threshold`` (e.g. contact lost)."""
    return _core.WrenchThresholdMonitor(label=label, signal=_choice("signal", signal, _SIGNALS),
                                        component=v.integer("component", component, low=-2, high=5),
                                        threshold=v.real("threshold", threshold), above=False,
                                        hold_ticks=v.integer("hold_ticks", hold_ticks, low=1))


def joint_limit(margin: float, *, label: str = "joint_limit") -> _core.Monitor:
    """Ends a phase when a joint comes within ``margin`` (rad) of a limit."""
    return _core.JointLimitMonitor(label=label, margin=v.real("margin", margin, low=0.0))


def travelled(distance: float, *, direction=(0.0, 0.0, 0.0), label: str = "travelled") -> _core.Monitor:
    """Ends a phase when {p} has moved ``distance`` (m) from its start, along ``direction`` (3,)
    in {w} (zero: in any direction)."""
    return _core.TravelMonitor(label=label, direction=v.vector("direction", direction, 3),
                               distance=v.positive("distance", distance))


# ---- logs ------------------------------------------------------------------------------------

class Log:
    """A phase's log (``Runner.log``) as arrays; one row per logged tick.

    Attributes (n = rows): ``time`` (n,) s; ``q``, ``qd``, ``tau`` (n, 7); ``p_WP`` (n, 3) m;
    ``quat_WP`` (n, 4) w x y z; ``F_ext_A`` (n, 6) rho_a in {a} (raw); ``F_ext_P_W`` (n, 6) in
    {w} about {p} (raw); ``aux`` (n, 8); for hybrid phases ``rho_F`` (n, 6) = the filtered wrench
    on the tool in {f} that the force loops saw, ``position_error`` (n,) m and
    ``orientation_error`` (n,) rad; ``F_ext_A_true`` (n, 6) and ``p_WP_true`` (n, 3): rho_a and
    p_WP with perfect sensors (truth, for scoring; see screwsim.sensor); ``F_contact_W_true``
    (n, 3) the contacts' force on the tool in {w} (truth). ``log["q3"]`` gives any
    column of ``LOG_COLUMNS``.
    """

    def __init__(self, data: np.ndarray, columns=None):
        self.data = np.asarray(data)
        self.columns = tuple(_core.LOG_COLUMNS if columns is None else columns)
        if self.data.ndim != 2 or self.data.shape[1] != len(self.columns):
            raise ValueError(f"data must have shape (rows, {len(self.columns)}), "
                             f"got {self.data.shape}")
        self._index = {c: i for i, c in enumerate(self.columns)}

    def __len__(self) -> int:
        return self.data.shape[0]

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self._index:
            raise KeyError(f"no log column {name!r}; columns: {self.columns}")
        return self.data[:, self._index[name]]

    def _block(self, first: str, n: int) -> np.ndarray:
        i = self._index[first]
        return self.data[:, i:i + n]

    @property
    def F_contact_W_true(self) -> np.ndarray:
        """(n, 3) the contacts' force on the tool in {w} (N), from the simulator's contacts and
        the friction plugin (truth, for scoring only)."""
        return self._block("Fc_true_fx", 3)

    time = property(lambda self: self["time"])
    q = property(lambda self: self._block("q1", 7))
    qd = property(lambda self: self._block("qd1", 7))
    tau = property(lambda self: self._block("tau1", 7))
    p_WP = property(lambda self: self._block("p_x", 3))
    quat_WP = property(lambda self: self._block("quat_w", 4))
    F_ext_A = property(lambda self: self._block("Fa_fx", 6))
    F_ext_P_W = property(lambda self: self._block("Fw_fx", 6))
    aux = property(lambda self: self._block("aux0", 8))
    F_ext_A_true = property(lambda self: self._block("Fa_true_fx", 6))  # perfect sensor (truth)
    p_WP_true = property(lambda self: self._block("p_true_x", 3))       # perfect encoders (truth)
    rho_F = property(lambda self: self._block("aux0", 6))
    position_error = property(lambda self: self["aux6"])
    orientation_error = property(lambda self: self["aux7"])

    def R_WP(self) -> np.ndarray:
        """Orientation of {p} per row, shape (n, 3, 3)."""
        w, x, y, z = self.quat_WP.T
        return np.stack([
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ], -2)


@dataclass
class PhaseResult:
    """What :func:`run_phase` returns: the outcome, the log, the phase and its controller, and
    the frame {f} and reference start pose the phase used (a snapshot: the shared state moves on
    with the next phase)."""

    phase: Phase
    outcome: object
    log: Log
    controller: _core.HybridController
    R_WF: np.ndarray = field(default=None)
    p_WF: np.ndarray = field(default=None)
    p_0_F: np.ndarray = field(default=None)
    R_0_F: np.ndarray = field(default=None)

    def __post_init__(self):
        st = self.controller.state
        for name in ("R_WF", "p_WF", "p_0_F", "R_0_F"):
            if getattr(self, name) is None:
                setattr(self, name, getattr(st, name))

    def reference_W(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Reference pose in {w} at phase times t (n,), s: (p (n, 3) m, R (n, 3, 3))."""
        m = self.phase.motion
        ps, Rs = [], []
        for ti in np.atleast_1d(np.asarray(t, dtype=float)):
            s = _core.time_scaling(float(ti), m.duration, m.blend)[0]
            p_F = self.p_0_F + s * m.dp
            R_F = _core.rotation_exp(s * m.dr) @ self.R_0_F
            ps.append(self.R_WF @ p_F + self.p_WF)
            Rs.append(self.R_WF @ R_F)
        return np.array(ps), np.array(Rs)


def run_phase(runner, phase: Phase, *, state=None, estimate=None, log_every: int = 1,
              duration: float | None = None) -> PhaseResult:
    """Run one phase on ``runner`` (``screwsim._core.Runner``) in C++, the GIL released.

    Args:
        runner: the runner holding the scene's model and data.
        phase: the phase.
        state: a :func:`new_state` shared with the trial's other phases (None: a fresh one, no
            carry-over).
        estimate: a ``screwsim._core.WrenchEstimate`` for admittance axes (kept alive here).
        log_every: log one row every this many ticks.
        duration: override ``phase.duration`` (s).

    Returns:
        A :class:`PhaseResult`; ``result.outcome.label`` says why the phase ended.
    """
    v.integer("log_every", log_every, low=1)
    ctl = phase.controller(state=state, estimate=estimate)
    T = phase.duration if duration is None else v.positive("duration", duration)
    outcome = runner.run(controller=ctl, monitors=list(phase.monitors), duration=T,
                         log_every=log_every)
    return PhaseResult(phase=phase, outcome=outcome, log=Log(runner.log), controller=ctl)
