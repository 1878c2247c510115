"""Mounting the screwdriver on the screw (paper II): touchdown, drive search, insertion.

From force/torque signals and the arm's own kinematics only (see :mod:`.base`): the robot is
told a camera's estimate of the head centre (off by millimetres in all three axes) and the
part's drawing; it finds the head's plane and its centre by touch.

Sequence (each step is one or a few C++ phases, 1 kHz hybrid control, :mod:`screwsim.control`):

1. **Touchdown** (II-A). The blade is tilted by eta about its body y axis, so its leading corner
   (the paper's tip point c) is the lowest point. Fast descent to ``creep_height`` above the
   highest the head's top may be (the estimate's height plus its error bound), then a slow
   creep (the first impact is the arm's momentum: the true contact force peaks at ~1.5 N per
   mm/s of creep, 2.3-3.5 N at the default 2 mm/s on tuning seeds) until
   the contact force exceeds ``contact_force``; then the normal force is servoed at
   ``normal_force`` (II-B.1's hybrid position/force law, which also softens the contact as the
   paper's impedance does). Where the corner rests on the flat top, its height *is* the head
   plane: every later depth is measured from it, never from the estimate's height. No contact
   down to below the lowest the slot's floor may be: the tool is off the head (step 2').
2. **Drive search** (II-B). If the corner came to rest wedged in the drive (the contact force
   leans sideways), or deep below the head plane, it is already in the drive. Else the tip
   slides with the corner leading: along d and -d from the touchdown point (the tilt flipped,
   so the other corner leads: no wrist turn), then through the best estimate of the head's
   centre. Edges are found from the force: sliding, friction leans the contact force *against*
   the motion; at an edge the blade's sloping bottom edge rests on the edge and the force
   leans *forward* (by about eta + atan(mu)); a corner dropping into the drive is seen by the
   arm's kinematics too. A virtual fence (II-B.2: impedance on the translations of the
   contact frame) then stops the tip. **Edge discrimination** (II-B.3): the tip creeps on
   along its edge; a drive edge is followed within ``probe_distance`` by the drive's far
   wall, which leans the force strongly *backward*; the head's rim is not. An edge well inside
   every head the contacts allow is a drive edge whatever the probe says.
   **Localization** (:mod:`.localize`): every rim found, every touch on the top and every
   touch that met nothing is evidence of where the head's centre is; the passes after the
   first two go through the best centre, which a drive (a slot across the whole head) always
   crosses.
2'. **Off the head**: touch probes (lift, move, touch down) at the points the localizer says
   are most likely on the head, until one lands on it; then step 2.
3. **Insertion** (II-C). The corner rests in the slot against a wall, so the horizontal contact
   force is along the wall's normal: that gives the drive's direction. Rotation 1 about the
   head normal through the tip point turns the blade into the drive and it drops to the slot
   floor (a loose screw turns with a blade that rotates far from its axis: then the search
   goes on through the localized centre); the blade slides along the slot to the head
   boundary (the floor ends, the corner drops: one more rim point) and back by the known head
   radius to centre it; rotation 2 aligns the tool axis with the screw axis, holding the
   contact force;
   rotation 3 about the tool axis, in the tightening sense, until an axial torque is sensed
   (the blade is against both walls and turning the screw).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import _validate as v
from .. import control as C
from .._native import core as _core
from .base import JOINT7_LIMIT, Knowledge, Recorder, SkillAbort
from .localize import HeadLocalizer

PFP = ("position", "position", "force", "position", "position", "position")


#: Upper bounds of MountParams' positive fields, where a larger value makes no physical sense
#: for a search on a screw head: forces within 100 N (N), speeds within 0.5 m/s and the
#: wrist's 2.35 rad/s (joint 7's 135 deg/s), distances within 50 mm (m), torques within 1 N m,
#: a compliance within 1e6 N/m.
_MOUNT_BOUNDS = {
    "approach_speed": 0.5, "creep_height": 0.05, "creep_speed": 0.05, "contact_force": 50.0,
    "deep_in_slot": 0.01, "wedge_lean": 1.0, "normal_force": 50.0, "slide_speed": 0.1,
    "in_slot_depth": 0.01, "probe_distance": 0.05, "rim_drop": 0.01, "rotate_speed": 2.35,
    "seat_speed": 2.35, "turn_speed": 2.35, "align_speed": 2.35, "turn_margin": math.pi / 2,
    "seat_torque": 1.0,
    "seat_rotation": math.pi, "seat_force": 100.0, "guided_speed": 0.1,
    "seat_hold_torque": 1.0, "rotate_compliance": 1e6, "hop_clearance": 0.05,
    "probe_speed": 0.1, "move_speed": 0.5, "reorient_speed": 2.35,
}


@dataclass(frozen=True)
class MountParams:
    """Parameters of the mounting skill (SI units).

    Attributes:
        tilt: eta, the blade's tilt about its y axis (rad); paper pi/10.
        approach_speed: descent speed down to ``creep_height`` (m/s).
        creep_height: height above the highest possible head plane where the creep starts (m).
        creep_speed: touchdown speed (m/s): the first impact's true contact force peaks at
            ~1.5 N per mm/s.
        contact_force: contact is declared above this normal force (N).
        normal_force: normal force held while sliding and inserting (N); paper 1 N.
        slide_speed: sliding speed of the search (m/s).
        probe_speed: speed of the creep on along an edge (m/s).
        move_speed: speed of the free moves between passes: lifts and repositioning (m/s).
        reorient_speed: speed of the wrist's turns between passes (rad/s).
        in_slot_depth: the corner is in the drive when it rests this far below the head plane
            (m). The tilted blade wedges ~1 mm deep into a 2 mm slot; 0.25 mm is well above the
            contact's penetration (~0.01 mm) and well below the wedge.
        deep_in_slot: below this depth the corner is in the drive whatever the force (m).
        wedge_lean: the corner wedged in the drive has a horizontal contact force of at least
            this fraction of the normal force (measured ~0.35; on the flat top ~0.05).
        edge_detector: how a slide finds an edge: ``"tilt"`` (default: the contact force leans
            *forward*, towards the motion, by more than ``edge_angle``) or ``"direction"`` (the
            paper's: the force's direction turns by more than ``edge_direction_angle`` from the
            direction it settled to in the slide's first 80 ms). Compared on the default
            protocol in docs/MOUNTING.md.
        edge_angle: an edge leans the contact force forward by more than this (rad).
        edge_direction_angle: the paper's force-direction change at an edge (rad; 0.2115).
        far_wall_angle: the drive's far wall leans it backward by more than this (rad): above
            friction's atan(mu) (0.29 for mu = 0.3) by a margin.
        probe_distance: how far the tip creeps on after an edge to find a far wall (m): the
            slot's width / sin(35 deg) covers crossings steeper than 35 deg; flatter ones are
            the perpendicular passes' business.
        rim_drop: the corner has passed the end of the slot floor when it drops this far (m).
        rotate_speed: speed of rotation 1 where the blade may line up with the drive (rad/s).
        align_speed: speed of rotation 2 (rad/s), the tool upright about the corner on the
            slot's floor.
        turn_speed: speed of rotation 1 where the drive surely is not (rad/s): up to
            ``turn_margin`` before the direction the wall's force gives it (a corner against a
            drive's wall is pushed along the wall's normal).
        guided_speed: speed along the drive (m/s), the blade in it: to within 2.5 mm of the
            nearest plausible rim on the way to the boundary, and back to the centre.
        turn_margin: how far before that direction rotation 1 slows to ``rotate_speed`` (rad);
            on tuning seeds the drive lay within ~0.3 rad of it.
        seat_speed: speed of rotation 3 (rad/s).
        seat_torque: axial torque that ends rotation 3 (N m). A premounted screw turns as soon
            as the torque exceeds its thread friction (~1 mN m under 1 N), so the paper's
            0.01 N m is never reached; 0.5 mN m is well above the free rotation's torque.
        seat_rotation: at most this much rotation 3 (rad): the blade needs about
            asin((slot width - blade thickness) / blade width) to touch both walls.
        max_passes: sliding passes of the search at most (1..8): two from the touchdown point
            (along d and -d), the rest through the localized centre.
        max_probes: touch probes at most when the touchdown meets no head (0..40).
        estimate_error: the largest in-plane error of the head-centre estimate the skill plans
            for (m); None (default): the bound the robot is told (``Knowledge.error_bound``).
        seat_force: axial force pressing the seated blade at the end (N): the driving force
            (paper 5 N).
        rotate_compliance: stiffness across the blade during rotation 1 (N/m): soft enough for
            the drive's wall to push the blade in line (0.3 N: 0.3 mm), stiff enough to keep
            the tip point where it is.
        seat_hold_torque: tightening torque held against the slot walls meanwhile (N m), below
            the ~4 mN m that turns the screw under ``seat_force``.
        hop_clearance: the corner moves between touch probes this far above the highest the
            head's top may be (m).
        timestep: the physics step while mounting (s; None: the scene's). The loose screw
            pressed by a sliding blade makes, at the scene's 0.5 ms, a 60 Hz limit cycle of the
            arm's tip on the screw's thread in one slide of about ten (the normal force swings
            0.1-2.3 N about the 1 N held); from 1/3 ms on it does not (docs/MOUNTING.md). The
            control period must be a whole number of steps.
    """

    tilt: float = math.pi / 10
    approach_speed: float = 0.04
    creep_height: float = 0.5e-3
    creep_speed: float = 2.0e-3
    contact_force: float = 0.3
    normal_force: float = 1.0
    slide_speed: float = 5.0e-3
    probe_speed: float = 4.0e-3
    move_speed: float = 0.025
    reorient_speed: float = 1.0
    in_slot_depth: float = 0.25e-3
    deep_in_slot: float = 0.8e-3
    wedge_lean: float = 0.2
    edge_detector: str = "tilt"
    edge_angle: float = 0.1
    edge_direction_angle: float = 0.2115
    far_wall_angle: float = 0.8
    probe_distance: float = 3.5e-3
    rim_drop: float = 0.3e-3
    rotate_speed: float = 0.5
    turn_speed: float = 1.2
    align_speed: float = 0.5
    guided_speed: float = 0.015
    turn_margin: float = 0.4
    seat_speed: float = 0.1
    seat_torque: float = 5.0e-4
    seat_rotation: float = 0.15
    max_passes: int = 6
    max_probes: int = 16
    estimate_error: float | None = None
    seat_force: float = 5.0
    rotate_compliance: float = 1000.0
    seat_hold_torque: float = 1.5e-3
    hop_clearance: float = 1.0e-3
    timestep: float | None = 1.0e-3 / 3

    def __post_init__(self):
        v.real("tilt", self.tilt, low=0.02, high=math.pi / 4)
        for name, high in _MOUNT_BOUNDS.items():
            v.real(name, getattr(self, name), low=0.0, low_open=True, high=high)
        v.real("edge_angle", self.edge_angle, low=0.0, low_open=True, high=1.0)
        v.real("edge_direction_angle", self.edge_direction_angle, low=0.0, low_open=True,
               high=1.0)
        if self.edge_detector not in ("tilt", "direction"):
            raise ValueError(f"edge_detector must be 'tilt' or 'direction', got "
                             f"{self.edge_detector!r}")
        v.real("far_wall_angle", self.far_wall_angle, low=0.0, low_open=True, high=1.5)
        v.integer("max_passes", self.max_passes, low=1, high=8)
        v.integer("max_probes", self.max_probes, low=0, high=40)
        if self.estimate_error is not None:
            v.real("estimate_error", self.estimate_error, low=0.0, high=0.02)
        if self.timestep is not None:
            v.real("timestep", self.timestep, low=1e-5, high=1e-3)  # as SceneConfig's


@dataclass
class MountOutcome:
    """What the skill believes at the end (the trial scores it against ground truth)."""

    found: bool = False
    inserted: bool = False
    passes: int = 0
    probes: int = 0                    # touch probes made to find the head (off it)
    found_at: str = ""                 # "touchdown", "pass k", "probe k" ...
    slot_direction: np.ndarray = field(default_factory=lambda: np.zeros(3))
    mount_time: float = 0.0            # simulated s from the first touchdown phase
    found_time: float = float("nan")   # simulated s when the skill decided it was in the drive
    head_top: float = float("nan")     # the head plane's height along the axis, by touch (m)
    centre: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))  # localized, {w}
    centre_spread: float = float("nan")  # the localization's uncertainty (m)
    rim_points: int = 0
    events: list = field(default_factory=list)  # (phase, note) of the decisions taken


class Mounter:
    """Runs the mounting skill on a :class:`~.base.Recorder`. The tool starts above the
    estimated head centre, tilted by ``params.tilt``, its leading corner the lowest point."""

    def __init__(self, rec: Recorder, kn: Knowledge, params: MountParams | None = None):
        self.rec, self.kn = rec, kn
        self.p = MountParams() if params is None else params
        if not isinstance(self.p, MountParams):
            raise TypeError(f"params must be a MountParams, got {type(self.p).__name__}")
        self.out = MountOutcome()
        self._fell_off = False  # rotation 1's blade went down past the slot's floor
        self._off_head = False  # the last in_drive found the corner beside the head
        self.n = kn.axis
        self.fn = (0.0, 0.0, self.p.normal_force, 0.0, 0.0, 0.0)
        c = kn.corner
        self.corners = {+1: c, -1: np.array([-c[0], c[1], c[2]])}
        self.error_bound = kn.error_bound if self.p.estimate_error is None \
            else self.p.estimate_error
        # the head plane's height along n: None until touched (then depths are measured from
        # it); until then the estimate's, uncertain by kn.height_error
        self.top: float | None = None
        self.loc = HeadLocalizer(estimate=kn.head_estimate, axis=kn.axis,
                                 radius=kn.screw.head_radius,
                                 error_bound=max(self.error_bound, 0.5e-3))
        # how deep the tilted blade's corner can wedge in the drive: (w - t / cos eta) / tan eta
        sc, tool = kn.screw, kn.tool
        self.wedge_max = max(0.0, (sc.slot_width - tool.blade_thickness / math.cos(self.p.tilt))
                             / math.tan(self.p.tilt))

    # -- helpers --------------------------------------------------------------------------
    def frame(self, d: np.ndarray, name: str = "c") -> C.TaskFrame:
        """x along the horizontal direction d, z into the head (pressing is +force on z)."""
        return C.TaskFrame.from_axes(x=d, z=-self.n, origin=self.kn.head_estimate, name=name)

    def note(self, what: str) -> None:
        self.out.events.append((self.rec.phases[-1].name if self.rec.phases else "", what))

    def plane(self) -> float:
        """The head plane's height along n: as touched, else the estimate's."""
        return float(self.kn.head_estimate @ self.n) if self.top is None else self.top

    def depth(self, p: np.ndarray | None = None) -> float:
        """How far the control point (or p) is below the head plane (m): the touched plane,
        or the estimate's while none has been touched."""
        p = self.rec.position if p is None else p
        return self.plane() - float(p @ self.n)

    def set_top(self, height: float, how: str) -> None:
        """The head plane is at ``height`` along n (measured by touch)."""
        if self.top is None:
            self.top = float(height)
            self.out.head_top = self.top
            self.note(f"head plane by {how}: {(self.top - self.kn.head_estimate @ self.n) * 1e3:+.2f}"
                      " mm from the estimate's")

    def rotate(self, frame: C.TaskFrame, axis_W: np.ndarray, angle: float, *, label: str,
               modes=PFP, monitors=(), speed=None, control_point=None, **phase_kw):
        """Rotate the tool about axis_W (unit, {w}) through the control point, pressing down."""
        speed = self.p.rotate_speed if speed is None else speed
        axis_F = frame.R_WF.T @ axis_W
        return self.rec.run(C.Phase(frame=frame, modes=modes, force=self.fn,
                                    motion=C.Motion.rotation(
                                        axis=axis_F, angle=angle, speed=speed,
                                        blend=min(0.05, abs(angle) / speed)),
                                    monitors=monitors, duration=abs(angle) / speed + 0.15,
                                    label=label, **phase_kw), control_point=control_point)

    # -- 1. touchdown ---------------------------------------------------------------------
    def touchdown(self, d: np.ndarray, corner: np.ndarray) -> bool:
        """Descend onto the head (the corner is above the highest the plane may be), then hold
        the normal force. False if nothing was met down to below the lowest the slot's floor
        may be (the tool is off the head; it is left there, not pressing)."""
        p, f = self.p, self.frame(d)
        self.rec.runner.control_point = corner
        spread = self.kn.height_error if self.top is None else 0.0
        height = float(self._corner_now(corner) @ self.n) - (self.plane() + spread)
        fast = height - p.creep_height
        if fast > 1e-4:
            blend = min(0.05, 0.5 * fast / p.approach_speed)
            self.rec.run(C.Phase(frame=f, motion=C.Motion.line(
                direction=(0, 0, 1), distance=fast, speed=p.approach_speed, blend=blend),
                duration=fast / p.approach_speed + 0.1, label="descend"))
        reach = min(height, p.creep_height) + 2 * spread + self.kn.screw.slot_depth + 0.5e-3
        r = self.rec.run(C.Phase(
            frame=f, monitors=(C.wrench_above(2, p.contact_force, label="contact"),),
            motion=C.Motion.line(direction=(0, 0, 1), distance=reach, speed=p.creep_speed,
                                 blend=0.02),
            duration=reach / p.creep_speed + 0.05, label="touchdown"))
        if r.outcome.label != "contact":
            return False
        self.rec.run(C.Phase(frame=f, modes=PFP, force=self.fn, force_ramp=0.05, duration=0.15,
                             label="settle"))
        return True

    def _corner_now(self, corner: np.ndarray) -> np.ndarray:
        R = self.rec.rotation
        tip = self.rec.position - R @ self.rec.runner.control_point
        return tip + R @ corner

    def contact_force(self, ticks: int = 20) -> tuple[np.ndarray, float]:
        """The contact force on the tool over the last ``ticks``: its horizontal part ({w},
        (3,)) and its part along n (N)."""
        F = self.rec.mean_wrench(ticks)[:3]
        fn = float(F @ self.n)
        return F - fn * self.n, fn

    def lean(self) -> float:
        """The horizontal part of the contact force over its normal part (last 20 ticks)."""
        Fh, fn = self.contact_force()
        return float(np.linalg.norm(Fh) / max(fn, 1e-9))

    def in_drive(self, where: str) -> bool:
        """Is the corner, at rest under the normal force, in the drive? It is below the head
        plane there, wedged between the drive's edges, so the contact force leans sideways
        (horizontal part >= ``wedge_lean`` of the normal force). On the flat top the force is
        upright; the top itself may sit a few tenths of a mm low (the screw's free play and its
        tilt when pressed off its axis), so depth alone is not enough unless it is deep.

        Before the head plane has been touched, depth is known only to the estimate's height
        error: a lean says wedged, a rest well below any plane the estimate allows says on the
        slot's floor; else this is the flat top, and its height becomes the head plane.

        A corner found beside the head sets ``_off_head`` (no pass starts from there)."""
        self._off_head = False
        return self._in_drive(where)

    def _in_drive(self, where: str) -> bool:
        """The classification of :meth:`in_drive`."""
        p = self.p
        lean = self.lean()
        depth = self.depth()
        if self.top is None:
            if depth > self.kn.height_error + p.deep_in_slot and lean <= p.wedge_lean:
                # upright, well below any plane the estimate allows: on the slot's floor
                self.set_top(float(self.rec.position @ self.n) + self.kn.screw.slot_depth,
                             "the slot's floor")
                self._found(where, f"{depth * 1e3:.2f} mm below the estimated plane, upright: "
                            "on the slot's floor")
                return True
            d = self.corner_direction()
            Fh, _ = self.contact_force()
            forward = float(Fh @ d) / max(float(np.linalg.norm(Fh)), 1e-9)
            if lean > p.wedge_lean and forward < math.cos(math.radians(30.0)):
                self._found(where, f"force lean {lean:.2f} across the blade, {depth * 1e3:.2f} "
                            "mm below the estimated plane: wedged in the drive")
                return True
            if lean > p.wedge_lean:
                # the force leans forward along the blade: wedged in a drive that crosses it
                # squarely, or the blade's edge on the rim with the corner past it, which the
                # depth cannot tell apart before the plane is known. Back off along the blade
                # onto the flat top and measure the plane there; the search's first pass then
                # finds this edge again and tells which it is
                self.note(f"touch leaning forward ({lean:.2f}): back onto the top to measure "
                          "its plane")
                self._slide_to(self.rec.position - 1.5e-3 * d, d)
            self.set_top(float(self.rec.position @ self.n), "touch")
            self.loc.add_inside(self.rec.position)
            return False
        sc = self.kn.screw
        if depth > sc.slot_depth + 0.4e-3 or (depth > p.in_slot_depth and lean > 1.0):
            # below the slot's floor, or below the plane and pushed sideways harder than it
            # is pressed down (a corner wedged in a drive leans ~0.35): the corner is off the
            # head, the blade on its rim
            self.note(f"corner {depth * 1e3:.2f} mm below the head plane, force lean "
                      f"{lean:.2f}: off the head")
            self.loc.add_outside(self.rec.position)
            self._off_head = True
            return False
        if depth > p.deep_in_slot or (depth > p.in_slot_depth and lean > p.wedge_lean):
            self._found(where, f"corner {depth * 1e3:.2f} mm below the head plane, force lean "
                        f"{lean:.2f}: in the drive")
            return True
        self.loc.add_inside(self.rec.position)
        return False

    def _found(self, where: str, why: str) -> None:
        self.out.found, self.out.found_at = True, where
        self.out.found_time = self.rec.time
        self.note(why)

    # -- 2. search ------------------------------------------------------------------------
    def pass_pose(self, d: np.ndarray, side: int) -> np.ndarray:
        """Tool orientation whose corner ``side`` (+1: on the tool's +x, -1: on its -x) leads
        along the horizontal d, the blade tilted by eta so that corner is the lowest point.
        Passes along d and -d share the wrist's yaw: only the tilt flips."""
        from ..kinematics import tool_down

        x = side * d                       # the tool's x axis, horizontally
        yaw = math.atan2(-x[1], -x[0])     # tool_down(yaw=0) has its x along world -x
        return tool_down(yaw=yaw, tilt=side * self.p.tilt)

    def lift(self, d: np.ndarray, height: float = 1e-3) -> None:
        """Lift the tool by ``height`` (m) along n, orientation held."""
        self.rec.run(C.Phase(frame=self.frame(d), motion=C.Motion.line(
            direction=(0, 0, -1), distance=height, speed=self.p.move_speed,
            blend=min(0.03, 0.5 * height / self.p.move_speed)),
            duration=height / self.p.move_speed + 0.1, label="lift"))

    def reposition(self, d: np.ndarray, side: int, above: np.ndarray, *,
                   clearance: float = 1e-3) -> bool:
        """Lift off (by 1 mm, and at least to ``clearance`` above the head plane), turn the tool
        for a pass along d (its ``side`` corner leading), move that corner above the point
        ``above`` ({w}; ``clearance`` above the head plane) and touch down again. False if that
        touchdown met no head."""
        f = self.frame(d)
        self.lift(d, max(1e-3, self.plane() + clearance - float(self.rec.position @ self.n)))
        side = self._side_with_room(d, side)
        corner = self.corners[side]
        R_now = self.rec.rotation
        rv = _core.rotation_log(self.pass_pose(d, side) @ R_now.T)
        ang = float(np.linalg.norm(rv))
        if ang > 1e-6:
            self.rotate(f, rv / ang, ang, label="reorient", modes=("position",) * 6,
                        speed=self.p.reorient_speed,
                        control_point=corner)
        else:
            self.rec.runner.control_point = corner
        here = self.rec.position
        goal = above - (above @ self.n) * self.n + (self.plane() + clearance) * self.n
        step = goal - here
        dist = float(np.linalg.norm(step))
        if dist > 1e-5:
            self.rec.run(C.Phase(frame=f, motion=C.Motion.line(
                direction=f.R_WF.T @ step, distance=dist, speed=self.p.move_speed,
                blend=min(0.05, 0.5 * dist / self.p.move_speed)),
                duration=dist / self.p.move_speed + 0.25, label="move"))
        # settle on the pose with fresh integrals (the move's tracking lag would carry over)
        self.rec.run(C.Phase(frame=f, motion=C.Motion.hold(), duration=0.2, label="hold",
                             reset_integrals=True))
        return self.touchdown(d, corner)

    def _side_with_room(self, d: np.ndarray, side: int) -> int:
        """The corner to lead a pass along d: ``side``, unless turning the wrist to its pose
        would take joint 7 past its limit (less twice the joint margin) while the other
        corner's would not. The two poses differ by half a turn about n; the tilted tool turns
        joint 7 by up to ~1.25 times the angle about n, the other way (the tool points down)."""
        q7 = float(self.rec.last.log.q[-1, 6])
        room = JOINT7_LIMIT - (2 * self.rec.joint_margin + 0.05)

        def after(sd: int) -> float:
            rv = _core.rotation_log(self.pass_pose(d, sd) @ self.rec.rotation.T)
            return q7 - 1.25 * float(rv @ self.n)

        if abs(after(side)) > room and abs(after(-side)) < abs(after(side)):
            self.note(f"the other corner leads along d: joint 7 {q7:+.2f} rad has no room "
                      "for the wrist's turn")
            return -side
        return side

    def slide(self, d: np.ndarray, distance: float):
        """Slide along d with the corner leading until an edge, a drop or contact loss."""
        p = self.p
        if p.edge_detector == "tilt":
            edge = _core.ForceTiltMonitor(label="edge", toward=d, angle=p.edge_angle)
        else:  # the paper's: the force's direction turns from where it settled while sliding
            edge = _core.ForceDirectionMonitor(label="edge", angle=p.edge_direction_angle,
                                               settle_ticks=80)
        drop = _core.TravelMonitor(label="drop", direction=-self.n, distance=p.in_slot_depth)
        lost = _core.ContactLossMonitor(label="contact_lost", threshold=0.2 * p.normal_force)
        r = self.rec.run(C.Phase(frame=self.frame(d), modes=PFP, force=self.fn,
                                 motion=C.Motion.line(direction=(1, 0, 0), distance=distance,
                                                      speed=p.slide_speed, blend=0.03),
                                 monitors=(edge, drop, lost),
                                 duration=distance / p.slide_speed + 0.1, label="slide"))
        self._track_plane(r.log)
        return r

    def _track_plane(self, log) -> None:
        """The corner slid pressed on the head: it can rest below the top face (in a drive, or
        where the first touch wedged it without leaning), never above it. If it rose more than
        0.1 mm above the head plane while pressing, the plane was touched too low: raise it."""
        if self.top is None or not len(log):
            return
        pressing = (log.F_ext_P_W[:, :3] @ self.n) > 0.5 * self.p.normal_force
        if not pressing.any():
            return
        high = float((log.p_WP[pressing] @ self.n).max())
        if high > self.top + 0.1e-3:
            self.note(f"the corner slid {(high - self.top) * 1e3:.2f} mm above the head plane: "
                      "the plane raised to it")
            self.top = high
            self.out.head_top = high

    def recontact(self, d: np.ndarray) -> None:
        p = self.p
        reach = self.kn.screw.slot_depth + 1e-3
        r = self.rec.run(C.Phase(frame=self.frame(d), modes=PFP, force=self.fn,
                                 motion=C.Motion.line(direction=(0, 0, 1), distance=reach,
                                                      speed=0.005, blend=0.02),
                                 monitors=(C.wrench_above(2, 0.5 * p.normal_force,
                                                          label="contact", hold_ticks=5),),
                                 duration=0.3, label="recontact"))
        if r.outcome.label != "contact" or self.depth() > reach:
            raise SkillAbort("slip_off", "the tip lost the head")

    def fence(self, d: np.ndarray, label: str = "fence") -> None:
        """The virtual fence (II-B.2): impedance on the translations of the contact frame."""
        self.rec.run(C.Phase.virtual_wall(self.frame(d), duration=0.1, label=label))

    def _slide_to(self, target: np.ndarray, d: np.ndarray, fraction: float = 1.0) -> None:
        """Slide the pressed corner ``fraction`` of the way to ``target`` ({w}),
        horizontally."""
        p = self.p
        f = self.frame(d)
        step = target - self.rec.position
        step = step - (step @ self.n) * self.n
        dist = fraction * float(np.linalg.norm(step))
        if dist < 0.1e-3:
            return
        u = f.R_WF.T @ (step / np.linalg.norm(step))
        modes = ("position", "position", "force", "position", "position", "position")
        self.rec.run(C.Phase(frame=f, modes=modes, force=self.fn,
                             motion=C.Motion.line(direction=(u[0], u[1], 0.0), distance=dist,
                                                  speed=p.slide_speed / 2,
                                                  blend=min(0.03, dist / p.slide_speed)),
                             duration=dist / (p.slide_speed / 2) + 0.1, label="back"))

    def probe(self, d: np.ndarray):
        """Creep on along d after an edge: a drive's far wall stops the corner (paper II-B.3)."""
        p = self.p
        wall = _core.ForceTiltMonitor(label="far_wall", toward=-d, angle=p.far_wall_angle)
        # deeper than the tilted blade wedges into a drive: past the rim (or fallen in)
        deep = _core.TravelMonitor(label="deep", direction=-self.n,
                                   distance=max(1e-5, p.deep_in_slot + 0.4e-3 - self.depth()))
        modes = ("position", "impedance", "force", "position", "position", "position")
        return self.rec.run(C.Phase(frame=self.frame(d), modes=modes, force=self.fn,
                                    motion=C.Motion.line(direction=(1, 0, 0),
                                                         distance=p.probe_distance,
                                                         speed=p.probe_speed, blend=0.03),
                                    monitors=(wall, deep),
                                    duration=p.probe_distance / p.probe_speed + 0.1,
                                    label="probe"))

    def edge_point(self, d: np.ndarray) -> np.ndarray:
        """Where the edge under the tip is ({w}, in the head plane): the blade's sloping bottom
        edge rests on it, depth / tan(eta) behind the corner along d."""
        p = self.rec.position
        back = max(self.depth(p), 0.0) / math.tan(self.p.tilt)
        q = p - back * d
        return q + (self.plane() - q @ self.n) * self.n

    def _plan(self, k: int, d0: np.ndarray, start: np.ndarray):
        """Pass k's (start point {w}, direction, leading corner): the first two from the
        touchdown point along d0 and -d0; the rest through the localized centre, along the
        perpendicular first, starting as far before it as is surely on the head (<= 4 mm)."""
        if k == 0:
            return start, d0, +1
        if k == 1:
            return start, -d0, -1
        d1 = np.cross(self.n, d0)
        dirs = [d1, d0, (d0 + d1) / math.sqrt(2), (d1 - d0) / math.sqrt(2)]
        u = dirs[(k - 2) % len(dirs)]
        loc = self.loc
        u2 = loc.direction_to_plane(u)
        # through the middle of the plausible centres (two rims on a chord leave two mirror
        # images, and a line through their middle along u crosses both), starting as far
        # before it as is on every plausible head with 1 mm to spare; failing that, where the
        # worst plausible head has the most margin
        c2 = loc.plausible().mean(axis=0)
        tries = [c2 - a * u2 for a in np.arange(4.0e-3, -4.0e-3 - 1e-9, -0.5e-3)]
        margins = [loc.inside_margin(q) for q in tries]
        ok = [i for i, m in enumerate(margins) if m >= 1.0e-3]
        s2 = tries[ok[0]] if ok else tries[int(np.argmax(margins))]
        # the corner that leads along u with the wrist's yaw nearer the start's (within
        # +-90 deg of it): the passes then leave joint 7 its room for rotation 1
        side = +1 if u @ d0 >= 0 else -1
        return loc.to_world(s2, start), u, side

    def _rim_exits(self, start: np.ndarray, d: np.ndarray):
        """For each plausible head: how far along d from ``start`` its rim is (m), and whether
        the line from ``start`` along d crosses that head at all."""
        loc = self.loc
        rel = loc.plausible() - loc.to_plane(start)
        along = rel @ loc.direction_to_plane(d)
        across2 = np.maximum((rel**2).sum(axis=1) - along**2, 0.0)
        R2 = self.kn.screw.head_radius ** 2
        return along + np.sqrt(np.maximum(R2 - across2, 0.0)), across2 < R2

    def _rim_ahead(self, d: np.ndarray) -> float:
        """How far along d the control point surely stays on the head: the nearest rim
        ahead over every plausible head (m; 0 if some plausible head does not hold it)."""
        exits, crosses = self._rim_exits(self.rec.position, d)
        return float(max(exits.min(), 0.0)) if crosses.all() else 0.0

    def _slide_reach(self, start: np.ndarray, d: np.ndarray) -> float:
        """How far a slide from ``start`` along d may go before every plausible head's rim is
        passed, plus 1 mm (m)."""
        exits, _ = self._rim_exits(start, d)
        R = self.kn.screw.head_radius
        return float(np.clip(exits.max(), 1e-3, 2 * R + 1e-3) + 1e-3)

    def search(self, d0: np.ndarray, start: np.ndarray, where: str = "touchdown") -> None:
        """Passes until the blade is down in the drive (see the module). The tool is already
        posed for the first pass at the touchdown point ``start``. Each time the corner is
        found in the drive, rotation 1 tries to drop the blade in (:meth:`drop_in`); if it
        cannot (a loose screw turns along with a blade that rotates far from its axis), the
        search goes on through the localized centre."""
        p, kn, loc = self.p, self.kn, self.loc
        if self.in_drive(where) and self.drop_in():
            return
        if self._fell_off:
            # the touchdown leant on the head's rim from beside it and the blade went down
            # there: find the head's top by touch where the contacts now put it
            self._fell_off = False
            self.out.found = False
            self.note(f"{where}: beside the head, not in its drive: touch probes")
            self.find_head(d0)
            start, where = self.rec.position, f"probe {self.out.probes}"
            if self.in_drive(where) and self.drop_in():
                return
        for k in range(p.max_passes):
            self.out.passes = k + 1
            here, d, side = self._plan(k, d0, start)
            if k > 0 or self.out.found:
                if not self.reposition(d, side, here):
                    self.note(f"pass {k + 1}: no head where the contacts put it")
                    loc.add_outside(self.rec.position)
                    continue
                if self.in_drive(f"pass {k + 1} touchdown"):
                    if self.drop_in():
                        return
                    continue
                if self._off_head:
                    continue  # off the head (in_drive said so): no pass from here
            if self._pass(k, d) and self.drop_in():
                return
        raise SkillAbort("no_drop" if self.out.found else "search_exhausted",
                         f"no drive the blade dropped into after {p.max_passes} passes")

    def _pass(self, k: int, d: np.ndarray) -> bool:
        """Pass k: slide along d from where the corner rests, to an edge, and tell the drive
        from the rim (paper II-B.1-3). True if the corner is in the drive at the end; a rim
        found is evidence for the localizer."""
        p, kn, loc = self.p, self.kn, self.loc
        floor = kn.screw.slot_depth - 0.6e-3
        where = f"pass {k + 1}"
        r = self.slide(d, self._slide_reach(self.rec.position, d))
        label = r.outcome.label
        if label == "duration":
            self.note(f"{where}: no edge")
            loc.add_inside(self.rec.position)
            return False
        if label == "contact_lost":
            # the surface fell away under the tip (into the drive, or over the rim): press
            # down again; no contact at all means the tip left the head
            self.recontact(d)
        self.fence(d)
        if self.depth() > floor:
            # the blade fell all the way in: it was lined up with the drive
            self._found(where, f"{where}: the blade fell into the drive")
            return True
        edge = self.edge_point(d)
        r = self.probe(d)
        deep = r.outcome.label == "deep"
        if deep:
            # past the rim the corner keeps sinking as the blade pivots on the rim; in a drive
            # it either meets the far wall or falls to the floor and rests there: press on and
            # see which
            self.fence(d)
            deep = self.sound(d) or not self._resting_on_floor()
        if r.outcome.label == "far_wall" or (self.depth() > floor and not deep):
            self._found(where, f"{where}: drive edge ({r.outcome.label}; the corner "
                        f"{self.depth() * 1e3:.2f} mm below the head plane, sinking "
                        f"{self._sink_speed() * 1e3:.1f} mm/s)")
            return True
        if r.outcome.label == "duration" and self.depth() > p.in_slot_depth:
            # neither a far wall nor sinking past the rim, and still below the head plane: the
            # corner ran on along the drive (a crossing at a flat angle, or a loose screw
            # turned by the corner's push until its drive lay along d), perhaps towards the
            # rim: back half way to the edge, pressing (still in the drive)
            deep_now = self.depth()
            self._slide_to(edge, d, fraction=0.5)
            self._found(where, f"{where}: the corner ran on along the drive "
                        f"({deep_now * 1e3:.2f} mm below the head plane)")
            return True
        # no far wall, but an edge well inside every head the contacts allow cannot be the
        # rim: it was the drive's, crossed at a flat angle, and the corner ran on along it
        inside = loc.inside_margin(loc.to_plane(edge))
        if inside > 1.5e-3 and not deep:
            self._slide_to(edge, d, fraction=0.5)
            self._found(where, f"{where}: an edge {inside * 1e3:.2f} mm inside every "
                        "plausible head and no far wall: the drive's, crossed at a flat angle")
            return True
        loc.add_rim(edge)
        self.out.rim_points += 1
        self.note(f"{where}: head boundary (no far wall within the probe); centre spread now "
                  f"{loc.spread() * 1e3:.2f} mm")
        return False

    def _resting_on_floor(self) -> bool:
        """After :meth:`sound`: the corner rests on the slot's floor (within 0.4 mm of its
        depth below the head plane, sinking slower than 2 mm/s). Past the rim the blade pivots
        on the rim's edge and the corner goes on sinking."""
        return (abs(self.depth() - self.kn.screw.slot_depth) <= 0.4e-3
                and self._sink_speed() < 2e-3)

    def _sink_speed(self, ticks: int = 20) -> float:
        """How fast the control point moved down along -n over the last ``ticks`` (m/s)."""
        log = self.rec.last.log
        if len(log.time) < 2:
            return 0.0
        k = min(ticks, len(log.time) - 1)
        dz = float((log.p_WP[-1 - k] - log.p_WP[-1]) @ self.n)
        return dz / float(log.time[-1] - log.time[-1 - k])

    def sound(self, d: np.ndarray) -> bool:
        """The corner sank deeper than it wedges in a drive: is it past the rim? Pressed down
        with the normal force, in a drive it comes to rest (on the slot's floor at the
        deepest); past the rim the blade slides down the rim's edge and the corner keeps
        sinking. True if it sank past the slot's floor (then it is stopped there)."""
        p, sc = self.p, self.kn.screw
        fall = _core.TravelMonitor(label="fell", direction=-self.n,
                                   distance=max(1e-5, sc.slot_depth + 0.5e-3 - self.depth()))
        r = self.rec.run(C.Phase(frame=self.frame(d), modes=PFP, force=self.fn, duration=0.25,
                                 monitors=(fall,), label="sound"))
        if r.outcome.label == "fell":
            self.fence(d)
            return True
        return False

    def drop_in(self) -> bool:
        """The corner is in the drive: rotation 1 drops the blade onto the slot's floor (or it
        is there already). False if it did not."""
        if self._on_floor():
            return True
        if self.rotation_1():
            return True
        self.note("rotation 1: no drop here")
        return False

    def find_head(self, d: np.ndarray) -> None:
        """The touchdown met no head: touch probes where the localizer says a touch is most
        likely to land on the head's top, until one does (then the tool rests there, pressed).
        Each miss is evidence too (the head is not under that point)."""
        p, loc = self.p, self.loc
        rise = self.kn.height_error + p.hop_clearance
        for k in range(p.max_probes):
            P = loc.plausible()
            cand = P[:: max(1, len(P) // 600)]
            cover = loc.coverage(cand, 1.5e-3)
            q = cand[int(np.argmax(cover))]
            self.out.probes = k + 1
            self.note(f"probe {k + 1}: {float(cover.max()) * 100:.0f} % of the plausible heads "
                      "under it")
            if self.reposition(d, +1, loc.to_world(q), clearance=rise):
                return
            loc.add_outside(self.rec.position)
        raise SkillAbort("missed_head", f"no head under {p.max_probes} touch probes")

    # -- 3. insertion ---------------------------------------------------------------------
    def corner_direction(self) -> np.ndarray:
        """Horizontal direction from the blade's centre to its leading corner, {w}."""
        return self.kn.horizontal(self.rec.rotation[:, 0] *
                                  np.sign(self.rec.runner.control_point[0]))

    def rotation_1(self, retry: bool = True) -> bool:
        """Rotation 1 (II-C): turn about the head normal through the tip point, the tip
        compliant across (impedance, as the paper's contact c2) and pressed down, until the
        blade lines up with the drive and drops in. The blade is a line, so it lines up within
        +-90 deg; a corner resting against a wall says which way is shorter and about how far
        (the horizontal force is then the wall's normal, across the drive): that way goes
        first, at ``turn_speed`` until ``turn_margin`` before the drive's direction it gives,
        then at ``rotate_speed``. True if the blade dropped."""
        p, n = self.p, self.n
        floor = self.kn.screw.slot_depth - 0.6e-3
        d = self.corner_direction()
        f = self.frame(d)
        self.rec.run(C.Phase(frame=f, modes=PFP, force=self.fn, duration=0.1, label="feel"))
        start = self.rec.position
        F = self.rec.mean_wrench()[:3]
        Fh = F - (F @ n) * n
        sign, guess = 1.0, None
        if np.linalg.norm(Fh) > 0.05 * p.normal_force:
            s_guess = np.cross(n, Fh / np.linalg.norm(Fh))
            a = [math.atan2(np.cross(d, c) @ n, d @ c) for c in (s_guess, -s_guess)]
            guess = a[int(np.argmin(np.abs(a)))]
            sign = math.copysign(1.0, guess)
        modes = ("impedance", "impedance", "force", "position", "position", "position")
        soft = C.ImpedanceGains(m_o=10.0, k_d=200.0, k_s=p.rotate_compliance)
        limit = math.pi / 2 + 0.1
        sweeps = [(a, p.rotate_speed) for a in self._sweeps(sign, limit)]
        if guess is not None and sweeps[0][0] * guess > 0:
            # measured on tuning seeds: the drive lies within ~0.3 rad of the wall's guess
            fast = abs(guess) - p.turn_margin
            if 0.05 < fast < abs(sweeps[0][0]):
                first = sweeps[0][0]
                sweeps[0:1] = [(math.copysign(fast, first), p.turn_speed),
                               (first - math.copysign(fast, first), p.rotate_speed)]
        for k, (angle, speed) in enumerate(sweeps):
            # down to the floor: from a known plane, by depth; before one is known, by how far
            # the corner falls (it wedges at most wedge_max deep)
            need = floor - self.depth() if self.top is not None else floor - self.wedge_max
            drop = _core.TravelMonitor(label="dropped", direction=-n, distance=max(1e-5, need))
            r = self.rotate(f, n, angle, label="rotation_1", modes=modes, monitors=(drop,),
                            impedance=soft, speed=speed)
            if r.outcome.label == "dropped":
                return self._landed(k)
        # a corner against a wall, too near it for the blade to fit when lined up: the wall's
        # force points into the drive; once more, from half a millimetre that way (not when
        # the blade went down beside the head: no drive there)
        if retry and not self._fell_off and np.linalg.norm(Fh) > 0.15 * p.normal_force:
            self.note("rotation 1: no drop; again from 0.5 mm off the wall")
            self._slide_to(start + 0.5e-3 * Fh / np.linalg.norm(Fh), d)
            return self.rotation_1(retry=False)
        return False

    def _landed(self, sweep: int) -> bool:
        """After rotation 1's drop: let the blade come to rest on the slot's floor, pressed, and
        check it is there: slot_depth below a touched head plane (to within 0.5 mm), not off
        the head (the corner can slide off the rim as the blade turns). The floor gives the
        head plane when none was touched yet. True if the blade is on the floor."""
        sc = self.kn.screw
        # off the head the blade slides down the rim and keeps falling: stop it
        slack = 0.5e-3 + (self.kn.height_error if self.top is None else 0.0)
        fall = _core.TravelMonitor(label="fell", direction=-self.n,
                                   distance=max(1e-5, sc.slot_depth + slack - self.depth()))
        self.rec.run(C.Phase(frame=self.frame(self.corner_direction()), modes=PFP,
                             force=self.fn, duration=0.25, monitors=(fall,), label="land"))
        depth = self.depth()
        if self.top is None and abs(depth - sc.slot_depth) <= slack:
            self.set_top(float(self.rec.position @ self.n) + sc.slot_depth, "the slot's floor")
            depth = self.depth()
        if abs(depth - sc.slot_depth) > slack:
            self.note(f"rotation 1: dropped to {depth * 1e3:.2f} mm below the head plane, not "
                      "onto the slot's floor")
            if depth > sc.slot_depth + slack:
                # past the floor: the corner went down beside the head (what leaned it was the
                # rim, not a drive's walls), so the head is not here
                self.loc.add_outside(self.rec.position)
                self._fell_off = True
            return False
        self.note(f"rotation 1: the blade dropped into the drive on sweep {sweep + 1}")
        return True

    def _sweeps(self, sign: float, limit: float) -> tuple[float, ...]:
        """Rotation 1's sweeps about n: ``sign * limit`` first, then back through the start to
        ``-sign * limit``, when joint 7 has the room; else one sweep of ``2 limit`` the way
        it has room for (the blade is a line: any half turn of it meets the drive's
        direction). Turning the tool about +n turns joint 7 the other way (the tool points
        down)."""
        q7 = float(self.rec.last.log.q[-1, 6])
        margin = 2 * self.rec.joint_margin + 0.05
        room = {+1.0: q7 - (-JOINT7_LIMIT + margin),    # about +n: joint 7 goes down
                -1.0: (JOINT7_LIMIT - margin) - q7}
        # the tilted tool turns joint 7 by up to ~1.2x the angle about n (measured)
        room = {k: r / 1.25 for k, r in room.items()}
        if room[sign] >= limit and room[-sign] >= limit:
            return (sign * limit, -2 * sign * limit)
        way = max(room, key=room.get)
        return (way * min(2 * limit, room[way]),)


    def _on_floor(self) -> bool:
        """Is the corner down on the slot's floor (a known plane, slot_depth below it)?"""
        floor = self.kn.screw.slot_depth - 0.6e-3
        return self.top is not None and self.depth() >= floor

    def _to_boundary(self, f2: C.TaskFrame, s_dir: np.ndarray, d_floor: float,
                     corner_x: float, guided: dict) -> float:
        """Slide along the drive, corner leading, to the head's boundary: the floor ends at
        the rim and the corner drops below it (the screw may sit up to ~0.3 mm low in its free
        play). The rim is one more rim point. Returns how far back along the drive the blade's
        middle is on the centre (m)."""
        p, kn, n, loc = self.p, self.kn, self.n, self.loc
        reach = 2 * kn.screw.head_radius
        rim_depth = kn.screw.slot_depth + 0.3e-3 + p.rim_drop
        rim = _core.TravelMonitor(label="rim", direction=-n,
                                  distance=max(1e-5, rim_depth - d_floor))
        # at guided_speed as far as every plausible head's rim is 2.5 mm ahead, then slowly
        fast = min(self._rim_ahead(s_dir) - 2.5e-3, reach)
        r = None
        if fast > 1e-3:
            r = self.rec.run(C.Phase(frame=f2, **guided,
                                     motion=C.Motion.line(direction=(1, 0, 0), distance=fast,
                                                          speed=p.guided_speed, blend=0.03),
                                     monitors=(rim,), duration=fast / p.guided_speed + 0.05,
                                     label="to_boundary"))
            reach -= fast
        if r is None or r.outcome.label != "rim":
            r = self.rec.run(C.Phase(frame=f2, **guided,
                                     motion=C.Motion.line(direction=(1, 0, 0), distance=reach,
                                                          speed=p.slide_speed, blend=0.03),
                                     monitors=(rim,), duration=reach / p.slide_speed + 0.1,
                                     label="to_boundary"))
        if r.outcome.label != "rim":
            raise SkillAbort("no_boundary", "the end of the drive was not found")
        self.fence(s_dir, label="stop")
        floor_end = math.sqrt(kn.screw.head_radius**2 - (kn.screw.slot_width / 2) ** 2)
        past = max(0.0, rim_depth - d_floor) / math.tan(p.tilt)
        loc.add_rim(self.rec.position - past * s_dir)
        return floor_end + past - corner_x * math.cos(p.tilt)

    def insert(self) -> None:
        p, kn, n, loc = self.p, self.kn, self.n, self.loc
        if not self._on_floor():
            raise SkillAbort("no_drop", "the blade is not down in the drive")
        # the corner rests on the slot's floor: the head plane is slot_depth above it
        self.set_top(float(self.rec.position @ n) + kn.screw.slot_depth, "the slot's floor")
        s_dir = self.corner_direction()
        self.out.slot_direction = s_dir
        f2 = self.frame(s_dir, name="slot")
        d_floor = self.depth()
        # in the drive the walls guide the blade: compliant across it and in yaw
        guided = dict(modes=("position", "impedance", "force", "position", "position",
                             "impedance"), force=self.fn,
                      impedance=C.ImpedanceGains(m_o=(10.0, 10.0, 10.0, 0.01, 0.01, 0.01),
                                                 k_d=(200.0, 200.0, 200.0, 0.2, 0.2, 0.2),
                                                 k_s=(p.rotate_compliance,) * 3 + (1.0,) * 3))
        corner_x = abs(self.rec.runner.control_point[0])
        back = self._to_boundary(f2, s_dir, d_floor, corner_x, guided)
        if abs(back) > 0.1e-3:
            self.rec.run(C.Phase(frame=f2, **guided,
                                 motion=C.Motion.line(direction=(-math.copysign(1.0, back), 0, 0),
                                                      distance=abs(back), speed=p.guided_speed,
                                                      blend=min(0.05, 0.5 * abs(back)
                                                                / p.guided_speed)),
                                 duration=abs(back) / p.guided_speed + 0.15, label="centre"))
        # rotation 2: tool axis onto the screw axis, about the corner on the slot floor, the
        # contact force held (force servo along the head normal)
        z_t = self.rec.rotation[:, 2]
        axis = np.cross(z_t, -n)
        a2 = math.asin(min(1.0, float(np.linalg.norm(axis))))
        if a2 > 1e-6:
            self.rotate(f2, axis / np.linalg.norm(axis), a2, label="rotation_2",
                        speed=p.align_speed)
        # rotation 3: about the tool axis through the blade's centre, tightening sense
        # (clockwise seen from the head = a positive turn about -n), until a torque is felt:
        # the blade bears on both walls and turns the screw
        torque = C.wrench_above(5, p.seat_torque, label="torque", hold_ticks=5)
        r = self.rotate(f2, -n, p.seat_rotation, label="rotation_3", speed=p.seat_speed,
                        monitors=(torque,), control_point=np.zeros(3))
        if r.outcome.label != "torque":
            felt = float(np.mean(r.log.F_ext_P_W[-100:, 5]))
            raise SkillAbort("no_torque", f"no axial torque within the seating rotation "
                             f"({felt * 1e3:.2f} mN m, depth {self.depth() * 1e3:.2f} mm)")
        # seat: press the blade along the hole's axis onto the slot floor and hold a small
        # tightening torque (below what turns the screw) against the slot walls: the screw,
        # loose in its thread's free play, comes coaxial with the tool
        modes = ("position", "position", "force", "position", "position", "force")
        self.rec.run(C.Phase(frame=f2, modes=modes,
                             force=(0, 0, p.seat_force, 0, 0, p.seat_hold_torque),
                             force_ramp=0.1, duration=0.3, label="seat"))
        self.out.inserted = True

    # -- the whole skill ------------------------------------------------------------------
    def _set_timestep(self) -> float | None:
        """Switch the physics to ``params.timestep``; returns the step to restore (None: no
        change)."""
        runner = self.rec.runner
        before = runner.control_period / runner.substeps
        dt = self.p.timestep
        if dt is None or abs(dt - before) <= 1e-12 * before:
            return None
        ratio = runner.control_period / dt
        if abs(ratio - round(ratio)) > 1e-9 * ratio:
            raise ValueError(f"timestep must divide the control period "
                             f"{runner.control_period} a whole number of times, got {dt}")
        runner.set_timestep(dt)
        return before

    def run(self) -> MountOutcome:
        d0 = self.kn.horizontal(self.rec.rotation[:, 0])
        t0 = self.rec.time
        restore = self._set_timestep()
        try:
            where = "touchdown"
            if not self.touchdown(d0, self.corners[+1]):
                self.note("touchdown: no head down to below the lowest its slot's floor may be")
                self.loc.add_outside(self.rec.position)
                self.find_head(d0)
                where = f"probe {self.out.probes}"
            self.search(d0, self.rec.position, where)
            self.insert()
        finally:
            if restore is not None:
                self.rec.runner.set_timestep(restore)
            self.out.mount_time = self.rec.time - t0
            self.out.centre = self.loc.centre(self.rec.position if self.top is None else
                                              self.top * self.n)
            self.out.centre_spread = self.loc.spread()
        return self.out
