"""Mounting the screwdriver on the screw (paper II): touchdown, drive search, insertion.

From force/torque signals and the arm's own kinematics only (see :mod:`.base`).

Sequence (each step is one or a few C++ phases, 1 kHz hybrid control, :mod:`screwsim.control`):

1. **Touchdown** (II-A). The blade is tilted by eta about its body y axis, so its leading corner
   (the paper's tip point c) is the lowest point. Fast descent to ``creep_height`` above the
   head plane at the estimated centre, then a slow creep (the first impact is the arm's
   momentum: ~7 N per mm/s against a 1 ms contact) until the contact force exceeds
   ``contact_force``; then the normal force is servoed at ``normal_force`` (II-B.1's hybrid
   position/force law, which also softens the contact as the paper's impedance does).
2. **Drive search** (II-B). If the corner came to rest more than ``in_slot_depth`` below the head
   plane, it is already in the drive (the usual case when the estimate's error is below half
   the slot width). Else the tip slides along up to four directions with the corner leading:
   d, -d (the tilt flipped, so the other corner leads: no wrist turn), and the two
   perpendicular ones. Edges are found from the force: sliding, friction leans the contact
   force *against* the motion; at an edge the blade's sloping bottom edge rests on the edge
   and the force leans *forward* (by about eta + atan(mu)); a corner dropping into the drive is
   seen by the arm's kinematics too. A virtual fence (II-B.2: impedance on the translations of
   the contact frame) then stops the tip. **Edge discrimination** (II-B.3): the tip creeps on
   along its edge; a drive edge is followed within ``probe_distance`` by the drive's far wall,
   which leans the force strongly *backward*; the head's rim is not.
3. **Insertion** (II-C). The corner rests in the slot against a wall, so the horizontal contact
   force is along the wall's normal: that gives the drive's direction. Rotation 1 about the
   head normal through the tip point turns the blade into the drive and it drops to the slot
   floor; the tip slides along the slot to the head boundary (the floor ends, the corner
   drops) and centres the blade from the known head radius; rotation 2 aligns the tool axis
   with the screw axis; rotation 3 about the tool axis, in the tightening sense, until an axial
   torque is sensed (the blade is against both walls and turning the screw).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import _validate as v
from .. import control as C
from .._native import core as _core
from .base import JOINT7_LIMIT, Knowledge, Recorder, SkillAbort

PFP = ("position", "position", "force", "position", "position", "position")


@dataclass(frozen=True)
class MountParams:
    """Parameters of the mounting skill (SI units).

    Attributes:
        tilt: eta, the blade's tilt about its y axis (rad); paper pi/10.
        approach_speed: descent speed down to ``creep_height`` (m/s).
        creep_height: height above the head plane where the creep starts (m).
        creep_speed: touchdown speed (m/s): the first impact is ~7 N per mm/s.
        contact_force: contact is declared above this normal force (N).
        normal_force: normal force held while sliding and inserting (N); paper 1 N.
        slide_speed: sliding speed of the search (m/s).
        in_slot_depth: the corner is in the drive when it rests this far below the head plane
            (m). The tilted blade wedges ~1 mm deep into a 2 mm slot; 0.25 mm is well above the
            contact's penetration (~0.01 mm) and well below the wedge.
        deep_in_slot: below this depth the corner is in the drive whatever the force (m).
        wedge_lean: the corner wedged in the drive has a horizontal contact force of at least
            this fraction of the normal force (measured ~0.35; on the flat top ~0.05).
        edge_angle: an edge leans the contact force forward by more than this (rad).
        far_wall_angle: the drive's far wall leans it backward by more than this (rad): above
            friction's atan(mu) (0.29 for mu = 0.3) by a margin.
        probe_distance: how far the tip creeps on after an edge to find a far wall (m): the
            slot's width / sin(35 deg) covers crossings steeper than 35 deg; flatter ones are
            the perpendicular passes' business.
        rim_drop: the corner has passed the end of the slot floor when it drops this far (m).
        rotate_speed: speed of rotations 1 and 2 (rad/s).
        seat_speed: speed of rotation 3 (rad/s).
        seat_torque: axial torque that ends rotation 3 (N m). A premounted screw turns as soon
            as the torque exceeds its thread friction (~1 mN m under 1 N), so the paper's
            0.01 N m is never reached; 0.5 mN m is well above the free rotation's torque.
        seat_rotation: at most this much rotation 3 (rad): the blade needs about
            asin((slot width - blade thickness) / blade width) to touch both walls.
        max_passes: search passes at most (1..4).
        seat_force: axial force pressing the seated blade at the end (N): the driving force
            (paper 5 N).
        rotate_compliance: stiffness across the blade during rotation 1 (N/m): soft enough for
            the drive's wall to push the blade in line (0.3 N: 0.3 mm), stiff enough to keep
            the tip point where it is.
        seat_hold_torque: tightening torque held against the slot walls meanwhile (N m), below
            the ~4 mN m that turns the screw under ``seat_force``.
        estimate_error: the largest error of the head-centre estimate the skill plans for (m)
            (the error bound of whatever gave the estimate): it bounds the sliding distance, and
            an edge found farther than head radius - estimate_error - 0.5 mm from the
            touchdown point is the head's rim.
    """

    tilt: float = math.pi / 10
    approach_speed: float = 0.02
    creep_height: float = 0.5e-3
    creep_speed: float = 1.0e-3
    contact_force: float = 0.3
    normal_force: float = 1.0
    slide_speed: float = 5.0e-3
    in_slot_depth: float = 0.25e-3
    deep_in_slot: float = 0.8e-3
    wedge_lean: float = 0.2
    edge_angle: float = 0.1
    far_wall_angle: float = 0.8
    probe_distance: float = 3.5e-3
    rim_drop: float = 0.3e-3
    rotate_speed: float = 0.5
    seat_speed: float = 0.1
    seat_torque: float = 5.0e-4
    seat_rotation: float = 0.15
    max_passes: int = 4
    estimate_error: float = 1.0e-3
    seat_force: float = 5.0
    rotate_compliance: float = 1000.0
    seat_hold_torque: float = 1.5e-3

    def __post_init__(self):
        v.real("tilt", self.tilt, low=0.02, high=math.pi / 4)
        for name in ("approach_speed", "creep_height", "creep_speed", "contact_force",
                     "deep_in_slot", "wedge_lean",
                     "normal_force", "slide_speed", "in_slot_depth", "probe_distance",
                     "rim_drop", "rotate_speed", "seat_speed", "seat_torque", "seat_rotation",
                     "seat_force", "seat_hold_torque", "rotate_compliance"):
            v.positive(name, getattr(self, name))
        v.real("edge_angle", self.edge_angle, low=0.0, low_open=True, high=1.0)
        v.real("far_wall_angle", self.far_wall_angle, low=0.0, low_open=True, high=1.5)
        v.integer("max_passes", self.max_passes, low=1, high=4)
        v.real("estimate_error", self.estimate_error, low=0.0, high=0.01)


@dataclass
class MountOutcome:
    """What the skill believes at the end (the trial scores it against ground truth)."""

    found: bool = False
    inserted: bool = False
    passes: int = 0
    found_at: str = ""                 # "touchdown" or "pass k"
    slot_direction: np.ndarray = field(default_factory=lambda: np.zeros(3))
    mount_time: float = 0.0            # simulated s from the first touchdown phase
    events: list = field(default_factory=list)  # (phase, note) of the decisions taken


class Mounter:
    """Runs the mounting skill on a :class:`~.base.Recorder`. The tool starts above the
    estimated head centre, tilted by ``params.tilt``, its leading corner the lowest point."""

    def __init__(self, rec: Recorder, kn: Knowledge, params: MountParams | None = None):
        self.rec, self.kn = rec, kn
        self.p = MountParams() if params is None else params
        self.out = MountOutcome()
        self.n = kn.axis
        self.fn = (0.0, 0.0, self.p.normal_force, 0.0, 0.0, 0.0)
        c = kn.corner
        self.corners = {+1: c, -1: np.array([-c[0], c[1], c[2]])}

    # -- helpers --------------------------------------------------------------------------
    def frame(self, d: np.ndarray, name: str = "c") -> C.TaskFrame:
        """x along the horizontal direction d, z into the head (pressing is +force on z)."""
        return C.TaskFrame.from_axes(x=d, z=-self.n, origin=self.kn.head_estimate, name=name)

    def note(self, what: str) -> None:
        self.out.events.append((self.rec.phases[-1].name if self.rec.phases else "", what))

    def depth(self) -> float:
        return self.kn.depth(self.rec.position)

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
    def touchdown(self, d: np.ndarray, corner: np.ndarray) -> None:
        """Descend onto the head (the corner is above the plane), then hold the normal force."""
        p, f = self.p, self.frame(d)
        self.rec.runner.control_point = corner
        height = -self.kn.depth(self._corner_now(corner))
        fast = height - p.creep_height
        if fast > 1e-4:
            blend = min(0.05, 0.5 * fast / p.approach_speed)
            self.rec.run(C.Phase(frame=f, motion=C.Motion.line(
                direction=(0, 0, 1), distance=fast, speed=p.approach_speed, blend=blend),
                duration=fast / p.approach_speed + 0.1, label="descend"))
        reach = min(height, p.creep_height) + self.kn.screw.slot_depth + 1e-3
        r = self.rec.run(C.Phase(
            frame=f, monitors=(C.wrench_above(2, p.contact_force, label="contact"),),
            motion=C.Motion.line(direction=(0, 0, 1), distance=reach, speed=p.creep_speed,
                                 blend=0.02),
            duration=reach / p.creep_speed + 0.05, label="touchdown"))
        if r.outcome.label != "contact":
            raise SkillAbort("missed_head", "no contact within reach of the estimated head plane")
        self.rec.run(C.Phase(frame=f, modes=PFP, force=self.fn, force_ramp=0.05, duration=0.15,
                             label="settle"))

    def _corner_now(self, corner: np.ndarray) -> np.ndarray:
        R = self.rec.rotation
        tip = self.rec.position - R @ self.rec.runner.control_point
        return tip + R @ corner

    # -- 2. search ------------------------------------------------------------------------
    def pass_pose(self, d: np.ndarray, side: int) -> np.ndarray:
        """Tool orientation whose corner ``side`` (+1: on the tool's +x, -1: on its -x) leads
        along the horizontal d, the blade tilted by eta so that corner is the lowest point.
        Passes along d and -d share the wrist's yaw: only the tilt flips."""
        from ..kinematics import tool_down

        x = side * d                       # the tool's x axis, horizontally
        yaw = math.atan2(-x[1], -x[0])     # tool_down(yaw=0) has its x along world -x
        return tool_down(yaw=yaw, tilt=side * self.p.tilt)

    def reposition(self, d: np.ndarray, side: int, above: np.ndarray) -> None:
        """Lift off, turn the tool for a pass along d (its ``side`` corner leading), move that
        corner back above the touchdown point ``above`` and touch down again."""
        f = self.frame(d)
        self.rec.run(C.Phase(frame=f, motion=C.Motion.line(direction=(0, 0, -1), distance=1e-3,
                                                           speed=0.01, blend=0.03),
                             duration=0.2, label="lift"))
        corner = self.corners[side]
        R_now = self.rec.rotation
        rv = _core.rotation_log(self.pass_pose(d, side) @ R_now.T)
        ang = float(np.linalg.norm(rv))
        if ang > 1e-6:
            self.rotate(f, rv / ang, ang, label="reorient", modes=("position",) * 6, speed=1.0,
                        control_point=corner)
        else:
            self.rec.runner.control_point = corner
        here = self.rec.position
        goal = above + 1e-3 * self.n
        step = goal - here
        dist = float(np.linalg.norm(step))
        if dist > 1e-5:
            self.rec.run(C.Phase(frame=f, motion=C.Motion.line(
                direction=f.R_WF.T @ step, distance=dist, speed=0.01,
                blend=min(0.05, dist / 0.01)),
                duration=dist / 0.01 + 0.25, label="move"))
        # settle on the pose with fresh integrals (the move's tracking lag would carry over)
        self.rec.run(C.Phase(frame=f, motion=C.Motion.hold(), duration=0.2, label="hold",
                             reset_integrals=True))
        self.touchdown(d, corner)

    def slide(self, d: np.ndarray, distance: float):
        """Slide along d with the corner leading until an edge, a drop or contact loss."""
        p = self.p
        edge = _core.ForceTiltMonitor(label="edge", toward=d, angle=p.edge_angle)
        drop = _core.TravelMonitor(label="drop", direction=-self.n, distance=p.in_slot_depth)
        lost = _core.ContactLossMonitor(label="contact_lost", threshold=0.2 * p.normal_force)
        return self.rec.run(C.Phase(frame=self.frame(d), modes=PFP, force=self.fn,
                                    motion=C.Motion.line(direction=(1, 0, 0), distance=distance,
                                                         speed=p.slide_speed, blend=0.03),
                                    monitors=(edge, drop, lost),
                                    duration=distance / p.slide_speed + 0.1, label="slide"))

    def recontact(self, d: np.ndarray) -> None:
        p = self.p
        reach = self.kn.screw.slot_depth + 1e-3
        r = self.rec.run(C.Phase(frame=self.frame(d), modes=PFP, force=self.fn,
                                 monitors=(C.wrench_above(2, 0.5 * p.normal_force,
                                                          label="contact", hold_ticks=5),),
                                 duration=0.3, label="recontact"))
        if r.outcome.label != "contact" or self.depth() > reach:
            raise SkillAbort("slip_off", "the tip lost the head")

    def fence(self, d: np.ndarray, label: str = "fence") -> None:
        """The virtual fence (II-B.2): impedance on the translations of the contact frame."""
        self.rec.run(C.Phase.virtual_wall(self.frame(d), duration=0.1, label=label))

    def _horizontal_distance(self, point: np.ndarray) -> float:
        x = self.rec.position - point
        return float(np.linalg.norm(x - (x @ self.n) * self.n))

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
                                                  speed=p.slide_speed / 2, blend=0.03),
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
                                                         speed=p.slide_speed / 2, blend=0.03),
                                    monitors=(wall, deep),
                                    duration=p.probe_distance / (p.slide_speed / 2) + 0.1,
                                    label="probe"))

    def in_drive(self, where: str) -> bool:
        """Is the corner, at rest under the normal force, in the drive? It is below the head
        plane there, wedged between the drive's edges, so the contact force leans sideways
        (horizontal part >= ``wedge_lean`` of the normal force). On the flat top the force is
        upright; the top itself may sit a few tenths of a mm low (the screw's free play and its
        tilt when pressed off its axis), so depth alone is not enough unless it is deep."""
        p = self.p
        F = self.rec.mean_wrench(20)[:3]
        fn = F @ self.n
        lean = np.linalg.norm(F - fn * self.n) / max(fn, 1e-9)
        depth = self.depth()
        if depth > p.deep_in_slot or (depth > p.in_slot_depth and lean > p.wedge_lean):
            self.out.found, self.out.found_at = True, where
            self.note(f"corner {depth * 1e3:.2f} mm below the head plane, force lean "
                      f"{lean:.2f}: in the drive")
            return True
        return False

    def search(self, d0: np.ndarray, start: np.ndarray, *, from_pose: bool = True) -> None:
        """Up to four passes; returns when the corner is in the drive. ``from_pose``: the tool
        is already posed for the first pass at the touchdown point."""
        p, kn = self.p, self.kn
        d1 = np.cross(self.n, d0)
        passes = [(d0, +1), (-d0, -1), (d1, +1), (-d1, -1)][:p.max_passes]
        reach = kn.screw.head_radius + p.estimate_error + 1e-3
        floor = kn.screw.slot_depth - 0.6e-3
        for k, (d, side) in enumerate(passes):
            self.out.passes = k + 1
            if k > 0 or not from_pose:
                self.reposition(d, side, start)
                if self.in_drive(f"pass {k + 1} touchdown"):
                    return
            r = self.slide(d, reach)
            label = r.outcome.label
            if label == "duration":
                self.note(f"pass {k + 1}: no edge within {reach * 1e3:.1f} mm")
                continue
            if label == "contact_lost":
                # the surface fell away under the tip (into the drive, or over the rim):
                # press down again; no contact at all means the tip left the head
                self.recontact(d)
            self.fence(d)
            if self.depth() > floor:
                # the blade fell all the way in: it was lined up with the drive
                self.out.found, self.out.found_at = True, f"pass {k + 1}"
                self.note(f"pass {k + 1}: the blade fell into the drive")
                return
            edge = self.rec.position - start
            r = self.probe(d)
            if r.outcome.label == "deep":
                # past the rim the corner keeps sinking as the blade pivots on the rim; in a
                # drive it either meets the far wall or falls to the floor
                self.fence(d)
            if r.outcome.label == "far_wall" or self.depth() > floor:
                self.note(f"pass {k + 1}: drive edge (far wall or floor after the edge)")
                self.out.found, self.out.found_at = True, f"pass {k + 1}"
                return
            # no far wall, but an edge nearer the touchdown point than the head's radius less
            # the estimate's error cannot be the rim (the head's centre is within that error
            # of the estimate): it was the drive's, crossed at a flat angle, and the corner
            # ran on along its wall
            gone = float(np.linalg.norm(edge - (edge @ self.n) * self.n))
            if gone < kn.screw.head_radius - p.estimate_error - 0.5e-3 \
                    and r.outcome.label != "deep":
                self.note(f"pass {k + 1}: an edge {gone * 1e3:.2f} mm from the touchdown point "
                          "and no far wall: the drive's, crossed at a flat angle")
                self.out.found, self.out.found_at = True, f"pass {k + 1}"
                # the corner ran on along the drive's wall, perhaps to the rim: back half way
                # towards the edge, pressing (still in the drive, away from the rim)
                self._slide_to(start + edge, d, fraction=0.5)
                return
            self.note(f"pass {k + 1}: head boundary (no far wall within the probe)")
        raise SkillAbort("search_exhausted", f"no drive after {len(passes)} passes")

    # -- 3. insertion ---------------------------------------------------------------------
    def corner_direction(self) -> np.ndarray:
        """Horizontal direction from the blade's centre to its leading corner, {w}."""
        return self.kn.horizontal(self.rec.rotation[:, 0] *
                                  np.sign(self.rec.runner.control_point[0]))

    def rotation_1(self, retry: bool = True) -> bool:
        """Rotation 1 (II-C): turn about the head normal through the tip point, the tip
        compliant across (impedance, as the paper's contact c2) and pressed down, until the
        blade lines up with the drive and drops in. The blade is a line, so it lines up within
        +-90 deg; a corner resting against a wall says which way is shorter (the horizontal
        force is then the wall's normal), so that way goes first. True if the blade dropped."""
        p, n = self.p, self.n
        floor = self.kn.screw.slot_depth - 0.6e-3
        d = self.corner_direction()
        f = self.frame(d)
        self.rec.run(C.Phase(frame=f, modes=PFP, force=self.fn, duration=0.1, label="feel"))
        start = self.rec.position
        F = self.rec.mean_wrench()[:3]
        Fh = F - (F @ n) * n
        sign = 1.0
        if np.linalg.norm(Fh) > 0.05 * p.normal_force:
            s_guess = np.cross(n, Fh / np.linalg.norm(Fh))
            a = [math.atan2(np.cross(d, c) @ n, d @ c) for c in (s_guess, -s_guess)]
            sign = math.copysign(1.0, a[int(np.argmin(np.abs(a)))])
        modes = ("impedance", "impedance", "force", "position", "position", "position")
        soft = C.ImpedanceGains(m_o=10.0, k_d=200.0, k_s=p.rotate_compliance)
        limit = math.pi / 2 + 0.1
        sweeps = self._sweeps(sign, limit)
        for k, angle in enumerate(sweeps):
            drop = _core.TravelMonitor(label="dropped", direction=-n,
                                       distance=max(1e-5, floor - self.depth()))
            r = self.rotate(f, n, angle, label="rotation_1", modes=modes, monitors=(drop,),
                            impedance=soft)
            if r.outcome.label == "dropped":
                self.note(f"rotation 1: the blade dropped into the drive on sweep {k + 1}")
                return True
        # a corner against a wall, too near it for the blade to fit when lined up: the wall's
        # force points into the drive; once more, from half a millimetre that way
        if retry and np.linalg.norm(Fh) > 0.15 * p.normal_force:
            self.note("rotation 1: no drop; again from 0.5 mm off the wall")
            self._slide_to(start + 0.5e-3 * Fh / np.linalg.norm(Fh), d)
            return self.rotation_1(retry=False)
        return False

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

    def insert(self) -> None:
        p, kn, n = self.p, self.kn, self.n
        floor = kn.screw.slot_depth - 0.6e-3  # the blade is down in the drive below this depth
        if self.depth() < floor and not self.rotation_1():
            raise SkillAbort("no_drop", "the blade did not drop into the drive")
        s_dir = self.corner_direction()
        self.out.slot_direction = s_dir
        # to the head boundary along the drive, corner leading, then centre the blade
        f2 = self.frame(s_dir, name="slot")
        reach = 2 * kn.screw.head_radius
        d_floor = self.depth()
        # the floor ends at the head's rim: the corner drops below it (absolute depth: the
        # head plane's height is known; the screw may sit up to ~0.3 mm low in its free play)
        rim_depth = kn.screw.slot_depth + 0.3e-3 + p.rim_drop
        rim = _core.TravelMonitor(label="rim", direction=-n,
                                  distance=max(1e-5, rim_depth - d_floor))
        # in the drive the walls guide the blade: compliant across it and in yaw
        guided = dict(modes=("position", "impedance", "force", "position", "position",
                             "impedance"), force=self.fn,
                      impedance=C.ImpedanceGains(m_o=(10.0, 10.0, 10.0, 0.01, 0.01, 0.01),
                                                 k_d=(200.0, 200.0, 200.0, 0.2, 0.2, 0.2),
                                                 k_s=(p.rotate_compliance,) * 3 + (1.0,) * 3))
        r = self.rec.run(C.Phase(frame=f2, **guided,
                                 motion=C.Motion.line(direction=(1, 0, 0), distance=reach,
                                                      speed=p.slide_speed, blend=0.03),
                                 monitors=(rim,), duration=reach / p.slide_speed + 0.1,
                                 label="to_boundary"))
        if r.outcome.label != "rim":
            raise SkillAbort("no_boundary", "the end of the drive was not found")
        self.fence(s_dir, label="stop")
        floor_end = math.sqrt(kn.screw.head_radius**2 - (kn.screw.slot_width / 2) ** 2)
        corner_x = abs(self.rec.runner.control_point[0])
        past = max(0.0, rim_depth - d_floor) / math.tan(p.tilt)
        back = floor_end + past - corner_x * math.cos(p.tilt)
        self.rec.run(C.Phase(frame=f2, **guided,
                             motion=C.Motion.line(direction=(-1, 0, 0), distance=back,
                                                  speed=p.slide_speed, blend=0.03),
                             duration=back / p.slide_speed + 0.1, label="centre"))
        # rotation 2: tool axis onto the screw axis, about the corner on the slot floor
        z_t = self.rec.rotation[:, 2]
        axis = np.cross(z_t, -n)
        a2 = math.asin(min(1.0, float(np.linalg.norm(axis))))
        if a2 > 1e-6:
            self.rotate(f2, axis / np.linalg.norm(axis), a2, label="rotation_2")
        # rotation 3: about the tool axis through the blade's centre, tightening sense
        # (clockwise seen from the head = a positive turn about -n), until a torque is felt
        torque = C.wrench_above(5, p.seat_torque, label="torque", hold_ticks=5)
        r = self.rotate(f2, -n, p.seat_rotation, label="rotation_3", speed=p.seat_speed,
                        monitors=(torque,), control_point=np.zeros(3))
        if r.outcome.label != "torque":
            # the whole rotation turned: if the blade is down in the slot and still felt a
            # steady torque, it is turning the screw (a loose screw runs at ~0.4 mN m under
            # 1 N, close to the threshold): engaged. On the head's top it would be 2.5 mm
            # higher.
            felt = float(np.mean(r.log.F_ext_P_W[-100:, 5]))
            in_slot = self.depth() > kn.screw.slot_depth - 0.5e-3
            if not (in_slot and felt > 0.3 * p.seat_torque):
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
    def run(self) -> MountOutcome:
        d0 = self.kn.horizontal(self.rec.rotation[:, 0])
        t0 = self.rec.time
        try:
            self.touchdown(d0, self.corners[+1])
            start = self.rec.position
            if not self.in_drive("touchdown"):
                # the estimate is off by less than the slot's half-width in most trials, so
                # the tip point is at the drive's edge: rotation 1 right here finds it
                if self.rotation_1():
                    self.out.found, self.out.found_at = True, "touchdown, rotation 1"
                else:
                    self.search(d0, start, from_pose=False)
            self.insert()
        finally:
            self.out.mount_time = self.rec.time - t0
        return self.out
