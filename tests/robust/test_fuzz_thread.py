"""Property-based tests of the thread model (geometry, section, wrench) over its valid input
space and beyond it. Profiles: see conftest.py (``ci`` by default, ``slow`` for >= 1e5).

Valid input -> finite outputs and the documented invariants: area >= 0 and equal to the exact
integral of the profiles (thread_poses.exact_overlap_area), regions summing to it; normal load
= k x volume; friction bounded by mu x normal load and dissipative along the screw motion; with
mu = 0 the wrench is reciprocal to the screw motion, tau . s_z + kappa f . s_z = 0 (the energy
identity). Invalid input -> the documented ValueError / TypeError, never a crash.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
import shapely
from hypothesis import assume, event, given
from hypothesis import strategies as st
from screwsim import ThreadGeometry, ThreadModel, _core
from thread_poses import exact_overlap_area, polygon_area_centroid, rotation, tilted


def floats(lo, hi, **kw):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False, **kw)


def log_uniform(lo, hi):
    return floats(math.log10(lo), math.log10(hi)).map(lambda e: 10.0**e)


def norm(x):
    """|x| without the overflow (or underflow) of squaring 1e308 (or 1e-171)."""
    big = np.abs(x).max()
    return 0.0 if big == 0.0 else big * float(np.linalg.norm(x / big))


# ---- strategies ------------------------------------------------------------------------------


@st.composite
def geometries(draw):
    """Threads from M1-like to M24-like, 1 to 60 turns."""
    pitch = draw(log_uniform(2e-4, 3e-3))
    c1 = draw(log_uniform(0.5e-3, 12e-3))
    c2 = c1 * draw(floats(0.5, 0.95))
    turns = draw(floats(1.0, 60.0))
    return ThreadGeometry(pitch=pitch, major_radius=c1, minor_radius=c2, length=turns * pitch)


@st.composite
def models(draw, friction=None, damping=None):
    g = draw(geometries())
    top = min(1.2, 0.999 * g.major_radius / g.minor_radius)
    hole = g.tapped_hole(scale=draw(floats(1.001, top)), depth=g.length * draw(floats(0.3, 2.0)))
    return ThreadModel(
        g,
        hole,
        stiffness=draw(log_uniform(1e5, 1e12)),
        friction=draw(floats(0.0, 2.0)) if friction is None else friction,
        damping=draw(st.one_of(st.just(0.0), floats(0.0, 100.0))) if damping is None else damping,
        sections=draw(st.integers(1, 48)),
        slip_velocity=draw(log_uniform(1e-6, 1e-2)),
    )


@st.composite
def poses(draw, model):
    """Near the hole, in the model's regime (section.hpp: every point of the screw axis within
    half a flank depth of the hole axis): any turn and insertion (from above the hole to past
    its bottom), axial play, a lateral offset, and a tilt up to 0.1 rad about a point of the
    screw axis, such that offset + tilt x (distance to the farther end) <= (c1 - c2) / 2."""
    g = model.screw
    X = model.centred_pose(
        draw(floats(-1.0, g.turns + 1.0)), axial_offset=draw(floats(-0.5, 0.5)) * g.pitch
    )
    budget = 0.5 * (g.major_radius - g.minor_radius)
    offset = draw(floats(0.0, 1.0)) * budget
    a = draw(floats(0.0, 2 * math.pi))
    X[:2, 3] += offset * np.array([math.cos(a), math.sin(a)])
    u = draw(floats(0.0, 1.0))
    pivot = X[:3, 3] + X[:3, 2] * u * g.length
    arm = max(u, 1.0 - u) * g.length
    tilt = draw(floats(0.0, 1.0)) * min(0.1, (budget - offset) / arm)
    b = draw(floats(0.0, 2 * math.pi))
    return tilted(X, [math.cos(b), math.sin(b), 0.0], tilt, pivot)


@st.composite
def wild_poses(draw, model):
    """Anywhere within a few screw lengths, any orientation: beyond the model's small-tilt
    regime, where only finiteness is promised."""
    q = np.array([draw(floats(-1.0, 1.0)) for _ in range(4)])
    assume(np.linalg.norm(q) > 0.1)
    w, x, y, z = q / np.linalg.norm(q)
    X = np.eye(4)
    X[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]
    span = 2.0 * model.screw.length + model.screw.major_radius
    X[:3, 3] = [draw(floats(-span, span)) for _ in range(3)]
    return X


def twists(v=5e-3, w=5.0):
    return st.tuples(*[floats(-v, v)] * 3, *[floats(-w, w)] * 3).map(np.array)


def oracle_area(screw_profile, hole_profile):
    """The exact integral of max(0, r_screw - r_hole) dz (thread_poses), or, where a profile
    jumps in r at one z (a steep flank tilted past horizontal: repeated z), the area of the
    polygons' intersection (shapely), which has no notion of r(z)."""
    if np.all(np.diff(screw_profile[:, 1]) > 0) and np.all(np.diff(hole_profile[:, 1]) > 0):
        return exact_overlap_area(screw_profile, hole_profile)
    event("repeated z: shapely oracle")
    far = 1.0  # m, beyond everything
    sp, hp = screw_profile, hole_profile
    screw = shapely.Polygon(np.vstack([[0.0, sp[0, 1]], sp, [0.0, sp[-1, 1]]]))
    wall = shapely.Polygon(np.vstack([hp, [far, hp[-1, 1]], [far, hp[0, 1]]]))
    return screw.intersection(wall).area


# ---- valid input -----------------------------------------------------------------------------


@given(geometries())
def test_valid_geometry_has_finite_derived_quantities(g):
    assert g.lead_per_radian > 0 and g.flank_slope > 0 and 0 < g.flank_angle < math.pi / 2
    assert math.tan(g.flank_angle) == pytest.approx(1 / g.flank_slope, rel=1e-12)
    h = g.tapped_hole()
    assert h.pitch == g.pitch and h.major_radius > g.major_radius


@given(st.data())
def test_section_area_is_non_negative_and_equals_the_exact_integral(data):
    model = data.draw(models())
    X = data.draw(poses(model))
    sec = model.section(data.draw(floats(-10.0, 10.0)), X)
    for a in (sec.screw_profile, sec.hole_profile, sec.region_centroids, sec.region_areas):
        assert np.all(np.isfinite(a))
    # z non-decreasing (section.hpp; a clipped end may repeat the last z)
    assert np.all(np.diff(sec.screw_profile[:, 1]) >= 0)
    assert np.all(np.diff(sec.hole_profile[:, 1]) >= 0)
    assert sec.overlap_area >= 0.0 and np.all(sec.region_areas >= 0.0)
    exact = oracle_area(sec.screw_profile, sec.hole_profile)
    event("overlap" if exact > 0 else "no overlap")
    scale = model.screw.pitch * (model.screw.major_radius - model.screw.minor_radius)
    assert sec.overlap_area == pytest.approx(exact, rel=1e-9, abs=1e-12 * scale)
    assert sum(sec.region_areas) == pytest.approx(sec.overlap_area, rel=1e-12, abs=1e-15 * scale)
    if np.any(np.diff(sec.screw_profile[:, 1]) == 0):
        # Known defect (reported): where the screw profile jumps in r at one z, the region
        # *polygons* (ThreadSection.regions, for display) miss vertices; their areas and
        # centroids (the forces) are right, as checked above.
        return
    for poly, a in zip(sec.regions, sec.region_areas):
        area, _ = polygon_area_centroid(poly) if len(poly) >= 3 else (0.0, None)
        assert area == pytest.approx(a, rel=1e-8, abs=1e-13 * scale)


@given(st.data())
def test_wrench_is_finite_with_consistent_by_products(data):
    model = data.draw(models())
    X = data.draw(poses(model))
    V = data.draw(twists())
    d = model.wrench_details(X, V)
    event("contact" if d.pieces else "no contact")
    for x in (d.wrench, d.normal_force, d.friction_force):
        assert x.shape in ((6,), (3,)) and np.all(np.isfinite(x))
    assert d.normal_sum >= 0 and d.friction_sum >= 0 and d.overlap_volume >= 0 and d.pieces >= 0
    assert d.friction_sum <= model.friction * d.normal_sum * (1 + 1e-12) + 1e-300
    if model.damping == 0.0:
        assert d.normal_sum == pytest.approx(
            model.stiffness * d.overlap_volume, rel=1e-12, abs=1e-300
        )
    if d.pieces == 0:
        assert d.overlap_volume == 0.0
    if d.normal_sum == 0.0:  # no piece, or damping cancelling a separating piece's force
        assert not d.wrench.any() and d.contact_radius == 0.0 and d.friction_sum == 0.0
    else:
        assert 0.0 < d.contact_radius < model.hole.major_radius * 1.5
    np.testing.assert_array_equal(model.wrench(X, V), d.wrench)
    assert model.wrench_batch(X[None], V[None])[0].tobytes() == d.wrench.tobytes()
    rest = model.wrench_details(X)
    assert rest.friction_sum == 0.0  # at rest, no friction


def test_a_subnormal_penetration_gives_no_force_rather_than_nan():
    """Found by the slow profile: a 1e-312 m axial push made a region of 1e-316 m^2, whose
    centroid division overflowed into a NaN wrench."""
    g = ThreadGeometry(pitch=1e-3, major_radius=1e-2, minor_radius=5e-3, length=1e-3)
    model = ThreadModel(g, g.tapped_hole(scale=1.125), stiffness=1e5, friction=0.0, sections=1)
    X = np.diag([1.0, -1.0, -1.0, 1.0])
    X[0, 3] = 2.5e-3
    for z in (2.22507386e-312, 1e-300, 1e-20):
        d = model.wrench_details(_with_z(X, z))
        assert np.all(np.isfinite(d.wrench))
    assert model.wrench_details(_with_z(X, 1e-20)).normal_sum > 0  # a real touch still counts


def _with_z(X, z):
    Y = X.copy()
    Y[2, 3] = z
    return Y


@given(st.data())
def test_frictionless_wrench_is_reciprocal_to_the_screw_motion(data):
    """mu = 0 (any damping): no power along the free screw motion about s_z, exactly."""
    model = data.draw(models(friction=0.0))
    X = data.draw(poses(model))
    w = model.wrench(X, data.draw(twists()))
    event("contact" if w.any() else "no contact")
    s_z = X[:3, 2]
    kappa = model.screw.lead_per_radian
    # (norm: np.linalg.norm squares a 1e-171 N wrench to 0, found by the slow profile)
    scale = norm(w[:3]) * kappa + norm(w[3:]) + 1e-300
    assert abs(w[3:] @ s_z + kappa * (w[:3] @ s_z)) <= 1e-11 * scale


@given(st.data())
def test_friction_dissipates_along_the_screw_motion(data):
    model = data.draw(models())
    X = data.draw(poses(model))
    omega = data.draw(floats(-5.0, 5.0))
    s_z = X[:3, 2]
    kappa = model.screw.lead_per_radian
    V = omega * np.concatenate([kappa * s_z, s_z])
    w = model.wrench(X, V)
    power = w[:3] @ V[:3] + w[3:] @ V[3:]
    scale = (norm(w[:3]) * kappa + norm(w[3:])) * abs(omega) + 1e-300
    assert power <= 1e-11 * scale


DOMAIN_ERROR = r"^X_hs is outside the thread model's domain: the screw (axis is|is tilted by) "
TWIST_ERROR = re.escape("V_hs must have |v| <= 1000 m/s and |w| <= 10000 rad/s (the thread "
                        "model's domain), got |v| = ")


@given(st.data())
def test_any_rigid_pose_gives_a_finite_wrench_or_the_domain_error(data):
    model = data.draw(models())
    X = data.draw(wild_poses(model))
    V = data.draw(twists())
    phi = data.draw(floats(0.0, 2 * math.pi))
    where = model.pose_domain(X)
    event(where)
    if where == "outside":
        for call in (lambda: model.wrench_details(X, V), lambda: model.section(phi, X)):
            with pytest.raises(ValueError, match=DOMAIN_ERROR):
                call()
        return
    d = model.wrench_details(X, V)
    event("contact" if d.pieces else "no contact")
    assert np.all(np.isfinite(d.wrench)) and d.normal_sum >= 0 and d.overlap_volume >= 0
    sec = model.section(phi, X)
    assert np.isfinite(sec.overlap_area) and sec.overlap_area >= 0
    if where == "out_of_hole":
        assert d.wrench.tobytes() == bytes(48) and d.pieces == 0 and sec.overlap_area == 0.0


# ---- the domain (docs/THREAD_MODEL.md, "Domain") --------------------------------------------


def signed_log_uniform(lo, hi):
    return st.tuples(log_uniform(lo, hi), st.sampled_from([-1.0, 1.0])).map(lambda t: t[0] * t[1])


@st.composite
def rotations(draw):
    """Any rotation (a unit quaternion), or one of the screw's upright orientations."""
    if draw(st.booleans()):
        upright = np.diag([1.0, -1.0, -1.0])  # s_z = -h_z
        return rotation([0.0, 0.0, 1.0], draw(floats(0.0, 2 * math.pi))) @ upright
    w, *v = [draw(floats(-1.0, 1.0)) for _ in range(4)]
    v_norm = math.hypot(*v)
    assume(math.hypot(w, v_norm) > 0.1)
    return rotation(v if v_norm > 0.0 else [0.0, 0.0, 1.0], 2.0 * math.atan2(v_norm, w))


@st.composite
def any_poses(draw, model):
    """Any orientation at any finite distance: each coordinate 0, near the hole (within a few
    screw lengths) or anywhere up to 1e300 m."""
    span = 2.0 * model.screw.length + model.screw.major_radius
    coordinate = st.one_of(st.just(0.0), floats(-span, span), signed_log_uniform(1e-9, 1e300))
    X = np.eye(4)
    X[:3, :3] = draw(rotations())
    X[:3, 3] = [draw(coordinate) for _ in range(3)]
    return X


def any_twists():
    """Slow ones, or each coordinate 0, moderate or anything up to 1e308."""
    part = st.one_of(st.just(0.0), floats(-10.0, 10.0), signed_log_uniform(1e-9, 1e308))
    return st.one_of(twists(), st.tuples(*[part] * 6).map(np.array))


@st.composite
def poses_about_the_bounds(draw, model):
    """Poses around the domain's bounds: off the axis up to three times the radial bound,
    tilted up to 1 rad about a point of the axis, anywhere from above the hole to below it."""
    g = model.screw
    X = model.centred_pose(draw(floats(-3.0, g.turns + 3.0)),
                           axial_offset=draw(floats(-2.0, 2.0)) * g.pitch)
    a = draw(floats(0.0, 2 * math.pi))
    off = draw(floats(0.0, 3.0)) * model.max_radial_offset
    X[:2, 3] += off * np.array([math.cos(a), math.sin(a)])
    b = draw(floats(0.0, 2 * math.pi))
    pivot = X[:3, 3] + X[:3, 2] * draw(floats(-0.5, 1.5)) * g.length
    return tilted(X, [math.cos(b), math.sin(b), 0.0], draw(floats(0.0, 1.0)), pivot)


@given(st.data())
def test_any_finite_pose_and_twist_gives_a_finite_wrench_or_the_documented_error(data):
    """Never NaN for finite input (before: NaN past ~1e40 m off the axis or ~1e304 m/s)."""
    model = data.draw(models())
    X = data.draw(st.one_of(poses_about_the_bounds(model), any_poses(model)))
    V = data.draw(any_twists())
    fast = norm(V[:3]) > 1e3 or norm(V[3:]) > 1e4
    where = model.pose_domain(X)
    event(where + (", too fast" if fast else ""))
    if fast:
        for call in (model.wrench, model.wrench_details):
            with pytest.raises(ValueError, match="^" + TWIST_ERROR):
                call(X, V)
        with pytest.raises(ValueError, match="^" + TWIST_ERROR.replace("V_hs", r"V_hs\[0\]")):
            model.wrench_batch(X[None], V[None])
        return
    if where == "outside":
        with pytest.raises(ValueError, match=DOMAIN_ERROR):
            model.wrench(X, V)
        with pytest.raises(ValueError, match=DOMAIN_ERROR.replace("X_hs", r"X_hs\[0\]")):
            model.wrench_batch(X[None], V[None])
        return
    d = model.wrench_details(X, V)
    for x in (d.wrench, d.normal_force, d.friction_force):
        assert np.all(np.isfinite(x))
    assert np.isfinite([d.normal_sum, d.friction_sum, d.overlap_volume, d.contact_radius]).all()
    assert model.wrench_batch(X[None], V[None])[0].tobytes() == d.wrench.tobytes()
    if where == "out_of_hole":
        assert d.wrench.tobytes() == bytes(48) and d.normal_sum == 0.0


@given(st.data())
def test_the_domain_is_alike_in_every_direction_about_the_hole_axis(data):
    """Turning the whole pose about the hole axis changes neither where it lies nor (for a
    refused pose) the distance or tilt the error names: no per-axis box (before, 1 m off along
    x gave 1.5e6 N and at 45 deg 0)."""
    model = data.draw(models())
    X = data.draw(poses_about_the_bounds(model))
    Rz = np.eye(4)
    Rz[:3, :3] = rotation([0.0, 0.0, 1.0], data.draw(floats(-10.0, 10.0)))
    a, b = model._impl.pose_domain(X), model._impl.pose_domain(Rz @ X)
    event(a["domain"])
    d_max = model.max_radial_offset
    # (on a bound to rounding, either side is right)
    assume(abs(a["radial_offset"] - d_max) > 1e-9 * d_max and abs(a["tilt"] - math.pi / 6) > 1e-9)
    assert a["domain"] == b["domain"]
    assert b["tilt"] == pytest.approx(a["tilt"], abs=1e-12)
    assert b["radial_offset"] == pytest.approx(a["radial_offset"], rel=1e-9, abs=1e-15)
    if a["domain"] == "outside":
        for Y in (X, Rz @ X):
            with pytest.raises(ValueError, match=DOMAIN_ERROR):
                model.wrench(Y)


@given(st.data())
def test_the_wrench_has_the_holes_helical_symmetry(data):
    """The hole is invariant under a turn theta about its axis with an advance kappa theta,
    except at its ends: so a screw clear of them, turned and advanced with it, gets the same
    wrench turned with it. With N plain sections the model keeps this exactly (to rounding) for
    the turns 2 pi k / N, which map its sections onto each other; the twist turns along. (The
    refinement's choice of intervals does not always follow: with N = 17, K = 4 one pose had
    10 refined intervals and its turned twin none, 0.25 % apart; so plain sections here.)"""
    g = data.draw(geometries())
    top = min(1.2, 0.999 * g.major_radius / g.minor_radius)
    n = data.draw(st.integers(1, 24))
    # the screw in the middle of a hole longer by twice `margin`: its ends, tilted, stay clear
    # of the hole's by more than a pitch (a turn advances it by one)
    margin = 4.0 * g.pitch + 0.05 * g.major_radius
    model = ThreadModel(g, g.tapped_hole(scale=data.draw(floats(1.001, top)),
                                         depth=g.length + 2.0 * margin),
                        friction=data.draw(floats(0.0, 1.0)), damping=data.draw(floats(0.0, 50.0)),
                        sections=n, refine=1)
    # (0.1234567: off the hole's grid of half pitches, where hypothesis's round numbers put a
    # screw end exactly on a hole vertex; there rounding decides whether a sliver of a strip
    # faces a flank, and with it a region's flank: a jump of the model, not of its symmetry)
    X = model.centred_pose(g.turns + margin / g.pitch + data.draw(floats(-1.0, 1.0)),
                           axial_offset=(data.draw(floats(-0.5, 0.5)) + 0.1234567) * g.pitch)
    a = data.draw(floats(0.0, 2 * math.pi))
    off = data.draw(floats(0.0, 0.95)) * model.max_radial_offset
    X[:2, 3] += off * np.array([math.cos(a), math.sin(a)])
    pivot = X[:3, 3] + X[:3, 2] * data.draw(floats(0.0, 1.0)) * g.length
    X = tilted(X, [math.cos(a), math.sin(a), 0.0], data.draw(floats(0.0, 0.03)), pivot)
    assume(model.pose_domain(X) == "in_domain")
    V = data.draw(twists())
    theta = 2 * math.pi * data.draw(st.integers(-n, n)) / n
    H = np.eye(4)
    H[:3, :3] = rotation([0.0, 0.0, 1.0], theta)
    H[2, 3] = g.lead_per_radian * theta
    R = H[:3, :3]
    d = model.wrench_details(X, V)
    turned = model.wrench_details(H @ X, np.concatenate([R @ V[:3], R @ V[3:]]))
    event("contact" if d.pieces else "no contact")
    w, w_turned = d.wrench, turned.wrench
    scale = norm(w[:3]) + norm(w[3:]) / g.major_radius + 1e-300
    # The model jumps where a region's centroid crosses a screw vertex with no facing flank
    # (the force's direction; THREAD_MODEL.md, "Which flank") and where the refinement turns
    # on or off (the integral): a rounding-level move can cross such a jump (a pose with zero
    # offset and a tilt of 1/64 rad did). Where moving the screw by 1e-13 m changes the
    # result, the two calls may land on either side.
    for step in ([1e-13, 0, 0], [0, 0, 1e-13], [0, 0, -1e-13]):
        Y = X.copy()
        Y[:3, 3] += step
        near = model.wrench_details(Y, V)
        if (np.abs(near.wrench - w).max() > 1e-7 * scale * max(1.0, g.major_radius)
                or abs(near.normal_sum - d.normal_sum) > 1e-7 * d.normal_sum):
            event("at a jump of the model")
            return
    assert turned.overlap_volume == pytest.approx(d.overlap_volume, rel=1e-9, abs=1e-300)
    assert turned.normal_sum == pytest.approx(d.normal_sum, rel=1e-9, abs=1e-300)
    np.testing.assert_allclose(w_turned[:3], R @ w[:3], rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(w_turned[3:], R @ w[3:], rtol=0, atol=1e-9 * scale * g.major_radius)


@given(st.data())
def test_a_screw_a_pitch_clear_of_the_hole_feels_exactly_nothing(data):
    """Above the entry plane or below the threaded depth by more than a pitch (the screw's
    solid, radius c1 about its axis, tip to end), at any orientation and any distance from the
    axis: out of the hole, an exact zero (+0.0) from every call."""
    model = data.draw(models())
    X = data.draw(any_poses(model))
    g = model.screw
    axis = X[:3, 2]
    reach = g.major_radius * math.hypot(axis[0], axis[1])
    ends = np.array([0.0, g.length * axis[2]])
    clear = g.pitch * (1.0 + data.draw(floats(1e-6, 1e3)))
    if data.draw(st.booleans()):
        X[2, 3] = -clear - reach - ends.max()  # the solid's top a little more than a pitch above
    else:
        X[2, 3] = model.hole_depth + clear + reach - ends.min()
    assume(np.isfinite(X).all())
    assert model.pose_domain(X) == "out_of_hole"
    V = data.draw(twists())
    assert model.wrench(X, V).tobytes() == bytes(48)
    assert model.wrench_batch(X[None], V[None]).tobytes() == bytes(48)
    d = model.wrench_details(X, V)
    assert d.normal_sum == d.overlap_volume == d.contact_radius == 0.0 and d.pieces == 0
    assert model.section(data.draw(floats(0.0, 2 * math.pi)), X).overlap_area == 0.0


# ---- invalid input ---------------------------------------------------------------------------

BAD = [0.0, -1e-3, -math.inf, math.inf, math.nan]


@given(st.sampled_from(["pitch", "major_radius", "length"]), st.sampled_from(BAD))
def test_bad_geometry_raises_naming_the_field(field, value):
    kw = {"pitch": 1.3e-3, "major_radius": 5e-3, "minor_radius": 3.8e-3, "length": 0.02}
    kw[field] = value
    with pytest.raises(
        ValueError, match=f"^{field} must be a finite number in \\(0.0, inf\\], got "
    ):
        ThreadGeometry(**kw)
    kw["minor_radius"] = 3.8e-3
    with pytest.raises(ValueError, match=f"^screw.{field} must be a finite number > 0, got "):
        g = _core.ThreadGeometry(**kw)
        _core.ThreadModel(screw=g, hole=g)


@given(log_uniform(1e-6, 1.0), floats(0.0, 2.0))
def test_a_minor_radius_outside_zero_to_major_is_rejected(c1, ratio):
    c2 = c1 * ratio if ratio > 0.0 else -c1
    assume(not 0.0 < c2 < c1)
    with pytest.raises(
        ValueError, match=re.escape(f"minor_radius must be in (0, major_radius={c1!r})")
    ):
        ThreadGeometry(pitch=1e-3, major_radius=c1, minor_radius=c2, length=0.02)


@given(log_uniform(1e-16, 1e-7))
def test_more_turns_than_the_buffers_allow_is_rejected_not_a_crash(pitch):
    g = ThreadGeometry(pitch=pitch, major_radius=5e-3, minor_radius=3.8e-3, length=0.02)
    with pytest.raises(
        ValueError,
        match=r"^screw.length / screw.pitch must be at most 100000 "
        r"turns, got ",
    ):
        ThreadModel(g)


SETTINGS = {
    "stiffness": (
        [0.0, -1.0, math.inf, math.nan],
        "stiffness must be a finite number in (0.0, inf]",
    ),
    "friction": (
        [-0.1, 10.5, math.nan, math.inf],
        "friction must be a finite number in [0.0, 10.0]",
    ),
    "slip_velocity": (
        [0.0, -1e-4, math.nan],
        "slip_velocity must be a finite number in (0.0, inf]",
    ),
    "damping": ([-1.0, math.inf, math.nan], "damping must be a finite number in [0.0, inf]"),
    "sections": ([0, -3, 100001, 2**31], "sections must be an integer in [1, 100000]"),
}


@given(st.sampled_from(sorted(SETTINGS)), st.data())
def test_bad_model_settings_raise_naming_the_setting(name, data):
    values, message = SETTINGS[name]
    value = data.draw(st.sampled_from(values))
    with pytest.raises(ValueError, match="^" + re.escape(message) + ", got "):
        ThreadModel(ThreadGeometry.paper(), **{name: value})


PAPER_MODEL = ThreadModel(ThreadGeometry.paper())
shapes = st.lists(st.integers(0, 6), min_size=0, max_size=3).map(tuple)


@given(shapes)
def test_a_pose_of_the_wrong_shape_is_rejected(shape):
    assume(shape != (4, 4))
    with pytest.raises(ValueError, match=re.escape("X_hs must have shape (4, 4), got ")):
        PAPER_MODEL.wrench(np.zeros(shape))


@given(
    st.lists(floats(-2.0, 2.0), min_size=16, max_size=16),
    st.integers(0, 15),
    st.sampled_from([math.nan, math.inf, -math.inf, None]),
)
def test_a_non_rigid_or_non_finite_pose_is_rejected(entries, k, bad):
    X = np.array(entries).reshape(4, 4)
    if bad is not None:
        X.flat[k] = bad
        with pytest.raises(ValueError, match="^X_hs must be finite$"):
            PAPER_MODEL.wrench(X)
        return
    R = X[:3, :3]
    rigid = (
        np.abs(X[3] - [0, 0, 0, 1]).max() <= 1e-9
        and np.abs(R.T @ R - np.eye(3)).max() <= 1e-6
        and np.linalg.det(R) > 0
    )
    assume(not rigid)
    with pytest.raises(ValueError, match=r"^X_hs must be a (homogeneous|rigid) transform"):
        PAPER_MODEL.wrench(X)


@given(shapes, st.sampled_from([None, math.nan, math.inf]))
def test_a_bad_twist_is_rejected(shape, bad):
    if bad is None:
        assume(shape != (6,))
        with pytest.raises(ValueError, match=re.escape("V_hs must have shape (6,), got ")):
            PAPER_MODEL.wrench(np.eye(4), np.zeros(shape))
    else:
        V = np.zeros(6)
        V[len(shape) % 6] = bad
        with pytest.raises(ValueError, match="^V_hs must be finite$"):
            PAPER_MODEL.wrench(np.eye(4), V)


def test_the_oracle_and_a_rotation_helper_agree_on_a_known_case():
    """Guards the fuzz oracles themselves: a unit-square overlap and a quarter turn."""
    screw = np.array([[2.0, 0.0], [2.0, 1.0]])
    hole = np.array([[1.0, 0.0], [1.0, 1.0]])
    assert exact_overlap_area(screw, hole) == 1.0
    np.testing.assert_allclose(rotation([0, 0, 1], math.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-15)
