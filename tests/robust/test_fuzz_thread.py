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
    scale = np.linalg.norm(w[:3]) * kappa + np.linalg.norm(w[3:]) + 1e-300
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
    scale = (np.linalg.norm(w[:3]) * kappa + np.linalg.norm(w[3:])) * abs(omega) + 1e-300
    assert power <= 1e-11 * scale


@given(st.data())
def test_any_rigid_pose_gives_a_finite_wrench(data):
    model = data.draw(models())
    X = data.draw(wild_poses(model))
    d = model.wrench_details(X, data.draw(twists()))
    event("contact" if d.pieces else "no contact")
    assert np.all(np.isfinite(d.wrench)) and d.normal_sum >= 0 and d.overlap_volume >= 0
    sec = model.section(data.draw(floats(0.0, 2 * math.pi)), X)
    assert np.isfinite(sec.overlap_area) and sec.overlap_area >= 0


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
