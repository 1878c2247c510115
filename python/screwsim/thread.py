"""The thread-interaction model: the wrench of a tapped hole on a screw (paper III-A).

The maths is in ``cpp/include/screwsim/thread/*.hpp`` and ``docs/THREAD_MODEL.md``; this
module is the friendly, validated front of the native core. In short:

Frames (both right-handed):

- {h} hole: origin at the centre of the hole's entry plane, z into the hole; x points to
  where the hole's major-radius helix (the bottom of its groove) crosses the entry plane.
- {s} screw: origin on the screw axis at its tip (the end of the shank), z towards the head;
  x points to where the crest helix meets the tip plane. An inserted, aligned screw has
  s_z = -h_z.

Thread: right-hand, in both frames the crest helix is (c1 cos t, c1 sin t, t p / 2 pi).
Turning the screw clockwise seen from its head (a positive rotation about h_z) advances it
p / 2 pi per radian into the hole.

Wrench: ``[fx, fy, fz, tx, ty, tz]``, force of the hole on the screw and its torque about the
origin of {s}, both expressed in {h} (N, N m). Twist ``V_hs = [v; w]``: velocity of the origin
of {s} and angular velocity of {s} relative to {h}, expressed in {h} (m/s, rad/s).

Stiffness ``k`` (N/m^3): the normal force of a piece of penetration is k times its volume,
i.e. k per m^2 of section area per m of arc length (dF = k A rho dphi).

Domain (``docs/THREAD_MODEL.md``, "Domain"): a screw in its hole, tilted by at most
:data:`MAX_TILT` and with its axis within :attr:`ThreadModel.max_radial_offset` of the hole's
where it is in the hole; a screw wholly out of the hole gets an exact zero; any other pose,
and a twist faster than :data:`MAX_LINEAR_SPEED` or :data:`MAX_ANGULAR_SPEED`, raises
``ValueError``. The test depends on distances from the hole axis only: the same in every
direction.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass

import numpy as np

from . import _validate as v
from ._native import core as _core
from .screws import ScrewSpec

_DEFAULTS = _core.THREAD_DEFAULTS
DEFAULT_STIFFNESS: float = float(_DEFAULTS["stiffness"])
"""k (N/m^3): tangent axial stiffness ~2e5 N/m at 5 N for the paper screw (THREAD_MODEL.md)."""
DEFAULT_FRICTION: float = float(_DEFAULTS["friction"])
"""Coulomb coefficient of the flanks (lubricated steel on steel)."""
DEFAULT_SLIP_VELOCITY: float = float(_DEFAULTS["slip_velocity"])
"""Sliding speed (m/s) below which friction is regularized (viscous)."""
DEFAULT_SECTIONS: int = int(_DEFAULTS["sections"])
"""Sections over [0, 2 pi) (THREAD_MODEL.md, "Integration over phi")."""
DEFAULT_REFINE: int = int(_DEFAULTS["refine"])
"""Steps per refined interval: with the default sections, within 1 % of the converged wrench
(THREAD_MODEL.md, "Integration over phi")."""
DEFAULT_HOLE_SCALE: float = float(_DEFAULTS["hole_scale"])
"""Hole radii / screw radii (the paper's 1.07)."""
DEFAULT_ELASTIC_MODULUS: float = float(_DEFAULTS["elastic_modulus"])
"""E (Pa) of screw and tapped part for the load over the turns: steel, 210 GPa."""

_DOMAIN = _core.THREAD_DOMAIN
MAX_TILT: float = float(_DOMAIN["max_tilt"])
"""Largest tilt (rad, 30 deg) of a screw whose thread is in the hole: past it the sections of
the screw fold over (docs/THREAD_MODEL.md, "Domain")."""
MAX_LINEAR_SPEED: float = float(_DOMAIN["max_linear_speed"])
"""Largest |v| of a twist ``V_hs`` (m/s)."""
MAX_ANGULAR_SPEED: float = float(_DOMAIN["max_angular_speed"])
"""Largest |w| of a twist ``V_hs`` (rad/s)."""

__all__ = [
    "MAX_ANGULAR_SPEED",
    "MAX_LINEAR_SPEED",
    "MAX_TILT",
    "AxialStiffness",
    "ThreadGeometry",
    "ThreadModel",
    "ThreadSection",
    "ThreadWrench",
]


@dataclass(frozen=True)
class ThreadGeometry:
    """A sharp triangular thread (paper III-A), in SI units.

    In every axial section the profile is a triangle wave of period ``pitch`` between the
    crest at ``major_radius`` (c1) and the roots at ``minor_radius`` (c2).

    Attributes:
        pitch: p (m), > 0.
        major_radius: crest radius c1 (m), > 0.
        minor_radius: root radius c2 (m), in (0, major_radius).
        length: threaded length along the axis (m), > 0; for a hole, its threaded depth.
        name: a label.
    """

    pitch: float
    major_radius: float
    minor_radius: float
    length: float
    name: str = "custom"

    def __post_init__(self):
        for f in ("pitch", "major_radius", "length"):
            object.__setattr__(self, f, v.positive(f, getattr(self, f)))
        c2 = v.real("minor_radius", self.minor_radius)
        if not 0.0 < c2 < self.major_radius:
            raise ValueError(
                f"minor_radius must be in (0, major_radius={self.major_radius}), "
                f"got {self.minor_radius!r}"
            )
        object.__setattr__(self, "minor_radius", c2)
        if not isinstance(self.name, str):
            raise TypeError(f"name must be a string, got {type(self.name).__name__}")

    @classmethod
    def paper(cls, *, length: float | None = None) -> ThreadGeometry:
        """The paper's screw: p = 1.30 mm, c1 = 5.0 mm, c2 = 3.8 mm (SPEC "Decisions")."""
        return cls.from_spec(
            ScrewSpec.paper() if length is None else ScrewSpec.paper().replace(length=length)
        )

    @classmethod
    def iso_metric(cls, size: str, *, length: float | None = None) -> ThreadGeometry:
        """An ISO metric coarse thread, e.g. ``"M10"`` (the table in :mod:`screwsim.screws`).

        ``length`` (m) defaults to twice the nominal diameter.
        """
        return cls.from_spec(ScrewSpec.iso_metric(size, length=length))

    @classmethod
    def from_spec(cls, spec: ScrewSpec) -> ThreadGeometry:
        """The thread of a :class:`~screwsim.ScrewSpec` (its shank is threaded over its length)."""
        if not isinstance(spec, ScrewSpec):
            raise TypeError(f"spec must be a ScrewSpec, got {type(spec).__name__}")
        return cls(
            pitch=spec.pitch,
            major_radius=spec.major_radius,
            minor_radius=spec.minor_radius,
            length=spec.length,
            name=spec.name,
        )

    def tapped_hole(
        self, *, scale: float = DEFAULT_HOLE_SCALE, depth: float | None = None
    ) -> ThreadGeometry:
        """The hole tapped for this thread: radii times ``scale`` (> 1), same pitch.

        ``depth`` (m) is the hole's threaded depth, by default this thread's length.
        """
        scale = v.real("scale", scale, low=1.0, low_open=True)
        depth = self.length if depth is None else v.positive("depth", depth)
        return ThreadGeometry(
            pitch=self.pitch,
            major_radius=scale * self.major_radius,
            minor_radius=scale * self.minor_radius,
            length=depth,
            name=f"{self.name} hole",
        )

    def replace(self, **changes) -> ThreadGeometry:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    @property
    def lead_per_radian(self) -> float:
        """kappa = p / 2 pi (m/rad): axial advance per radian of turn."""
        return self.pitch / (2.0 * math.pi)

    @property
    def flank_slope(self) -> float:
        """s = 2 (c1 - c2) / p: |dr/dz| along a flank."""
        return 2.0 * (self.major_radius - self.minor_radius) / self.pitch

    @property
    def flank_angle(self) -> float:
        """alpha (rad): angle between a flank and the radial direction, tan(alpha) = 1/s."""
        return math.atan(0.5 * self.pitch / (self.major_radius - self.minor_radius))

    @property
    def turns(self) -> float:
        """length / pitch."""
        return self.length / self.pitch

    def _core(self):
        return _core.ThreadGeometry(
            pitch=self.pitch,
            major_radius=self.major_radius,
            minor_radius=self.minor_radius,
            length=self.length,
        )


@dataclass(frozen=True)
class ThreadSection:
    """One axial section of screw and hole (the half-plane of {h} at angle ``phi``).

    Attributes:
        phi: the section's angle about h_z (rad).
        screw_profile: (N, 2) screw profile vertices (radial rho, axial z) in m, z ascending;
            screw material lies at rho < r_screw(z).
        hole_profile: (M, 2) hole profile vertices, z ascending; material at rho > r_hole(z).
        regions: penetration regions, each a (K, 2) polygon (rho, z), counter-clockwise:
            up along the screw profile, back down along the hole profile.
        region_areas: (R,) area of each region (m^2).
        region_centroids: (R, 2) centroid (rho, z) of each region (m).
        overlap_area: total penetration area (m^2).
    """

    phi: float
    screw_profile: np.ndarray
    hole_profile: np.ndarray
    regions: list[np.ndarray]
    region_areas: np.ndarray
    region_centroids: np.ndarray
    overlap_area: float


@dataclass(frozen=True)
class ThreadWrench:
    """The wrench of the hole on the screw and its by-products (all in {h}).

    Attributes:
        wrench: (6,) [fx, fy, fz, tx, ty, tz], torque about the origin of {s} (N, N m).
        normal_force: (3,) sum of the normal forces (N).
        friction_force: (3,) sum of the friction forces (N).
        normal_sum: sum of |normal force| over the force elements (N).
        friction_sum: sum of |friction force| (N).
        overlap_volume: penetration volume (m^3); normal_sum = stiffness * overlap_volume.
        contact_radius: normal-force-weighted mean distance of the contact from the screw
            axis (m); 0 without contact.
        pieces: number of force elements.
        refined_intervals: intervals between sections integrated with ``refine`` finer steps.
        elastic_shift: with ``compliance``, the largest axial shift |u| (m) of a loaded flank
            relative to the rigid screw (docs/THREAD_MODEL.md, "Load over the turns"); else 0.
    """

    wrench: np.ndarray
    normal_force: np.ndarray
    friction_force: np.ndarray
    normal_sum: float
    friction_sum: float
    overlap_volume: float
    contact_radius: float
    pieces: int
    refined_intervals: int = 0
    elastic_shift: float = 0.0


@dataclass(frozen=True)
class AxialStiffness:
    """Axial load-deflection of a concentric screw (see :meth:`ThreadModel.axial_stiffness`).

    Attributes:
        load: (n,) axial loads (N).
        displacement: (n,) axial displacement from the centre of the free play (m).
        tangent: (n,) tangent stiffness dF/d(displacement) (N/m).
        secant: (n,) load / (displacement - free play) (N/m).
        free_play: half-width of the axial free play (m).
        engaged_turns: engaged length / pitch at the reference pose.
    """

    load: np.ndarray
    displacement: np.ndarray
    tangent: np.ndarray
    secant: np.ndarray
    free_play: float
    engaged_turns: float


class ThreadModel:
    """The thread-interaction model of a screw in a tapped hole (paper III-A).

    Args:
        screw: the screw's thread (:class:`ThreadGeometry`, or a :class:`~screwsim.ScrewSpec`).
        hole: the hole's thread; default ``screw.tapped_hole()`` (radii x 1.07, same pitch).
            It must have the screw's pitch, a minor radius between the screw's minor and
            major radii, and a major radius above the screw's.
        stiffness: k (N/m^3): normal force per unit penetration volume, > 0.
        friction: Coulomb coefficient mu of the flanks, in [0, 10].
        sections: number N of sections over [0, 2 pi), in [1, 100000].
        refine: K, in [1, 64]: where a flank's contact starts or ends between two sections
            (or may touch between them), its whole contact run is integrated with K times
            finer steps; 1: the plain trapezoidal rule on N sections. A thread loaded all
            round (the screw driven or clamped) needs no refinement and costs N sections.
        hole_depth: threaded depth of the hole (m); default ``hole.length`` if a hole is
            given, else the screw's length.
        slip_velocity: sliding speed (m/s) below which friction is regularized: the friction
            force is -mu N v_t / sqrt(|v_t|^2 + slip_velocity^2).
        damping: d (s/m), >= 0: Hunt-Crossley normal damping, N = max(0, k V (1 + d v_n))
            with v_n the screw's velocity into the wall at the force element (default 0: none).
        compliance: the load distribution over the engaged turns (docs/THREAD_MODEL.md, "Load
            over the turns"): the axial compliance of the screw's core (ISO stress area) and
            of the tapped part, in series with the flank contacts (Sopwith 1948, Yamamoto
            1980), so that the turns near the entry face carry more. Default False: rigid,
            every turn alike (the paper's model and the NumPy reference's).
        elastic_modulus: E (Pa) of the screw and the tapped part, > 0 (default: steel, 210 GPa).
        part_outer_radius: outer radius R_o (m) of the tapped part's compressed annulus, above
            the hole's major radius; 0 (default): 1.6 x the screw's major radius (half an ISO
            4032 nut's width across flats).

    Domain (docs/THREAD_MODEL.md, "Domain"). The model describes a screw in its hole. With the
    tilt theta (the angle between s_z and -h_z) and the screw's *band* (the part of its axis,
    tip to end, at depths z in (-c1 sin theta - p, depth + c1 sin theta + p): the axis points
    whose cross-section can reach the threaded slab 0 <= z <= depth, with a pitch to spare), a
    pose ``X_hs`` is

    - *in the domain* (:meth:`pose_domain` ``"in_domain"``) when theta <= :data:`MAX_TILT`
      (30 deg) and every point of a non-empty band is within :attr:`max_radial_offset` (hole
      major radius - screw minor radius, 1.55 mm for the paper screw) of the hole axis.
      Farther, the screw's core has cut through the hole's whole thread on one side.
    - *out of the hole* (``"out_of_hole"``) otherwise, when the screw's solid (radius c1 about
      its axis, tip to end) lies wholly at z <= 0 or wholly at z >= depth: the wrench and its
      by-products are exactly zero, and a section has no screw profile.
    - *outside* (``"outside"``) otherwise: the wrench calls and :meth:`section` raise
      ``ValueError`` naming ``X_hs`` and the bound (in a simulation, the plugin applies no
      thread force there instead).

    Twists: ``V_hs`` with |v| > :data:`MAX_LINEAR_SPEED` (1e3 m/s) or |w| >
    :data:`MAX_ANGULAR_SPEED` (1e4 rad/s) raise ``ValueError``. Every test depends on
    distances from the hole axis only, so it is the same in every direction about it. For
    any finite pose and twist, the wrench is finite or the call raises.
    """

    def __init__(
        self,
        screw: ThreadGeometry | ScrewSpec,
        hole: ThreadGeometry | None = None,
        *,
        stiffness: float = DEFAULT_STIFFNESS,
        friction: float = DEFAULT_FRICTION,
        sections: int = DEFAULT_SECTIONS,
        refine: int = DEFAULT_REFINE,
        hole_depth: float | None = None,
        slip_velocity: float = DEFAULT_SLIP_VELOCITY,
        damping: float = 0.0,
        compliance: bool = False,
        elastic_modulus: float = DEFAULT_ELASTIC_MODULUS,
        part_outer_radius: float = 0.0,
    ):
        if isinstance(screw, ScrewSpec):
            screw = ThreadGeometry.from_spec(screw)
        if not isinstance(screw, ThreadGeometry):
            raise TypeError(
                f"screw must be a ThreadGeometry or ScrewSpec, got {type(screw).__name__}"
            )
        if hole_depth is not None:
            hole_depth = v.positive("hole_depth", hole_depth)
        if hole is None:
            hole = screw.tapped_hole(depth=hole_depth)
        elif not isinstance(hole, ThreadGeometry):
            raise TypeError(f"hole must be a ThreadGeometry or None, got {type(hole).__name__}")
        elif hole_depth is not None:
            hole = hole.replace(length=hole_depth)
        self._screw = screw
        self._hole = hole
        self._impl = _core.ThreadModel(
            screw=screw._core(),
            hole=hole._core(),
            stiffness=v.positive("stiffness", stiffness),
            friction=v.real("friction", friction, low=0.0, high=10.0),
            slip_velocity=v.positive("slip_velocity", slip_velocity),
            damping=v.real("damping", damping, low=0.0),
            sections=v.integer("sections", sections, low=1, high=100000),
            refine=v.integer("refine", refine, low=1, high=64),
            compliance=v.boolean("compliance", compliance),
            elastic_modulus=v.positive("elastic_modulus", elastic_modulus),
            part_outer_radius=v.real("part_outer_radius", part_outer_radius, low=0.0),
        )

    # -- parameters ---------------------------------------------------------------------
    @property
    def screw(self) -> ThreadGeometry:
        """The screw's thread."""
        return self._screw

    @property
    def hole(self) -> ThreadGeometry:
        """The hole's thread (``hole.length`` is its depth)."""
        return self._hole

    @property
    def hole_depth(self) -> float:
        """Threaded depth of the hole (m)."""
        return self._hole.length

    @property
    def stiffness(self) -> float:
        """k (N/m^3)."""
        return self._impl.stiffness

    @property
    def friction(self) -> float:
        """mu."""
        return self._impl.friction

    @property
    def slip_velocity(self) -> float:
        """Friction regularization speed (m/s)."""
        return self._impl.slip_velocity

    @property
    def damping(self) -> float:
        """Hunt-Crossley normal damping d (s/m)."""
        return self._impl.damping

    @property
    def sections(self) -> int:
        """N, sections over [0, 2 pi)."""
        return self._impl.sections

    @property
    def refine(self) -> int:
        """K, steps per refined interval (1: plain sections)."""
        return self._impl.refine

    @property
    def axial_free_play(self) -> float:
        """Half-width (m) of the axial band around the centred pose with no contact."""
        return self._impl.axial_free_play

    @property
    def max_radial_offset(self) -> float:
        """Largest distance (m) of the screw axis from the hole axis where the screw is in the
        hole, in the domain: hole major radius - screw minor radius (class docstring)."""
        return self._impl.max_radial_offset

    @property
    def max_tilt(self) -> float:
        """Largest tilt (rad) of a screw in the hole, in the domain: :data:`MAX_TILT`."""
        return MAX_TILT

    def __repr__(self) -> str:
        return (
            f"ThreadModel(screw={self._screw!r}, hole={self._hole!r}, "
            f"stiffness={self.stiffness!r}, friction={self.friction!r}, "
            f"sections={self.sections!r}, refine={self.refine!r}, "
            f"slip_velocity={self.slip_velocity!r}, "
            f"damping={self.damping!r}"
            + (f", compliance=True, elastic_modulus={self.elastic_modulus!r}, "
               f"part_outer_radius={self.part_outer_radius!r}" if self.compliance else "")
            + ")"
        )

    # -- the load over the turns ---------------------------------------------------------
    @property
    def compliance(self) -> bool:
        """Whether the shank's and the tapped part's compliance spread the load (class doc)."""
        return self._impl.compliance

    @property
    def elastic_modulus(self) -> float:
        """E (Pa) of the screw and the tapped part."""
        return self._impl.elastic_modulus

    @property
    def part_outer_radius(self) -> float:
        """R_o (m): the tapped part's annulus is between the hole's pitch radius and R_o."""
        return self._impl.part_outer_radius

    @property
    def shank_area(self) -> float:
        """A_s (m^2): ISO 898-1's stress area pi/4 ((d2 + d3)/2)^2 of the screw's profile."""
        return self._impl.shank_area

    @property
    def part_area(self) -> float:
        """A_n (m^2): the tapped part's annulus pi (R_o^2 - r_2h^2)."""
        return self._impl.part_area

    @property
    def series_compliance(self) -> float:
        """1/(E A_s) + 1/(E A_n) (1/N): relative axial stretch per unit length and force."""
        return self._impl.series_compliance

    @property
    def strip_height(self) -> float:
        """Dr = c1 - c2_h (m): radial height of a loaded flank strip of a concentric screw."""
        return self._impl.strip_height

    def turn_loads(self, X_hs, V_hs=None) -> np.ndarray:
        """Axial force (N, along h_z; normal forces only) of the flanks at depth
        [t p, (t + 1) p) below the hole's entry face, t = 0 .. ceil(depth / p) - 1: the load
        each turn of the hole carries (turn 0 is the first engaged turn, at the loaded face).
        Raises as :meth:`wrench`."""
        return self._impl.turn_loads(X_hs, V_hs)

    # -- poses ---------------------------------------------------------------------------
    def centred_pose(self, turns: float, *, axial_offset: float = 0.0) -> np.ndarray:
        """X_hs (4, 4) of a concentric screw on its free screw motion.

        The screw is turned by ``2 pi turns`` about h_z from s_x = h_x, s_z = -h_z, its tip at
        depth ``turns * pitch + axial_offset`` (m). With ``axial_offset`` = 0 it sits in the
        middle of the free play (no contact).
        """
        turns = v.real("turns", turns)
        axial_offset = v.real("axial_offset", axial_offset)
        a = 2.0 * math.pi * turns
        c, s = math.cos(a), math.sin(a)
        X = np.eye(4)
        # R = Rz(a) Rx(pi)
        X[:3, :3] = [[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]]
        X[2, 3] = turns * self._screw.pitch + axial_offset
        return X

    # -- the model -----------------------------------------------------------------------
    def pose_domain(self, X_hs) -> str:
        """Where the rigid pose ``X_hs`` (4, 4) lies (class docstring, "Domain"):
        ``"in_domain"``, ``"out_of_hole"`` (zero wrench) or ``"outside"`` (the wrench calls
        raise ``ValueError``)."""
        return self._impl.pose_domain(X_hs)["domain"]

    def section(self, phi: float, X_hs) -> ThreadSection:
        """The axial section at angle ``phi`` (rad) about h_z for the screw pose ``X_hs``.

        Args:
            phi: section angle (rad).
            X_hs: (4, 4) pose of {s} in {h} (a rigid homogeneous transform, m).

        Returns:
            A :class:`ThreadSection`: both profiles over their whole extent, the penetration
            regions, their areas and centroids. For a screw out of the hole, only the hole's
            profile (the screw's is empty, (0, 2), and there are no regions).

        Raises:
            ValueError: ``X_hs`` outside the model's domain (class docstring).
        """
        phi = v.real("phi", phi)
        d = self._impl.section(phi, X_hs)
        return ThreadSection(
            phi=d["phi"],
            screw_profile=d["screw_profile"],
            hole_profile=d["hole_profile"],
            regions=list(d["regions"]),
            region_areas=d["region_areas"],
            region_centroids=d["region_centroids"],
            overlap_area=d["overlap_area"],
        )

    def wrench(self, X_hs, V_hs=None) -> np.ndarray:
        """The wrench (6,) of the hole on the screw.

        Args:
            X_hs: (4, 4) pose of {s} in {h} (rigid, m).
            V_hs: (6,) twist [v; w] of {s} relative to {h} in {h} (m/s, rad/s); None = at
                rest (then there is no friction).

        Returns:
            (6,) [fx, fy, fz, tx, ty, tz] in {h}, torque about the origin of {s} (N, N m);
            exactly zero for a screw out of the hole.

        Raises:
            ValueError: ``X_hs`` outside the model's domain, or ``V_hs`` faster than
                :data:`MAX_LINEAR_SPEED` / :data:`MAX_ANGULAR_SPEED` (class docstring); also a
                pose that is not a finite rigid transform, or a twist that is not finite.
        """
        return self._impl.wrench(X_hs, V_hs)

    def wrench_details(self, X_hs, V_hs=None) -> ThreadWrench:
        """The wrench with its by-products (normal and friction sums, volume, ...); all zero
        for a screw out of the hole. Raises as :meth:`wrench`."""
        d = self._impl.wrench_details(X_hs, V_hs)
        return ThreadWrench(**d)

    def wrench_batch(self, X_hs, V_hs=None) -> np.ndarray:
        """Wrenches (n, 6) for poses (n, 4, 4) and twists (n, 6) or None; releases the GIL.
        Raises as :meth:`wrench`, naming the first bad pose or twist (``X_hs[i]``)."""
        return self._impl.wrench_batch(X_hs, V_hs)

    # -- studies -------------------------------------------------------------------------
    def axial_stiffness(
        self, loads, *, turns: float | None = None, direction: int = 1
    ) -> AxialStiffness:
        """Axial load-deflection of a concentric, non-rotating screw.

        The screw is pushed along ``direction`` * h_z (+1 into the hole, -1 out of it) from
        the centred pose ``centred_pose(turns)`` until the thread's restoring force equals each
        load.

        Args:
            loads: (n,) axial loads (N), > 0.
            turns: reference insertion in turns; default: the screw's tip at the depth
                ``min(screw.length, hole_depth)`` (fully engaged).
            direction: +1 or -1.

        Returns:
            :class:`AxialStiffness` with the displacement, the tangent stiffness dF/dx (central
            difference, 10 nm steps) and the secant stiffness F / (x - free play).
        """
        loads = np.atleast_1d(np.asarray(loads, dtype=float))
        if loads.ndim != 1 or not np.all(np.isfinite(loads)) or not np.all(loads > 0):
            raise ValueError(f"loads must be finite numbers > 0, got {loads.tolist()}")
        if direction not in (1, -1):
            raise ValueError(f"direction must be +1 or -1, got {direction!r}")
        if turns is None:
            turns = min(self._screw.length, self.hole_depth) / self._screw.pitch
        turns = v.real("turns", turns)
        p = self._screw.pitch
        play = self.axial_free_play

        def force(x: float) -> float:
            w = self.wrench(self.centred_pose(turns, axial_offset=direction * x))
            return -direction * w[2]

        disp = np.empty_like(loads)
        for i, load in enumerate(loads):
            lo, hi = play, play + 1e-6
            while force(hi) < load:
                lo, hi = hi, play + 2.0 * (hi - play)
                if hi - play > p:
                    raise ValueError(f"load {load} N is not reached within one pitch of push")
            for _ in range(80):
                mid = 0.5 * (lo + hi)
                if force(mid) < load:
                    lo = mid
                else:
                    hi = mid
            disp[i] = 0.5 * (lo + hi)
        h = 1e-8
        tangent = np.array([(force(x + h) - force(x - h)) / (2 * h) for x in disp])
        secant = loads / (disp - play)
        engaged = (min(turns * p, self.hole_depth) - max(turns * p - self._screw.length, 0.0)) / p
        return AxialStiffness(
            load=loads,
            displacement=disp,
            tangent=tangent,
            secant=secant,
            free_play=play,
            engaged_turns=engaged,
        )


def thread_kernels() -> list[str]:
    """The wrench kernels this CPU runs: ``["baseline"]``, plus ``"avx2-fma"`` (AVX2 and
    FMA) on x86-64 CPUs that have it when the package was built by GCC >= 11.

    The kernels compute the same wrench up to rounding (FMA contraction: ~1e-13 relative);
    ``"avx2-fma"`` is 5-10 % faster (``benchmarks/bench_thread.py``). A trial's trajectory
    depends on the last bits over seconds of contact, so its outcome may differ between
    kernels as between any two nearby initial states."""
    return list(_core.thread_kernels())


def thread_kernel() -> str:
    """The wrench kernel in use by every :class:`ThreadModel` and scene of this process: at
    import ``"baseline"``, whose results are bit-identical on every x86-64 CPU (a sweep spread
    over a mixed cluster reproduces anywhere), or what the environment variable
    ``SCREWSIM_THREAD_KERNEL`` names (``auto``: the fastest the CPU runs)."""
    return _core.thread_kernel()


def set_thread_kernel(name: str) -> None:
    """Choose the wrench kernel for the whole process: ``"auto"`` (the fastest the CPU runs),
    ``"baseline"`` or ``"avx2-fma"``. ``ValueError`` for another name or a kernel this CPU
    lacks (see :func:`thread_kernels`)."""
    if not isinstance(name, str):
        raise TypeError(
            f"name must be a str ('auto', 'baseline' or 'avx2-fma'), got {type(name).__name__}"
        )
    _core.set_thread_kernel(name)


def _kernel_from_environment() -> None:
    """Apply ``SCREWSIM_THREAD_KERNEL`` at import, so a misspelt value fails loudly here
    rather than being ignored (the core reads it too, for C++ users)."""
    name = os.environ.get("SCREWSIM_THREAD_KERNEL")
    if name is None:
        return
    try:
        set_thread_kernel(name)
    except ValueError as e:
        raise ValueError(f"environment variable SCREWSIM_THREAD_KERNEL: {e}") from None


_kernel_from_environment()
