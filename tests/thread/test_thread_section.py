"""Axial sections: profiles, penetration regions and their areas against independent oracles."""

import math

import numpy as np
import pytest
from screwsim import ThreadGeometry, ThreadModel
from screwsim.reference import thread_numpy as ref
from thread_poses import exact_overlap_area, polygon_area_centroid, random_pose, tilted


@pytest.fixture(scope="module")
def model():
    return ThreadModel(ThreadGeometry.paper())


def test_overlap_area_equals_the_exact_integral_over_1000_random_poses(model):
    rng = np.random.default_rng(20240601)
    touching = 0
    for _ in range(1000):
        X = random_pose(model, rng)
        sec = model.section(rng.uniform(0.0, 2 * math.pi), X)
        exact = exact_overlap_area(sec.screw_profile, sec.hole_profile)
        assert sec.overlap_area == pytest.approx(exact, rel=1e-9, abs=1e-21)
        touching += exact > 0
    assert touching > 400  # the poses do test the sweep


def test_overlap_area_equals_shapely_polygon_intersection():
    shapely = pytest.importorskip("shapely")
    model = ThreadModel(ThreadGeometry.paper())
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(150):
        X = random_pose(model, rng)
        sec = model.section(rng.uniform(0.0, 2 * math.pi), X)
        sp, hp = sec.screw_profile, sec.hole_profile
        if len(sp) == 0:  # out of the hole: no screw in the section
            assert model.pose_domain(X) == "out_of_hole" and sec.overlap_area == 0.0
            continue
        far = 1.0  # m, beyond everything
        screw = shapely.Polygon(np.vstack([[0.0, sp[0, 1]], sp, [0.0, sp[-1, 1]]]))
        wall = shapely.Polygon(np.vstack([hp, [far, hp[-1, 1]], [far, hp[0, 1]]]))
        area = screw.intersection(wall).area
        assert sec.overlap_area == pytest.approx(area, rel=1e-8, abs=1e-20)
        checked += area > 0
    assert checked > 50


def test_regions_are_counter_clockwise_polygons_with_the_reported_area_and_centroid(model):
    rng = np.random.default_rng(3)
    n_regions = 0
    for _ in range(200):
        sec = model.section(rng.uniform(0, 2 * math.pi), random_pose(model, rng))
        assert len(sec.regions) == len(sec.region_areas) == len(sec.region_centroids)
        for poly, a, c in zip(sec.regions, sec.region_areas, sec.region_centroids):
            area, centroid = polygon_area_centroid(poly)
            assert area == pytest.approx(a, rel=1e-9)
            assert centroid == pytest.approx(c, rel=1e-9, abs=1e-12)
            n_regions += 1
        assert sum(sec.region_areas) == pytest.approx(sec.overlap_area, rel=1e-12, abs=1e-24)
    assert n_regions > 500


def test_profiles_are_ordered_along_the_axis(model):
    rng = np.random.default_rng(11)
    for _ in range(100):
        sec = model.section(rng.uniform(0, 2 * math.pi), random_pose(model, rng))
        assert sec.screw_profile.shape[1] == sec.hole_profile.shape[1] == 2
        assert np.all(np.diff(sec.screw_profile[:, 1]) > 0)
        assert np.all(np.diff(sec.hole_profile[:, 1]) > 0)


def test_hole_profile_is_the_exact_right_hand_helix_cut():
    g = ThreadGeometry.paper()
    m = ThreadModel(g)
    h = m.hole
    for phi in (0.0, 1.0, 4.0):
        hp = m.section(phi, m.centred_pose(-5.0)).hole_profile  # (the screw out of the hole)
        assert hp[0, 1] == 0.0 and hp[-1, 1] == pytest.approx(m.hole_depth, abs=1e-15)
        inner = hp[1:-1]
        # groove bottoms (major radius) at z = kappa phi + n p, inner crests half a pitch off
        phase = (g.lead_per_radian * phi) % g.pitch
        crest = inner[np.isclose(inner[:, 0], h.major_radius)]
        root = inner[np.isclose(inner[:, 0], h.minor_radius)]
        assert len(crest) + len(root) == len(inner)
        assert np.allclose(((crest[:, 1] - phase) / g.pitch + 0.5) % 1.0 - 0.5, 0.0, atol=1e-9)
        assert np.allclose(((root[:, 1] - phase) / g.pitch) % 1.0 - 0.5, 0.0, atol=1e-9)


def test_aligned_screw_section_is_the_hole_profile_shrunk_by_1_07():
    """In the centred pose the screw's crests sit in the hole's grooves, at every angle."""
    g = ThreadGeometry.paper()
    m = ThreadModel(g)
    X = m.centred_pose(12.25)
    for phi in np.linspace(0, 2 * math.pi, 7):
        sec = m.section(phi, X)
        sp = sec.screw_profile[1:-1]
        crest = sp[np.isclose(sp[:, 0], g.major_radius, atol=1e-12)]
        phase = (g.lead_per_radian * phi) % g.pitch
        assert len(crest) >= 15
        assert np.allclose(((crest[:, 1] - phase) / g.pitch + 0.5) % 1.0 - 0.5, 0.0, atol=1e-9)
        assert sec.overlap_area == 0.0 and sec.regions == []


def _helix_plane_vertex(g, X, phi, vertex):
    """The exact intersection of the screw's crest or root helix nearest to ``vertex`` with the
    plane of the section (Newton's method on the helix angle)."""
    R, t = X[:3, :3], X[:3, 3]
    e_rho = np.array([math.cos(phi), math.sin(phi), 0.0])
    m = np.array([-math.sin(phi), math.cos(phi), 0.0])
    q = R.T @ (vertex[0] * e_rho + np.array([0.0, 0.0, vertex[1]]) - t)
    radius = math.hypot(q[0], q[1])
    crest = abs(radius - g.major_radius) < abs(radius - g.minor_radius)
    r = g.major_radius if crest else g.minor_radius
    kappa, p = g.lead_per_radian, g.pitch
    th = math.atan2(q[1], q[0])
    u0 = (0.0 if crest else 0.5 * p) + p * round(
        (q[2] - (0.0 if crest else 0.5 * p) - kappa * th) / p
    )
    for _ in range(50):
        c, s = math.cos(th), math.sin(th)
        f = m @ (R @ np.array([r * c, r * s, u0 + kappa * th]) + t)
        th -= f / (m @ (R @ np.array([-r * s, r * c, kappa])))
    P = R @ np.array([r * math.cos(th), r * math.sin(th), u0 + kappa * th]) + t
    return np.array([P @ e_rho, P[2]])


@pytest.mark.parametrize(
    "offset, tilt, bound_um",
    [(0.1e-3, 0.0, 0.01), (0.3e-3, 0.0, 0.05), (0.2e-3, 0.01, 0.05), (0.3e-3, 0.02, 0.3)],
)
def test_screw_vertices_lie_on_the_true_helices_of_a_tilted_offset_screw(offset, tilt, bound_um):
    """The paper ignores the mismatch between the screw's and the hole's section planes; our
    vertices are turned along their helix onto the plane (documented bound O(r delta^3))."""
    g = ThreadGeometry.paper()
    m = ThreadModel(g)
    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(10):
        X = m.centred_pose(rng.uniform(10, 15))
        d = rng.normal(size=2)
        X[:2, 3] += offset * d / np.linalg.norm(d)
        X = tilted(X, [*rng.normal(size=2), 0.0], tilt, [0.0, 0.0, X[2, 3] - 0.5 * g.length])
        phi = rng.uniform(0, 2 * math.pi)
        for v in m.section(phi, X).screw_profile[1:-1]:
            worst = max(worst, np.abs(_helix_plane_vertex(g, X, phi, v) - v).max())
    assert worst < bound_um * 1e-6


def test_section_equals_the_numpy_reference(model):
    rng = np.random.default_rng(99)
    for _ in range(60):
        X = random_pose(model, rng)
        phi = rng.uniform(-10, 10)
        a = model.section(phi, X)
        b = ref.section(model.screw, model.hole, phi, X)
        assert a.screw_profile.shape == b["screw_profile"].shape
        assert a.hole_profile.shape == b["hole_profile"].shape
        assert np.abs(a.screw_profile - b["screw_profile"]).max() < 1e-9 * model.screw.major_radius
        assert np.abs(a.hole_profile - b["hole_profile"]).max() < 1e-9 * model.screw.major_radius
        assert a.overlap_area == pytest.approx(b["overlap_area"], rel=1e-9, abs=1e-21)
        assert len(a.regions) == len(b["regions"])
        assert a.region_areas == pytest.approx(b["region_areas"], rel=1e-9, abs=1e-21)
        assert a.region_centroids == pytest.approx(b["region_centroids"], rel=1e-9, abs=1e-12)
        for pa, pb in zip(a.regions, b["regions"]):
            assert pa.shape == pb.shape
            assert np.abs(pa - pb).max() < 1e-9 * model.screw.major_radius


def test_a_screw_above_the_hole_has_no_section_overlap(model):
    X = model.centred_pose(-0.5)  # its tip half a pitch above the entry plane
    for phi in np.linspace(0, 2 * math.pi, 5):
        assert model.section(phi, X).overlap_area == 0.0
