"""Driving the screw (paper III-B, III-C, IV-A): torquing strokes, the ratchet, run to seat.

From the F/T signal, the arm's kinematics and the nominal geometry only (see :mod:`.base`).

One **stroke** turns the screw about the hole's axis under position control (theta(t) = w t),
with admittance (paper III-B: M_o, K_d, K_s) on the four tangential axes (the two translations
across the axis and the two tilts) driven by the F/T wrench, so the tool yields to the screw
instead of forcing it off the hole's axis, the axial force held at ``axial_force`` (force
servo, its reference slaved to the rotation by the pitch: eq. 4) and null-space joint-limit
avoidance on (III-C). A stroke ends when it has turned its planned angle or when
a joint comes within ``joint_margin`` of a limit.

The **ratchet** (IV-A): lift the blade clear of the slot, turn the wrist back by pi (the slot
is symmetric, so after any multiple of pi the blade lines up with it again: the drive's
orientation is known), lower the blade back in, press and turn until the torque is felt. The
first stroke is planned so that every later one can use a full pi of joint 7's range (the
paper used 4 pi / 5).

**Run to seat**: the head's seating is seen in the torque–angle signal: the running torque
(thread friction) is a few mN m; when the head meets the substrate the bearing friction
joins it and, once the thread's free play is taken up, the clamp load makes the torque climb
steeply. Past ``snug_torque`` the screw is snug; the skill then turns slowly to
``target_torque`` and stops. Because the clamped screw's axial mode is the thread's stiffness
at the clamp load, the physics step is refined to ``fine_timestep`` once the head is within
``fine_gap`` of the substrate (the skill knows the substrate's plane and the screw's nominal
head height).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import _validate as v
from .. import control as C
from .._native import core as _core
from .base import JOINT7_LIMIT, Knowledge, Recorder, SkillAbort


#: Upper bounds of DriveParams' positive fields, where a larger value makes no physical sense
#: for an iiwa turning a hand screwdriver: forces within what the arm may press on a part
#: (N), torques within joint 7's 40 N m rating, turning speeds within joint 7's 135 deg/s
#: (2.35 rad/s: the tool turns on it), speeds within 0.1 m/s, angles within a turn, lengths
#: within 20 mm.
_DRIVE_BOUNDS = {
    "axial_force": 200.0, "speed": 2.35, "stroke": 2 * math.pi, "joint_margin": 1.0,
    "lift": 0.02, "reset_speed": 2.35, "seat_torque": 1.0, "snug_torque": 40.0,
    "target_torque": 40.0, "tighten_speed": 2.35, "fine_gap": 0.02,
    "locate_angle": 2 * math.pi, "locate_speed": 2.35, "land_speed": 0.1,
    "realign_angle": math.pi, "realign_lift": 0.02, "realign_force": 50.0,
}


@dataclass(frozen=True)
class DriveParams:
    """Parameters of the driving skill (SI units).

    Attributes:
        axial_force: force pressing the blade along the screw axis while torquing (N); paper 5.
        speed: rotation speed of a stroke (rad/s): 2.2, 93 % of the 2.36 rad/s (135 deg/s)
            that joint 7, which turns the tool, may reach (kinematics.JOINT_VELOCITY_LIMITS);
            the measured joint speeds peak below 95.5 % of their limits over seeds 0-19.
        stroke: the longest stroke (rad); after the first, strokes are pi: the wrist turns back
            by pi between them.
        joint_margin: a stroke ends when a joint comes this close to a limit (rad).
        lift: how far the blade is lifted out of the slot between strokes (m, above its floor).
        reset_speed: speed of the wrist's return (rad/s), within joint 7's limit likewise.
        admittance: the tangential axes' admittance (paper III-B: M_o 10, K_d 4000, K_s 100),
            for every torquing phase but the strokes (engaging, relaxing, tightening).
        stroke_admittance: the admittance during strokes: the paper's on the tilts, much
            softer on the two translations across the axis (M_o 1 kg, K_d 8 N s/m, K_s
            15 N/m). The blade turns the screw through the slot's walls, and a stroke turns
            about the control point, which is on the screw's axis only as well as
            ``locate_axis`` found it (tens of micrometres): the blade's centre then drifts
            across the slot, and with the paper's K_d the admittance cannot follow the drift
            (that would take K_d x drift speed, ~1 N at 3 rad/s). One wall alone then carries
            the torque, and its push, torque / blade half-width (~0.5 N), is the tangential
            force the sensor reads. Soft across, the blade follows and stays on both walls (a
            couple, no net force): median largest tangential force 0.02 N instead of 0.65 N
            over the paper protocol (docs/CONTROL.md, benchmarks/study_tangential.py).
        force_gains: the axial force servo's gains. The axial damping kv (1/s) must be well
            above the library's default 20: pressed on the screw, the arm's ~7 kg along the
            axis sits on the thread's ~1e6 N/m, a 60 Hz mode that kv = 20 leaves ringing
            between 0 and 95 N (measured); kv 100, ki 5 hold 5 N within ~1 % (seen signal).
        engage_force_gains: the axial servo's gains while the blade settles on the slot
            floor: the first press and, after each return, the engaging turn until the blade
            bears on the walls. 2.5 times the axial damping (kv 250) settles the landing's
            bounce (0.1-26 N at 1 kHz) before the stroke starts (steady torquing inside
            5 +- 0.02 N in 19 of 20 drive trials, 13 with kv 100), and on the first press it
            slows the blade's fall onto the floor to 3.5 mm/s, the filtered axial force at
            most 6-7 N (kv 100: 5.3 mm/s and 18-24 N; in drive seed 36 the blade went through
            the slot floor and the trial diverged; docs/CONTROL.md).
        stroke_force_gains: the axial servo's gains during strokes (default the same as
            ``force_gains``; kv 150 was measured too, docs/CONTROL.md).
        seat_torque: axial torque that confirms the blade is back in the slot (N m).
        snug_torque: axial torque past which the head is seated and the screw snug (N m).
        target_torque: final tightening torque (N m): 0.5 N m, a firm tightening by hand for a
            slotted M10 cheese head with a screwdriver (the clamp load, ~250 N, stays well
            inside the thread model's 761 N).
        tighten_speed: rotation speed from snug to the target torque (rad/s).
        fine_timestep: physics step for seating and the final tightening (s).
        fine_gap: refine the step when the head seems this close to the substrate (m). The
            substrate's plane is known to ``Driver.substrate_error`` only (half a pitch of
            premount gap once the head's top is touched), so the head may be seated before the
            step is refined: the snug torque refines it then.
        max_strokes: give up after this many strokes (a jammed screw).
        land_speed: speed of the blade's last millimetre onto the slot floor (m/s).
        locate_angle, locate_speed: the slow turn that finds the screw's axis (rad, rad/s).
        realign_offsets: where, across the blade, the reinsertion looks for the slot in turn
            (m from where the blade came down).
        realign_angle: each try sweeps the yaw from this far ahead to this far back (rad); a
            last one, on the axis, twice as far.
        realign_lift: how far the blade is lifted off the head between tries (m).
        realign_force: the force pressing the blade on the head while it sweeps (N).
    """

    axial_force: float = 5.0
    speed: float = 2.2
    stroke: float = 5.5
    joint_margin: float = 0.15
    lift: float = 1.0e-3
    reset_speed: float = 2.2
    admittance: C.AdmittanceGains = field(default_factory=C.AdmittanceGains)
    stroke_admittance: C.AdmittanceGains = field(default_factory=lambda: C.AdmittanceGains(
        M_o=(1.0, 1.0, 10.0, 10.0, 10.0, 10.0), K_d=(8.0, 8.0, 4000.0, 4000.0, 4000.0, 4000.0),
        K_s=(15.0, 15.0, 100.0, 100.0, 100.0, 100.0)))
    force_gains: C.ForceGains = field(default_factory=lambda: C.ForceGains(ki=5.0, kv=100.0))
    engage_force_gains: C.ForceGains = field(
        default_factory=lambda: C.ForceGains(ki=5.0, kv=250.0))
    stroke_force_gains: C.ForceGains = field(
        default_factory=lambda: C.ForceGains(ki=5.0, kv=100.0))
    seat_torque: float = 1.0e-3
    snug_torque: float = 0.03
    target_torque: float = 0.5
    tighten_speed: float = 0.6
    fine_timestep: float = 2.5e-4
    fine_gap: float = 0.6e-3
    max_strokes: int = 30
    land_speed: float = 3.0e-3
    locate_angle: float = 1.0
    locate_speed: float = 0.5
    realign_offsets: tuple = (0.0, 0.25e-3, -0.25e-3, 0.5e-3, -0.5e-3)
    realign_angle: float = 0.15
    realign_lift: float = 0.3e-3
    realign_force: float = 0.5

    def __post_init__(self):
        for name, high in _DRIVE_BOUNDS.items():
            v.real(name, getattr(self, name), low=0.0, low_open=True, high=high)
        v.real("fine_timestep", self.fine_timestep, low=1e-5, high=1e-3)  # as SceneConfig's
        v.integer("max_strokes", self.max_strokes, low=1, high=1000)
        try:
            offs = tuple(float(x) for x in self.realign_offsets)
        except (TypeError, ValueError):
            raise TypeError(f"realign_offsets must be a sequence of offsets (m), got "
                            f"{type(self.realign_offsets).__name__}") from None
        if not offs or not all(math.isfinite(x) and abs(x) <= 5e-3 for x in offs):
            raise ValueError("realign_offsets must be a non-empty sequence of offsets within "
                             f"+-5e-3 m, got {self.realign_offsets!r}")
        object.__setattr__(self, "realign_offsets", offs)
        if not self.snug_torque < self.target_torque:
            raise ValueError(f"snug_torque must be below target_torque={self.target_torque}, "
                             f"got {self.snug_torque}")
        for name in ("admittance", "stroke_admittance"):
            if not isinstance(getattr(self, name), C.AdmittanceGains):
                raise TypeError(f"{name} must be a screwsim.control.AdmittanceGains")
        for name in ("force_gains", "engage_force_gains", "stroke_force_gains"):
            if not isinstance(getattr(self, name), C.ForceGains):
                raise TypeError(f"{name} must be a screwsim.control.ForceGains")


@dataclass
class DriveOutcome:
    """What the skill measured while driving (its own signals, not ground truth)."""

    strokes: int = 0
    iterations: int = 0               # completed stroke + disengage + reset + reinsert cycles
    iteration_times: list = field(default_factory=list)  # simulated s per iteration
    turned: float = 0.0               # total rotation of the tool while engaged (rad)
    snug: bool = False
    snug_angle: float = float("nan")  # rad turned (engaged) when the head seated
    seated: bool = False              # the target torque was reached after snug
    final_torque: float = 0.0         # N m, the last stroke's final axial torque
    torque_angle: list = field(default_factory=list)  # (angle rad, torque N m) samples
    events: list = field(default_factory=list)
    # (t_a, t_b) per stroke: where its reference turned at constant speed (s, simulated)
    cruise_windows: list = field(default_factory=list)


def _blend(angle: float, speed: float) -> float:
    """The blends (s) of a torquing turn by ``angle`` at ``speed``."""
    return min(0.1, 0.4 * abs(angle) / speed)


def _rotz_about(axis: np.ndarray, angle: float) -> np.ndarray:
    return _core.rotation_exp(np.asarray(axis, float) * angle)


class Driver:
    """Runs the driving skill on a :class:`~.base.Recorder`; the blade starts in the slot,
    upright (after mounting, or set up so)."""

    def __init__(self, rec: Recorder, kn: Knowledge, params: DriveParams | None = None):
        self.rec, self.kn = rec, kn
        self.p = DriveParams() if params is None else params
        self.out = DriveOutcome()
        self.n = kn.axis
        self.fine = False
        # {h} as the skill knows it: on the estimated axis, z into the hole
        self.h = C.TaskFrame.from_axes(x=kn.horizontal(np.array([1.0, 0.0, 0.0])), z=-self.n,
                                       origin=kn.head_estimate, name="h")
        self._angle = 0.0
        # the control point, {T}: the blade's tip until locate_axis() puts it on the screw's
        # axis (where the blade crosses it); the strokes and the wrist's return turn about it
        self.cp = np.zeros(3)
        # the return's corrections learnt from the last reinsertion (see reset)
        self._learnt_yaw = 0.0
        self._learnt_shift = np.zeros(3)
        self._return = None
        # the head's top as touched (the blade on the slot floor) minus the estimate's, m
        self._top_correction = 0.0
        self._top_measured = False

    def _phase(self, decouple: bool = True, **kw) -> C.Phase:
        """A phase in {h} with decoupled force axes (``decouple``): the axial force servo's
        free travel (the blade dropping into the slot, the screw advancing) does not drag the
        other axes."""
        return C.Phase(frame=self.h, decouple_force_axes=decouple, **kw)

    def press(self, duration: float = 0.3) -> None:
        """Press the blade onto the slot floor with the axial force, holding the pose. The
        first press measures the head's top (slot_depth above the blade's tip) and with it
        where the substrate is (:attr:`substrate_point`)."""
        p = self.p
        self.rec.run(self._phase(modes=("position",) * 2 + ("force",) + ("position",) * 3,
                                 force=(0, 0, p.axial_force, 0, 0, 0), force_ramp=0.1,
                                 force_gains=p.engage_force_gains, duration=duration,
                                 label="press"),
                     control_point=self.cp)
        if not self._top_measured:
            top = float(self.rec.position @ self.n) + self.kn.screw.slot_depth
            self._top_correction = top - float(self.kn.head_estimate @ self.n)
            self._top_measured = True

    def note(self, what: str) -> None:
        self.out.events.append((self.rec.phases[-1].name if self.rec.phases else "", what))

    # -- geometry the skill knows -------------------------------------------------------------
    def head_gap(self) -> float:
        """How far the head's underside is above the substrate, from the blade's depth: the
        blade sits on the slot floor, slot_depth below the head's top, and the head seats
        head_height above the substrate (whose plane is known to ``substrate_error``)."""
        sc = self.kn.screw
        tip_height = (self.rec.position - self.substrate_point) @ self.n
        return tip_height - (sc.head_height - sc.slot_depth)

    @property
    def substrate_point(self) -> np.ndarray:
        """A point of the substrate's plane: the drawing's, placed from the head's top as the
        first press on the slot floor measured it (see :meth:`press`), else from the
        estimate."""
        if self.kn.substrate is None:
            raise ValueError("the driving skill needs Knowledge.substrate (the part's plane)")
        return self.kn.substrate + self._top_correction * self.n

    @property
    def substrate_error(self) -> float:
        """How far off the substrate's plane may be (m): the premount gap's spread once the
        head's top has been touched, else the estimate's height error too."""
        if self._top_measured:
            return max(self.kn.substrate_error - self.kn.height_error, 0.0)
        return self.kn.substrate_error

    def q7(self) -> float:
        return float(self.rec.last.log.q[-1, 6])

    # -- phases ---------------------------------------------------------------------------
    def torque_phase(self, angle: float, speed: float, *, label: str, monitors=(),
                     admittance: C.AdmittanceGains | None = None,
                     force_gains: C.ForceGains | None = None,
                     reset_integrals: bool = False, decouple: bool = True):
        """Turn by ``angle`` about the hole's axis (tightening: > 0 about h_z) pressing
        ``axial_force``, the tangential axes in admittance (``admittance`` and
        ``force_gains``: default the parameters' ``admittance`` and ``force_gains``);
        ``decouple``: see :meth:`_phase`."""
        p = self.p
        modes = ("admittance", "admittance", "force", "admittance", "admittance", "position")
        ph = self._phase(modes=modes, force=(0, 0, p.axial_force, 0, 0, 0), force_ramp=0.05,
                     admittance=p.admittance if admittance is None else admittance,
                     force_gains=p.force_gains if force_gains is None else force_gains,
                     motion=C.Motion.rotation(axis=(0, 0, 1), angle=angle, speed=speed,
                                              blend=_blend(angle, speed)),
                     screw_pitch=self.kn.screw.pitch, monitors=monitors,
                     duration=abs(angle) / speed + 0.2, label=label,
                     reset_integrals=reset_integrals, decouple=decouple)
        return self.rec.run(ph, control_point=self.cp)

    def locate_axis(self) -> np.ndarray:
        """Turn slowly with the blade in the slot, compliant across (impedance), and find the
        screw's axis where the blade's successive lines cross: the blade lies along the slot,
        whose centre line passes through the axis, but the mounting search leaves the blade
        anywhere along the slot (up to (head diameter - blade width)/2 off the axis), and
        strokes turned about a point off the axis would drag the head sideways. Moves the
        control point onto the axis (at the tip's height) and returns that point in {w}.

        Force and pose signals only: the screw's pose is never read."""
        p, sc = self.p, self.kn.screw
        modes = ("impedance", "impedance", "force", "position", "position", "position")
        ang, speed = p.locate_angle, p.locate_speed
        ph = self._phase(modes=modes, force=(0, 0, p.axial_force, 0, 0, 0),
                     force_ramp=0.05, impedance=C.ImpedanceGains(), force_gains=p.force_gains,
                     motion=C.Motion.rotation(axis=(0, 0, 1), angle=ang, speed=speed,
                                              blend=0.1),
                     screw_pitch=sc.pitch, duration=ang / speed + 0.3, label="locate")
        r = self.rec.run(ph, control_point=self.cp)
        self.record_torque(r)
        lg = r.log
        R, P = lg.R_WP(), lg.p_WP
        n = self.n
        b = R[:, :, 0] - np.outer(R[:, :, 0] @ n, n)      # the blade's direction in the plane
        b /= np.linalg.norm(b, axis=1, keepdims=True)
        across = np.cross(n, b)                          # normals of the blade's lines
        A = np.einsum("ij,ik->jk", across, across) + len(P) * np.outer(n, n)
        rhs = np.einsum("ij,ik,ik->j", across, across, P) + len(P) * n * (n @ P[-1])
        c = np.linalg.solve(A, rhs)
        spread = float(np.ptp(np.unwrap(np.arctan2(b @ np.cross(n, self.h.R_WF[:, 0]),
                                                   b @ self.h.R_WF[:, 0]))))
        off = c - P[-1]
        if spread < 0.3 or np.linalg.norm(off) > sc.head_radius:
            raise SkillAbort("lost_slot", f"no axis found (turned {spread:.2f} rad, "
                             f"{np.linalg.norm(off) * 1e3:.1f} mm off)")
        self.cp = self.cp + R[-1].T @ off
        self.rec.runner.control_point = self.cp
        self.note(f"axis {np.linalg.norm(off) * 1e3:.2f} mm from the tip along the blade")
        return c

    def record_torque(self, res) -> float:
        """Append the stroke's torque–angle samples; returns the angle turned (rad)."""
        lg = res.log
        R = lg.R_WP()
        yaw = np.unwrap(np.arctan2(R[:, 1, 0], R[:, 0, 0]))
        turned = -(yaw - yaw[0])         # clockwise seen from the head is tightening
        tau = lg.F_ext_P_W[:, 5]        # the reaction about world z
        for a, t in zip(turned[::10], tau[::10]):
            self.out.torque_angle.append((self._angle + a, t))
        self._angle += turned[-1]
        self.out.turned = self._angle
        return float(turned[-1])

    def _cam_out_monitor(self):
        """Ends a torquing phase when the blade rises half the slot's depth: it is climbing
        out of the slot (cam-out), the screw having stopped following it."""
        return _core.TravelMonitor(label="cam_out", direction=self.n,
                                   distance=0.5 * self.kn.screw.slot_depth)

    def _check_cam_out(self, res) -> None:
        if res.outcome.label == "cam_out":
            raise SkillAbort("cam_out", f"the blade climbed out of the slot in {res.outcome}")

    def stroke(self, angle: float):
        """One stroke; returns (result, reason): 'done', 'joint' or 'snug'."""
        p = self.p
        near = _core.JointLimitMonitor(label="joint_near", margin=p.joint_margin)
        snug = C.wrench_above(5, p.snug_torque, label="snug", hold_ticks=20)
        r = self.torque_phase(angle, p.speed, label="stroke", admittance=p.stroke_admittance,
                              force_gains=p.stroke_force_gains,
                              monitors=(near, snug, self._cam_out_monitor()))
        ph = self.rec.phases[-1]
        self.out.cruise_windows.append((ph.t_start + _blend(angle, p.speed),
                                        min(ph.t_start + abs(angle) / p.speed, ph.t_end)))
        self.record_torque(r)
        self._check_cam_out(r)
        self.out.strokes += 1
        label = r.outcome.label
        return r, {"joint_near": "joint", "snug": "snug"}.get(label, "done")

    def disengage(self) -> None:
        p, sc = self.p, self.kn.screw
        # the blade's yaw now is the slot's: the wrist returns to it, turned back by pi; and the
        # blade is on the slot floor
        # first turn back by the blade's lead (its corners on the walls: ahead of the slot by
        # atan((slot width - thickness) / blade width)) so that it is parallel to the slot, off
        # the walls: lifted while pressed on them, it drags the head sideways
        sc, tool = self.kn.screw, self.kn.tool
        lead = math.atan2(max(sc.slot_width - tool.blade_thickness, 0.0), tool.blade_width)
        if lead > 1e-3:
            # the servo's integrals belong to the stroke's gains: with other gains here they
            # would drag the blade (by millimetres, along the slot, after a soft stroke)
            fresh = (p.stroke_admittance != p.admittance
                     or p.stroke_force_gains != p.force_gains)
            self.record_torque(self.torque_phase(-lead, 0.5, label="relax",
                                                 reset_integrals=fresh))
        self._slot_R = self.rec.rotation
        self._slot_p = self.rec.position
        self._floor_depth = self.kn.depth(self.rec.position)
        up = sc.slot_depth + p.lift
        self.rec.run(self._phase(motion=C.Motion.line(
            direction=(0, 0, -1), distance=up, speed=0.02, blend=0.05),
            duration=up / 0.02 + 0.1, label="disengage"))

    def reset(self, angle: float) -> None:
        """Turn the wrist back (counter-clockwise seen from the head) to the slot's yaw at the
        end of the stroke less ``angle`` (a multiple of pi): the blade lines up with the slot."""
        # plus what the last return learnt: where, relative to the stroke's end, the blade
        # dropped into the slot (the screw leans in its free play once the blade is out, the
        # same way each time, and the blade's corners sit on the walls during a stroke)
        sc = self.kn.screw
        R_goal = _rotz_about(self.n, angle + self._learnt_yaw) @ self._slot_R
        self._return = (angle, self._slot_R, self._slot_p)
        # the turn of `angle` about n (a log of a half turn is ambiguous in sign), plus the
        # small correction for what the wrist drifted while lifting
        R_now = self.rec.rotation
        correction = _core.rotation_log(R_goal @ (_rotz_about(self.n, angle) @ R_now).T)
        rv = angle * self.n + correction
        ang = float(np.linalg.norm(rv))
        if ang < 1e-4:
            return
        axis_F = self.h.R_WF.T @ (rv / ang)
        self.rec.run(self._phase(motion=C.Motion.rotation(
            axis=axis_F, angle=ang, speed=self.p.reset_speed,
            blend=min(0.1, ang / self.p.reset_speed)),
            duration=ang / self.p.reset_speed + 0.2, label="reset", reset_integrals=True))
        # settle exactly on the goal, straight above where the blade left the slot, with fresh
        # integrals (the turn's tracking lag would carry over)
        p0 = self._slot_p + (sc.slot_depth + self.p.lift) * self.n + self._learnt_shift
        start = (self.h.R_WF.T @ (p0 - self.h.p_WF), self.h.R_WF.T @ R_goal)
        self.rec.run(self._phase(motion=C.Motion(start=start), duration=0.25,
                             label="settle", reset_integrals=True))

    def reinsert(self) -> None:
        p, sc = self.p, self.kn.screw
        # fast to just above the head's top, then at the landing pace: a return lined up
        # with the slot drops straight in, onto the floor (at 10 mm/s that impact is ~8 N
        # and the blade bounces off the floor)
        fast = max(p.lift - 0.3e-3, 0.0)
        contact = C.wrench_above(2, 0.5, label="contact", hold_ticks=3)
        r = None
        if fast > 0:
            r = self.rec.run(self._phase(motion=C.Motion.line(
                direction=(0, 0, 1), distance=fast, speed=0.01, blend=0.05),
                monitors=(contact,), duration=fast / 0.01 + 0.03, label="reinsert",
                reset_integrals=True))
        # then past the head's top at the landing pace; no contact there: the blade is in the
        # slot, so on fast to just above where the floor was, and slowly onto it
        stages = [(0.6e-3, p.land_speed)]
        after_top = self.kn.depth(self.rec.position) + 0.6e-3
        stages.append((max(self._floor_depth - 0.4e-3 - after_top, 0.0), 0.01))
        stages.append((None, p.land_speed))
        for dist, speed in stages:
            if r is not None and r.outcome.label == "contact":
                break
            pad = 0.03  # the motion's blend; each stage hands over to the next
            if dist is None:  # the rest, down to half a millimetre past the floor
                dist = max(self._floor_depth - self.kn.depth(self.rec.position), 0.0) + 0.5e-3
                pad = 0.2
            if dist <= 0:
                continue
            contact = C.wrench_above(2, 0.5, label="contact", hold_ticks=3)
            r = self.rec.run(self._phase(motion=C.Motion.line(
                direction=(0, 0, 1), distance=dist, speed=speed, blend=0.02),
                monitors=(contact,), duration=dist / speed + pad, label="reinsert",
                reset_integrals=r is None))
        if r.outcome.label != "contact":
            raise SkillAbort("lost_slot", "the blade found nothing on the way back in")
        # down in the slot when it met the floor: about where the floor was at the stroke's end
        # (the screw has not turned since); on the head's top 2.5 mm higher when the return
        # left it off the slot: then search (the blade is in once 0.3 mm below the top)
        floor = self._floor_depth - sc.slot_depth + 0.3e-3
        if not self._drop_search(floor):
            raise SkillAbort("lost_slot", "the blade did not find the slot again")
        # land on the slot floor at a walking pace: the force servo's free fall would hit it
        # at ~12 mm/s with the arm's mass behind the blade (an impact of a few hundred N)
        down = max(self._floor_depth - self.kn.depth(self.rec.position), 0.0) + 0.3e-3
        # in a frame along the blade: held along the slot (the control point stays on the
        # axis), compliant across it
        landed = C.wrench_above(2, 0.5, label="contact", hold_ticks=3)
        hb = C.TaskFrame.from_axes(x=self._blade_dir(), z=-self.n, origin=self.h.p_WF, name="b")
        self.rec.run(C.Phase(
            frame=hb, decouple_force_axes=True,
            modes=("position", "impedance", "position", "position", "position", "position"),
            impedance=C.ImpedanceGains(k_s=1000.0),
            motion=C.Motion.line(direction=(0, 0, 1), distance=down, speed=p.land_speed,
                                 blend=0.02),
            monitors=(landed,), duration=down / p.land_speed + 0.2, label="land"))
        self._learn_return()
        # press, and turn until the blade is against the walls (the torque is felt)
        felt = C.wrench_above(5, p.seat_torque, label="torque", hold_ticks=5)
        r = self.torque_phase(0.3, 0.2, label="engage", monitors=(felt,),
                              force_gains=p.engage_force_gains)
        self.record_torque(r)
        if r.outcome.label != "torque":
            raise SkillAbort("lost_slot", "no torque after reinserting the blade")

    def _drop_search(self, floor: float) -> bool:
        """Look for the slot, the blade on the head's top, until it drops below ``floor``
        (depth under the head plane, m). Each try starts from where the blade met the head,
        a little to one side across the blade (the screw leans in its thread's free play
        once the blade is out: its head moves by a few tenths of a millimetre): lift off,
        turn ahead (tightening) in the air, come down pressing lightly and sweep back
        (loosening) through the expected yaw, compliant across. A loose screw follows a
        blade turning it forwards (it runs down its thread) but not backwards (it would have
        to climb it), so only the backward sweep searches. Force and travel signals only;
        True when it dropped."""
        p = self.p

        def dropped() -> bool:
            return self.kn.depth(self.rec.position) > floor

        if dropped():
            return True
        R_WF, o = self.h.R_WF, self.h.p_WF
        p_c, R_c = self.rec.position, self.rec.rotation     # where the blade met the head
        across = np.cross(self.n, self._blade_dir())
        q7_c = self.q7()                                    # joint 7 at R_c
        # the tries across the blade; then one through a window twice as wide (the learnt
        # return may be off by more than the window) where a try dipped deepest (the blade
        # then nearly fitted the slot: the nearest offset, by the arm's kinematics)
        def touch_down(above: np.ndarray, R: np.ndarray) -> bool:
            """To ``above`` with orientation R, then slowly down onto the head: dropped?"""
            # a paced move, 1 rad/s and 50 mm/s at most: a step to the goal (0.26-0.30 rad of
            # yaw between tries) can turn joint 7 past its 135 deg/s limit
            p0, R0 = R_WF.T @ (self.rec.position - o), R_WF.T @ self.rec.rotation
            dp = R_WF.T @ (above - o) - p0
            dr = _core.rotation_log((R_WF.T @ R) @ R0.T)
            T = max(float(np.linalg.norm(dp)) / 0.05, float(np.linalg.norm(dr)) / 1.0)
            self.rec.run(self._phase(motion=C.Motion(dp=dp, dr=dr, duration=T + 0.05,
                                                     blend=0.025, start=(p0, R0)),
                                     duration=max(0.3, T + 0.15), label="realign_move",
                                     reset_integrals=True))
            touch = C.wrench_above(2, 0.3, label="contact", hold_ticks=3)
            down = p.realign_lift + 0.5e-3
            self.rec.run(self._phase(motion=C.Motion.line(direction=(0, 0, 1), distance=down,
                                                          speed=0.005, blend=0.02),
                                     monitors=(touch,), duration=down / 0.005 + 0.1,
                                     label="realign_touch"))
            return dropped()

        def sweep(angle: float, speed: float, blend: float, pad: float, label: str) -> bool:
            """Turn back by ``angle`` pressing lightly, compliant across, until the blade
            drops to ``floor``: dropped?"""
            drop = _core.TravelMonitor(label="dropped", direction=-self.n,
                                       distance=max(floor - self.kn.depth(self.rec.position),
                                                    1e-5))
            self.rec.run(self._phase(
                modes=("impedance", "impedance", "force", "position", "position", "position"),
                force=(0, 0, p.realign_force, 0, 0, 0), impedance=C.ImpedanceGains(k_s=1000.0),
                motion=C.Motion.rotation(axis=(0, 0, 1), angle=-angle, speed=speed, blend=blend),
                monitors=(drop,), duration=angle / speed + pad, label=label))
            return dropped()

        tries = [(t, p.realign_angle) for t in p.realign_offsets] + [(None, 2 * p.realign_angle)]
        dips: list[tuple[float, float]] = []
        for target, A in tries:
            if target is None:
                target = max(dips)[1] if dips else 0.0
            # ahead (tightening) is joint 7 going up: only as far as its range allows (after
            # a return of 0 the wrist is where the stroke ended, near the top of its range;
            # the tilted wrist turns up to ~1.2x the angle about the axis)
            A_ahead = float(np.clip((JOINT7_LIMIT - 0.1 - q7_c) / 1.2, 0.0, A))
            ahead = _rotz_about(-self.n, A_ahead)          # tightening is about -n
            if touch_down(p_c + target * across + p.realign_lift * self.n, ahead @ R_c):
                return True
            if sweep(A + A_ahead, 0.3, 0.05, 0.15, "realign"):
                return True
            dips.append((self.kn.depth(self.rec.position), target))
        # last: the screw may have turned under the blade (a loose screw caught by an edge):
        # on the axis, sweep back by up to half a turn (the slot repeats every pi)
        if touch_down(p_c + p.realign_lift * self.n, R_c):
            return True
        # backwards is joint 7 going down: as far as its range allows
        turn = min(math.pi, self.q7() + JOINT7_LIMIT - p.joint_margin)
        if turn > 0.1:
            sweep(turn, 0.5, 0.1, 0.3, "realign_turn")
        return dropped()

    def _blade_dir(self) -> np.ndarray:
        """The blade's direction in the head plane now, {w} (3,)."""
        b = self.rec.rotation[:, 0]
        b = b - (b @ self.n) * self.n
        return b / np.linalg.norm(b)

    def _learn_return(self) -> None:
        """After a reinsertion: the yaw about n and the shift in the head plane from the
        stroke's end (turned back) to where the blade is now, in the slot; the next return
        aims there."""
        if self._return is None:
            return
        angle, R_end, p_end = self._return
        R_back = _rotz_about(self.n, angle) @ R_end
        yaw = float(_core.rotation_log(self.rec.rotation @ R_back.T) @ self.n)
        # across the blade only: along the slot the blade is free, and the axis is where it was
        across = np.cross(self.n, self._blade_dir())
        shift = ((self.rec.position - p_end) @ across) * across
        sc = self.kn.screw
        if abs(yaw) < 0.2 and np.linalg.norm(shift) < sc.slot_width:
            self._learnt_yaw, self._learnt_shift = yaw, shift
        self._return = None

    def refine(self) -> None:
        if not self.fine:
            self.rec.runner.set_timestep(self.p.fine_timestep)
            self.fine = True
            self.note(f"head {self.head_gap() * 1e3:.2f} +- {self.substrate_error * 1e3:.2f} "
                      f"mm from seating: physics step {self.p.fine_timestep * 1e3:g} ms")

    def tighten(self) -> None:
        """From snug to the target torque, slowly, with the ratchet if the wrist runs out."""
        p = self.p
        target = C.wrench_above(5, p.target_torque, label="target", hold_ticks=10)
        near = _core.JointLimitMonitor(label="joint_near", margin=p.joint_margin)
        for _ in range(p.max_strokes):
            # the force axes not decoupled: the seated screw has no free travel to decouple,
            # and the decoupling feeds the measured wrench to the other axes, which with a
            # late F/T signal (5 ms) on the stiff clamp went unstable (the blade lifting the
            # head: fasten with latency 5 ms, tuning seeds 0-59: 51/60 decoupled, 56/60 not;
            # without latency 59/60 either way)
            r = self.torque_phase(2 * math.pi, p.tighten_speed, label="tighten",
                                  monitors=(target, near, self._cam_out_monitor()),
                                  decouple=False)
            self.record_torque(r)
            self._check_cam_out(r)
            self.out.final_torque = float(r.log.F_ext_P_W[-10:, 5].mean())
            if r.outcome.label == "target":
                self.out.seated = True
                self.note(f"target torque {p.target_torque} N m reached")
                return
            if r.outcome.label == "joint_near":
                self.ratchet(math.pi)
                continue
            raise SkillAbort("jam", "the target torque was not reached")
        raise SkillAbort("timeout", "too many tightening strokes")

    def ratchet(self, back: float) -> None:
        self.disengage()
        self.reset(back)
        self.reinsert()

    # -- the whole skill ------------------------------------------------------------------
    def run(self, *, iterations: int | None = None, to_seat: bool = False) -> DriveOutcome:
        """``iterations`` strokes (each with its ratchet), and/or run to seat."""
        p = self.p
        q7_max = JOINT7_LIMIT - p.joint_margin
        t_iter = self.rec.time
        k = 0
        while True:
            if self.fine is False and to_seat and self.head_gap() < p.fine_gap:
                self.refine()
            # plan the stroke: up to the wrist's room, and on the first one leave exactly pi
            room = q7_max - self.q7()
            angle = min(p.stroke, room) if k == 0 else min(math.pi, room)
            if angle < 0.3:
                raise SkillAbort("joint_limit", f"no room for a stroke (j7 {self.q7():.2f})")
            r, why = self.stroke(angle)
            if why == "snug":
                self.out.snug = True
                self.out.snug_angle = self.out.turned
                self.note(f"snug at {self.out.turned:.2f} rad")
                self.refine()
                self.tighten()
                return self.out
            turned_j7 = self.q7() - (q7_max - room)
            k += 1
            if iterations is not None and k >= iterations and not to_seat:
                # the last iteration still disengages, resets and reinserts (paper IV-A)
                self.ratchet(math.pi if turned_j7 >= math.pi - 0.2 else 0.0)
                self.out.iterations += 1
                self.out.iteration_times.append(self.rec.time - t_iter)
                return self.out
            if self.out.strokes >= p.max_strokes:
                raise SkillAbort("timeout", "too many strokes")
            back = math.pi if self.q7() - math.pi > -q7_max else 0.0
            self.ratchet(back)
            self.out.iterations += 1
            self.out.iteration_times.append(self.rec.time - t_iter)
            t_iter = self.rec.time
