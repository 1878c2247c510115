"""The wrench of the hole on the screw: against the NumPy reference and classical screw mechanics."""

import math

import numpy as np
import pytest
from screwsim import ThreadGeometry, ThreadModel
from screwsim.reference import thread_numpy as ref
from thread_poses import random_pose, random_twist, screw_motion_twist, tilted

PAPER = ThreadGeometry.paper()


@pytest.fixture(scope="module")
def model():
    return ThreadModel(PAPER)


def _loaded_pose(model, turns, push):
    """Concentric screw pushed ``push`` (m) beyond the free play, into the hole if > 0."""
    play = model.axial_free_play
    return model.centred_pose(turns, axial_offset=math.copysign(play + abs(push), push))


def _offset_pose(model, turns, offset, angle, axial_offset=0.0):
    """A centred pose moved ``offset`` (m) off the hole's axis in the direction ``angle``."""
    X = model.centred_pose(turns, axial_offset=axial_offset)
    X[:2, 3] += offset * np.array([math.cos(angle), math.sin(angle)])
    return X


def _reference_wrench(model, X, V):
    """The NumPy reference's wrench and by-products for ``model``'s settings."""
    return ref.wrench(
        model.screw, model.hole, X, V, stiffness=model.stiffness, friction=model.friction,
        slip_velocity=model.slip_velocity, sections=model.sections, damping=model.damping,
        refine=model.refine,
    )


# -- the reference ------------------------------------------------------------------------


def _compare_with_reference(model, rng, poses, turns):
    """Wrench and by-products of ``poses`` random poses and twists against the reference, to
    1e-9; returns how many had a wrench above 1 mN and how many were refined."""
    compared = refined = 0
    for _ in range(poses):
        X = random_pose(model, rng, max_offset=3e-4, max_tilt=0.02, turns=turns)
        V = random_twist(rng)
        d = model.wrench_details(X, V)
        w_ref, det = _reference_wrench(model, X, V)
        f_scale = max(np.linalg.norm(w_ref[:3]), 1e-30)
        t_scale = max(np.linalg.norm(w_ref[3:]), 1e-30)
        assert np.abs(d.wrench[:3] - w_ref[:3]).max() <= 1e-9 * f_scale
        assert np.abs(d.wrench[3:] - w_ref[3:]).max() <= 1e-9 * t_scale
        assert d.normal_sum == pytest.approx(det["normal_sum"], rel=1e-9, abs=1e-300)
        assert d.friction_sum == pytest.approx(det["friction_sum"], rel=1e-9, abs=1e-300)
        assert d.overlap_volume == pytest.approx(det["overlap_volume"], rel=1e-9, abs=1e-300)
        assert np.abs(d.normal_force - det["normal_force"]).max() <= 1e-9 * f_scale
        assert np.abs(d.friction_force - det["friction_force"]).max() <= 1e-9 * max(
            det["friction_sum"], 1e-30
        )
        compared += f_scale > 1e-3
        refined += d.refined_intervals > 0
    return compared, refined


@pytest.mark.parametrize("damping, refine", [(0.0, 1), (30.0, 1), (0.0, None), (30.0, None)])
def test_wrench_equals_the_numpy_reference(damping, refine):
    """Plain sections (refine 1) and the default refinement, whose flagged intervals and
    flanks the reference chooses by its own rules (reference.thread_numpy.refined_intervals)."""
    kw = {} if refine is None else {"refine": refine}
    model = ThreadModel(PAPER, friction=0.2, damping=damping, **kw)
    compared, refined = _compare_with_reference(model, np.random.default_rng(2024), 40, (1, 15))
    assert compared > 20
    if model.refine > 1:
        assert refined >= 5  # the poses exercise the refinement


def test_more_than_64_sections_with_refinement_equal_the_numpy_reference():
    """The flanks' contacts are bit sets over the sections, one 64-bit word per flank up to 64
    sections and several beyond (a run's length then found section by section): 72 refined
    sections against the reference, on poses whose contact runs are refined."""
    model = ThreadModel(PAPER, friction=0.2, sections=72, refine=4)
    _, refined = _compare_with_reference(model, np.random.default_rng(72), 12, (1, 6))
    assert refined >= 3


def test_a_hole_too_deep_to_store_gives_the_same_wrench_bit_for_bit():
    """The model stores the hole's base-section profiles when they fit (sections x vertices
    <= 2^20) and writes them per call when not; a 100 m deep hole (77 000 turns) is not
    stored, and near the entry it must give exactly the wrench of the paper's hole."""
    rng = np.random.default_rng(21)
    depth = 100.0
    for refine in (1, 4):
        near = ThreadModel(PAPER, refine=refine)
        deep = ThreadModel(PAPER, refine=refine, hole_depth=depth)
        # (cpp MaxProfileVertices: 2 ceil(depth / pitch) + 8 vertices per base section)
        assert deep.sections * (2 * math.ceil(depth / PAPER.pitch) + 8) > 2**20
        bottom = near.hole_depth / PAPER.pitch  # turns; keep the tip a turn above it
        for _ in range(40):
            X, V = random_pose(near, rng, turns=(-1.0, bottom - 1.0)), random_twist(rng)
            assert np.array_equal(near.wrench(X, V), deep.wrench(X, V))


def test_a_screw_sunk_deep_in_its_hole_equals_the_reference_and_the_unstored_hole():
    """A 3-turn screw wholly inside a 40-turn hole, 10 to 35 turns deep: each base section's
    sweep starts from the stored hole profile's vertex near the screw's first z (not from the
    entry), so the wrench must equal the reference and, bit for bit, the wrench with a hole
    too deep to store (whose profiles are written per section for the screw's window)."""
    short = PAPER.replace(length=3 * PAPER.pitch)
    rng = np.random.default_rng(35)
    for refine in (1, 4):
        stored = ThreadModel(short, refine=refine, friction=0.2, hole_depth=40 * PAPER.pitch)
        unstored = ThreadModel(short, refine=refine, friction=0.2, hole_depth=100.0)
        compared, _ = _compare_with_reference(stored, rng, 12, (10.0, 35.0))
        assert compared >= 6
        loaded = 0
        for _ in range(30):
            X = random_pose(stored, rng, turns=(10.0, 35.0))
            V = random_twist(rng)
            w = stored.wrench(X, V)
            assert np.array_equal(w, unstored.wrench(X, V))
            loaded += np.linalg.norm(w[:3]) > 1e-3
        assert loaded >= 15


def test_batch_equals_single_calls_bit_for_bit(model):
    rng = np.random.default_rng(1)
    X = np.array([random_pose(model, rng) for _ in range(25)])
    V = np.array([random_twist(rng) for _ in range(25)])
    batch = model.wrench_batch(X, V)
    assert batch.shape == (25, 6)
    for i in range(25):
        assert np.array_equal(batch[i], model.wrench(X[i], V[i]))
    assert np.array_equal(model.wrench_batch(X), model.wrench_batch(X, np.zeros((25, 6))))


def test_a_screw_at_rest_feels_no_friction(model):
    X = _loaded_pose(model, 12.3, 40e-6)
    d = model.wrench_details(X)
    assert d.friction_sum == 0.0 and np.array_equal(d.friction_force, np.zeros(3))
    assert np.array_equal(model.wrench(X), model.wrench(X, np.zeros(6)))


# -- by-products ----------------------------------------------------------------------------


def test_normal_load_is_stiffness_times_overlap_volume_and_scales_with_it():
    rng = np.random.default_rng(4)
    a = ThreadModel(PAPER, stiffness=3e8, friction=0.1)
    b = ThreadModel(PAPER, stiffness=6e8, friction=0.1)
    for _ in range(10):
        X = random_pose(a, rng, turns=(5, 14))
        V = random_twist(rng)
        da, db = a.wrench_details(X, V), b.wrench_details(X, V)
        assert da.normal_sum == pytest.approx(3e8 * da.overlap_volume, rel=1e-12)
        assert db.wrench == pytest.approx(2 * da.wrench, rel=1e-12, abs=1e-15)
        if da.pieces:
            assert a.hole.minor_radius * 0.9 < da.contact_radius < a.screw.major_radius * 1.02


def test_fast_sliding_friction_is_coulomb_and_slow_sliding_is_viscous():
    m = ThreadModel(PAPER, friction=0.2, slip_velocity=1e-4)
    X = _loaded_pose(m, 12.3, 40e-6)
    fast = m.wrench_details(X, screw_motion_twist(PAPER, 2.0))  # ~9 mm/s at the flank
    assert fast.friction_sum == pytest.approx(0.2 * fast.normal_sum, rel=1e-3)
    slow1 = m.wrench_details(X, screw_motion_twist(PAPER, 1e-4))  # ~0.5 um/s
    slow2 = m.wrench_details(X, screw_motion_twist(PAPER, 2e-4))
    assert slow1.friction_sum < 0.01 * 0.2 * slow1.normal_sum
    assert slow2.friction_sum == pytest.approx(2 * slow1.friction_sum, rel=1e-3)


def test_friction_dissipates_along_the_screw_motion():
    """Normal forces do no work on the screw motion (the flanks are helicoids of lead p), so
    the thread's power on a turning, advancing concentric screw is the friction's: negative,
    about -(friction force) x (sliding speed at the contact radius)."""
    rng = np.random.default_rng(8)
    lossless = ThreadModel(PAPER, friction=0.0)
    m = ThreadModel(PAPER, friction=0.15)
    for _ in range(10):
        X = _loaded_pose(m, rng.uniform(8, 14), rng.choice([-1, 1]) * rng.uniform(5e-6, 50e-6))
        omega = rng.choice([-1, 1]) * rng.uniform(0.5, 3.0)
        V = screw_motion_twist(PAPER, omega)
        w0 = lossless.wrench(X, V)
        assert abs(w0 @ V) < 1e-12 * np.linalg.norm(w0[:3]) * abs(omega) * PAPER.major_radius
        d = m.wrench_details(X, V)
        speed = abs(omega) * math.hypot(d.contact_radius, PAPER.lead_per_radian)
        assert d.wrench @ V == pytest.approx(-d.friction_sum * speed, rel=0.01)


def test_normal_damping_resists_the_approach_and_never_pulls():
    """Hunt-Crossley: N = max(0, k V (1 + d v_n)); the axial force is larger while the screw
    pushes into the flank than while it backs out (hysteresis), and vanishes when it backs
    out faster than 1/d."""
    m = ThreadModel(PAPER, friction=0.0, damping=50.0)  # 1/d = 20 mm/s
    X = _loaded_pose(m, 12.3, 40e-6)  # pushed into the hole (+h_z)
    still = m.wrench(X)[2]
    pushing = m.wrench(X, [0, 0, 5e-3, 0, 0, 0])[2]  # moving further in at 5 mm/s
    backing = m.wrench(X, [0, 0, -5e-3, 0, 0, 0])[2]
    fleeing = m.wrench_details(X, [0, 0, -0.1, 0, 0, 0])
    assert pushing < still < backing < 0
    n_z = math.cos(PAPER.flank_angle)  # axial part of the flank normal (lead neglected)
    assert pushing / still == pytest.approx(1 + 50.0 * 5e-3 * n_z, rel=0.01)
    # (only the few regions whose centroid lies past a crest, on the other flank, remain)
    assert fleeing.normal_sum < 1e-3 * m.wrench_details(X).normal_sum
    undamped = ThreadModel(PAPER, friction=0.0)
    assert m.wrench(X, [0, 0, 5e-3, 0, 0, 0]) != pytest.approx(
        undamped.wrench(X, [0, 0, 5e-3, 0, 0, 0])
    )
    assert m.wrench(X) == pytest.approx(undamped.wrench(X), rel=1e-15)


# -- concentric screw: free play and axial stiffness ---------------------------------------


def test_axial_free_play_is_the_smallest_flank_gap():
    m = ThreadModel(PAPER)
    h = m.hole
    s, sh = PAPER.flank_slope, h.flank_slope
    gap = min(
        (h.major_radius - r) / sh - (PAPER.major_radius - r) / s
        for r in (h.minor_radius, PAPER.major_radius)
    )
    assert m.axial_free_play == pytest.approx(gap, rel=1e-12)
    assert m.axial_free_play == pytest.approx(0.65e-3 * (1 - (5.0 - 4.066) / 1.2), rel=1e-9)


@pytest.mark.parametrize("turns", [3.0, 9.4, 13.08, 15.0])
def test_concentric_screw_has_a_free_play_band_with_zero_wrench(model, turns):
    play = model.axial_free_play
    for k in np.linspace(-0.999, 0.999, 9):
        X = model.centred_pose(turns, axial_offset=k * play)
        assert np.array_equal(model.wrench(X, screw_motion_twist(PAPER, 1.0)), np.zeros(6))
    for sign in (-1, 1):
        assert model.wrench(model.centred_pose(turns, axial_offset=sign * 1.001 * play))[2] != 0


@pytest.mark.parametrize("direction", [1, -1])
def test_outside_the_free_play_the_axial_force_restores_and_grows_with_the_push(model, direction):
    pushes = np.linspace(1e-6, 80e-6, 30)
    fz = np.array([model.wrench(_loaded_pose(model, 13.08, direction * e))[2] for e in pushes])
    assert np.all(-direction * fz > 0)  # pushed into the hole (+h_z) it is pushed back out
    assert np.all(np.diff(-direction * fz) > 0)


def test_axial_stiffness_reports_tangent_and_secant_at_the_loads(model):
    st = model.axial_stiffness([1.0, 5.0, 10.0], turns=13.08)
    play = model.axial_free_play
    for load, x, kt, ks in zip(st.load, st.displacement, st.tangent, st.secant):
        f = lambda e: -model.wrench(model.centred_pose(13.08, axial_offset=e))[2]
        assert f(x) == pytest.approx(load, rel=1e-6)
        assert kt == pytest.approx((f(x + 1e-7) - f(x - 1e-7)) / 2e-7, rel=1e-2)
        assert ks == pytest.approx(load / (x - play), rel=1e-12)
    assert st.free_play == play
    assert st.engaged_turns == pytest.approx(13.08)


def test_default_stiffness_carries_a_clamp_load_and_holds_5_newton_without_sinking(model):
    """Decision (THREAD_MODEL.md, "Stiffness"): k is set by the largest axial load the thread
    carries before its flanks slide past each other (stripping): F = k V is bounded by the
    largest overlap, so a soft k strips under a modest clamp load (7e8 N/m^3: 53 N). The
    default carries > 700 N (the run-to-seat clamp load is ~250 N at 0.5 N m); 5 N then sinks
    the screw < 1 % of a pitch past the free play."""
    turns = 17e-3 / PAPER.pitch
    pushes = np.linspace(model.axial_free_play, 0.5 * PAPER.pitch, 200)
    force = [-model.wrench(model.centred_pose(turns, axial_offset=e))[2] for e in pushes]
    assert max(force) > 700.0
    st = model.axial_stiffness([5.0], turns=turns)
    assert st.displacement[0] - st.free_play < 0.01 * PAPER.pitch
    assert 5e5 < st.tangent[0] < 2e6


# -- lateral offset and tilt ----------------------------------------------------------------


@pytest.mark.parametrize("angle", [0.0, 1.0, 2.5, 4.0])
def test_lateral_offset_gives_a_restoring_lateral_force_that_grows(model, angle):
    """Beyond the lateral free play (~0.27 mm) the hole pushes the screw back. Near the onset
    the contact arc is narrower than the section spacing (30 deg at 12 sections); over 24
    directions the default keeps the force within cos 0.998 of the offset (plain 12 sections:
    0.997; 0.69 with the paper's one-normal rule, which flipped the axial force of the regions
    around the roots), and 400 plain sections are exact to 1 %."""
    d = np.array([math.cos(angle), math.sin(angle), 0.0])
    fine = ThreadModel(PAPER, sections=400)
    previous = 0.0
    for offset in (0.29e-3, 0.30e-3, 0.32e-3, 0.34e-3):
        X = _offset_pose(model, 12.3, offset, angle)
        f = model.wrench(X)[:3]
        assert f @ d < -0.95 * np.linalg.norm(f)
        assert -(f @ d) > previous
        previous = -(f @ d)
        f = fine.wrench(X)[:3]
        assert f @ d < -0.99 * np.linalg.norm(f)


def _root_contact_regions(model, X):
    """The reference's regions that span a screw root holding the hole's crest (their
    facing strips lie on both screw flanks: slope strictly between -s and s)."""
    s = PAPER.flank_slope
    out = []
    for phi in np.linspace(0.0, 2 * math.pi, 90, endpoint=False):
        sec = ref._labelled_section(model.screw, model.hole, X, phi)[0]
        out += [r for r in sec if abs(r["slope"]) < 0.99 * s]
    return out


def test_a_hole_crest_in_the_screw_root_pushes_on_both_flanks_as_the_reference_does():
    """0.28-0.32 mm off the axis the hole's crests reach into the screw's roots (radial root
    clearance 0.27 mm): such a region presses on both screw flanks, its slope is their mean
    weighted by the facing strips' volume and its force the sum of both flanks' (shorter than
    k V). C++ = reference to 1e-9 on these poses, and they do reach that case."""
    model = ThreadModel(PAPER, friction=0.2)
    rng = np.random.default_rng(31)
    mixed = 0
    for offset in (0.28e-3, 0.30e-3, 0.32e-3):
        a = rng.uniform(0, 2 * math.pi)
        X = _offset_pose(model, rng.uniform(6, 14), offset, a,
                         axial_offset=rng.uniform(-2e-5, 2e-5))
        V = random_twist(rng)
        mixed += len(_root_contact_regions(model, X))
        w = model.wrench(X, V)
        w_ref, _ = _reference_wrench(model, X, V)
        np.testing.assert_allclose(w[:3], w_ref[:3], rtol=0, atol=1e-9 * np.linalg.norm(w_ref[:3]))
        np.testing.assert_allclose(w[3:], w_ref[3:], rtol=0, atol=1e-9 * np.linalg.norm(w_ref[3:]))
    assert mixed > 0


def test_lateral_contact_is_continuous_along_the_offset_direction(model):
    """No jumps when the lateral offset turns round the axis at 0.3 mm (the hole's crests in
    the screw's roots): with one normal per region from the screw segment under its centroid
    (the paper's rule) the axial force of a region flips sign when its centroid crosses the
    root, and the wrench jumped by ~80 times its typical step; the facing-weighted slope
    moves continuously between the flanks."""
    n = 400
    W = []
    for a in np.linspace(0.0, 0.5, n):
        W.append(model.wrench(_offset_pose(model, 11.0, 0.3e-3, a)))
    steps = np.linalg.norm(np.diff(np.array(W)[:, :3], axis=0), axis=1)
    assert steps.max() < 4 * np.median(steps)


def test_lateral_contact_converges_with_the_sections():
    """A continuous integrand: 1024 plain sections are within 0.1 % of 4096 at lateral
    contact (the paper's one-normal rule left 0.2-1 % there, converging only as 1 / N)."""
    rng = np.random.default_rng(8)
    coarse, fine = ThreadModel(PAPER, sections=1024, refine=1), ThreadModel(PAPER, sections=4096, refine=1)
    for _ in range(4):
        a, turns, axial = rng.uniform(0, 2 * math.pi), rng.uniform(8, 14), rng.uniform(-2e-5, 2e-5)
        X = _offset_pose(coarse, turns, rng.uniform(0.28e-3, 0.32e-3), a, axial_offset=axial)
        V = screw_motion_twist(PAPER, 1.0)
        w0, w1 = coarse.wrench(X, V), fine.wrench(X, V)
        assert np.linalg.norm(w0[:3] - w1[:3]) < 1e-3 * max(np.linalg.norm(w1[:3]), 1.0)


@pytest.mark.parametrize("angle", [0.0, 2.0, 4.5])
def test_tilt_gives_a_restoring_moment_that_grows(model, angle):
    axis = np.array([math.cos(angle), math.sin(angle), 0.0])
    turns = 12.3
    pivot = [0.0, 0.0, 0.5 * turns * PAPER.pitch]  # middle of the engagement
    moments = []
    for tilt in (0.024, 0.027, 0.030):
        X = tilted(model.centred_pose(turns), axis, tilt, pivot)
        w = model.wrench(X)
        tau = w[3:] + np.cross(X[:3, 3] - pivot, w[:3])  # about the pivot
        assert tau @ axis < -0.9 * np.linalg.norm(tau)
        moments.append(-(tau @ axis))
    assert moments[0] > 0 and moments[0] < moments[1] < moments[2]


@pytest.mark.parametrize("turns", [10.0, 12.0, 13.0])
def test_a_helix_under_axial_load_has_a_small_tilting_moment(turns):
    """Physics, not error: the radial force components act at heights that rise with the helix
    angle, so an axially loaded helix of whole turns has a lateral moment about the middle of
    the engagement of about F tan(alpha) p / 2 pi (measured 0.85-0.90 of it, the ends being
    partial), i.e. ~0.3 % of F c1 for the paper screw, and a lateral force ~0.5 % of F."""
    m = ThreadModel(PAPER, friction=0.0)
    X = _loaded_pose(m, turns, 40e-6)
    w = m.wrench(X)
    centre = np.array([0.0, 0.0, 0.5 * X[2, 3]])
    tau = w[3:] + np.cross(X[:3, 3] - centre, w[:3])
    estimate = abs(w[2]) * math.tan(PAPER.flank_angle) * PAPER.lead_per_radian
    assert 0.8 * estimate < np.hypot(tau[0], tau[1]) < 1.0 * estimate
    assert np.hypot(w[0], w[1]) < 0.01 * abs(w[2])


# -- lead: frictionless torque and torque-tension -------------------------------------------


def test_frictionless_wrench_is_reciprocal_to_the_screw_motion_exactly():
    """tau . s_z + (p / 2 pi) f . s_z = 0 about the screw's axis for every pose."""
    m = ThreadModel(PAPER, friction=0.0)
    rng = np.random.default_rng(6)
    for _ in range(30):
        X = random_pose(m, rng, turns=(2, 15))
        w = m.wrench(X, random_twist(rng))
        s_z = X[:3, 2]
        scale = np.linalg.norm(w[:3]) * PAPER.lead_per_radian + 1e-300
        assert abs(w[3:] @ s_z + PAPER.lead_per_radian * (w[:3] @ s_z)) < 1e-12 * scale


def test_frictionless_axial_torque_is_axial_force_times_lead():
    """|tau_z| = |f_z| p / 2 pi in {h} for a loaded screw with small offsets and tilts (exact
    about the screw's own axis, see above; in {h} the tilt mixes in the lateral components)."""
    m = ThreadModel(PAPER, friction=0.0)
    rng = np.random.default_rng(12)
    for _ in range(30):
        X = _loaded_pose(m, rng.uniform(4, 15), rng.choice([-1, 1]) * rng.uniform(5e-6, 60e-6))
        X[:2, 3] += rng.uniform(-3e-5, 3e-5, 2)
        X = tilted(X, [*rng.normal(size=2), 0.0], rng.uniform(0, 2e-4), [0, 0, 0.5 * X[2, 3]])
        w = m.wrench(X, screw_motion_twist(PAPER, rng.uniform(-2, 2)))
        assert abs(w[5]) == pytest.approx(abs(w[2]) * PAPER.lead_per_radian, rel=5e-3)


@pytest.mark.parametrize("mu", [0.05, 0.1, 0.15, 0.3, 0.5])
@pytest.mark.parametrize("tensioned", [True, False])
@pytest.mark.parametrize("omega", [1.0, -1.0])
def test_turning_torque_follows_the_power_screw_relation(mu, tensioned, omega):
    """T = F r_m (l +- pi mu d_m sec a) / (pi d_m -+ mu l sec a) with r_m = d_m / 2 the model's
    normal-force-weighted contact radius and a its flank angle, tan a = p / (2 (c1 - c2)).
    Upper signs ('raising'; tightening a tensioned screw) when the thread's axial force on
    the screw points along its advance, lower signs otherwise (loosening it)."""
    m = ThreadModel(PAPER, friction=mu)
    # tensioned: the thread pulls the screw into the hole (as a seated, clamped screw)
    X = _loaded_pose(m, 12.3, -40e-6 if tensioned else 40e-6)
    V = screw_motion_twist(PAPER, omega)
    d = m.wrench_details(X, V)
    f_z, torque = d.wrench[2], -d.wrench[5]  # the driver balances the thread's torque
    W, r, lead = abs(f_z), d.contact_radius, PAPER.pitch
    sec = 1.0 / math.cos(PAPER.flank_angle)
    dm = 2 * r
    if f_z * V[2] > 0:  # raising
        expected = W * r * (lead + math.pi * mu * dm * sec) / (math.pi * dm - mu * lead * sec)
    else:
        expected = W * r * (lead - math.pi * mu * dm * sec) / (math.pi * dm + mu * lead * sec)
        expected = -expected
    assert torque == pytest.approx(math.copysign(expected, omega), rel=0.01)


# -- discretization -------------------------------------------------------------------------


def _discretization_poses(m, rng, per_class):
    """Poses of the convergence study (benchmarks/bench_thread.py section 3): axially loaded
    (2-60 um past the free play, up to ~30 um off the axis), at the onset of lateral contact
    (0.26-0.32 mm off the axis) and at the onset of tilt contact (0.018-0.03 rad about the
    middle of the engagement), each with some force (> 0.05 N) and a screw-motion twist."""
    play = m.axial_free_play
    fine = ThreadModel(PAPER, sections=2000, refine=1)
    poses = {"axial": [], "lateral": [], "tilt": []}
    while min(len(v) for v in poses.values()) < per_class:
        turns = rng.uniform(8, 15.3)
        kind = min(poses, key=lambda k: len(poses[k]))
        if kind == "axial":
            X = _loaded_pose(m, turns, rng.choice([-1, 1]) * rng.uniform(2e-6, 60e-6))
            X[:2, 3] += rng.normal(size=2) * 30e-6
        else:
            X = m.centred_pose(turns, axial_offset=rng.uniform(-play, play))
            if kind == "lateral":
                d = rng.normal(size=2)
                X[:2, 3] += d / np.linalg.norm(d) * rng.uniform(0.26e-3, 0.32e-3)
            else:
                a = rng.uniform(0, 2 * math.pi)
                X = tilted(X, [math.cos(a), math.sin(a), 0.0], rng.uniform(0.018, 0.03),
                           [0.0, 0.0, 0.5 * turns * PAPER.pitch])
        V = screw_motion_twist(PAPER, rng.uniform(-2, 2))
        w_inf = fine.wrench(X, V)
        if np.linalg.norm(w_inf[:3]) > 0.05:
            poses[kind].append((X, V, w_inf))
    return poses


def _discretization_error(model, X, V, w_inf):
    """|w - w_inf| relative to max(|w_inf|, 1 N) (force) and max(|tau_inf|, 1 N x c1)."""
    w = model.wrench(X, V)
    ef = np.linalg.norm(w[:3] - w_inf[:3]) / max(np.linalg.norm(w_inf[:3]), 1.0)
    et = np.linalg.norm(w[3:] - w_inf[3:]) / max(np.linalg.norm(w_inf[3:]), PAPER.major_radius)
    return max(ef, et)


def test_default_sections_are_within_one_percent_of_the_converged_wrench():
    """Default sections and refinement against 2000 plain sections, in every class; as many
    plain sections miss 1 % at the onsets of lateral and tilt contact (the contact arcs are
    narrower than the sections' spacing), which the refinement is for."""
    m, plain = ThreadModel(PAPER), ThreadModel(PAPER, refine=1)
    poses = _discretization_poses(m, np.random.default_rng(77), per_class=15)
    worst = {k: max(_discretization_error(m, *p) for p in v) for k, v in poses.items()}
    worst_plain = {k: max(_discretization_error(plain, *p) for p in v) for k, v in poses.items()}
    print(f"\nworst error, default: {worst}; plain {plain.sections} sections: {worst_plain}")
    assert max(worst.values()) < 0.01
    assert max(worst_plain["lateral"], worst_plain["tilt"]) > 0.01
    assert worst_plain["axial"] < 0.01  # loaded all round: no refinement needed


def test_a_contact_at_the_screw_tip_between_two_sections_is_refined():
    """A tilt-onset pose of the convergence study (seed 0, bench_thread.py section 3): a ~15 deg
    contact at the screw's tip lies between two of 12 sections, on a flank that the screw's
    end leaves inside the interval, so it has a gap at one end only. The gap rule used to skip
    such flanks, and every K left 15 mN (1.5 %); it now extrapolates from the other side."""
    turns, a, tilt = 11.551599163113032, 1.622785915787802, 0.019873625776688306
    X = ThreadModel(PAPER).centred_pose(turns, axial_offset=-6.931886599422491e-06)
    X = tilted(X, [math.cos(a), math.sin(a), 0.0], tilt, [0.0, 0.0, 0.5 * turns * PAPER.pitch])
    V = screw_motion_twist(PAPER, 0.8464823155236698)
    w_inf = ThreadModel(PAPER, sections=4096, refine=1).wrench(X, V)

    def error(sections, refine):
        w = ThreadModel(PAPER, sections=sections, refine=refine).wrench(X, V)
        return np.linalg.norm(w[:3] - w_inf[:3])

    assert error(12, 1) > 0.01  # the plain sections miss it (20 mN of 0.07 N)
    assert error(12, 8) < 1e-3
    assert error(12, 6) < 3e-3


def test_refine_one_is_the_plain_trapezoidal_rule():
    """refine=1 integrates N plain sections; with refine K, a pose whose contact runs are all
    refined equals N K plain sections (16 x 4 = 64)."""
    rng = np.random.default_rng(5)
    poses = _discretization_poses(ThreadModel(PAPER), rng, per_class=3)
    for X, V, _ in poses["lateral"]:
        a = ThreadModel(PAPER, sections=16, refine=4).wrench_details(X, V)
        b = ThreadModel(PAPER, sections=64, refine=1).wrench(X, V)
        if a.refined_intervals:
            np.testing.assert_allclose(a.wrench, b, rtol=1e-9, atol=1e-9 * np.abs(b).max())
    X, V, _ = poses["axial"][0]
    assert ThreadModel(PAPER, refine=1).wrench_details(X, V).refined_intervals == 0


def test_wrench_varies_smoothly_along_a_screwing_path(model):
    """No jumps: along a path that turns and pushes the screw, consecutive wrenches differ by
    no more than a few times the typical step."""
    n = 400
    ts = np.linspace(0.0, 1.0, n)
    W = np.array(
        [
            model.wrench(
                _loaded_pose(model, 12.0 + 0.5 * t, 5e-6 + 50e-6 * t),
                screw_motion_twist(PAPER, 1.0),
            )
            for t in ts
        ]
    )
    steps = np.linalg.norm(np.diff(W[:, :3], axis=0), axis=1)
    assert steps.max() < 4 * np.median(steps)


def test_no_wrench_when_the_screw_is_out_of_the_hole(model):
    assert np.array_equal(model.wrench(model.centred_pose(-0.3)), np.zeros(6))
    X = model.centred_pose(5.0)
    X[0, 3] = 0.05  # 5 cm to the side, inside the substrate: not a thread contact
    with pytest.raises(ValueError, match="^X_hs is outside the thread model's domain: the screw "
                       "axis is 0.05 m from the hole axis where the screw is in the hole"):
        model.wrench(X)
    X[2, 3] = -0.03  # ... and lifted out of it: nothing
    assert model.wrench(X).tobytes() == np.zeros(6).tobytes()
