"""The thread model's domain (docs/THREAD_MODEL.md, "Domain"): a screw in its hole. Outside it
the API refuses the pose with a ValueError naming X_hs and the bound, a screw out of the hole
gets an exact zero, and every test depends on distances from the hole axis only."""

import math
import re

import mujoco
import numpy as np
import pytest
import screwsim
from screwsim import ThreadGeometry, ThreadModel
from screwsim.reference import thread_numpy as ref
from screwsim.thread import MAX_ANGULAR_SPEED, MAX_LINEAR_SPEED, MAX_TILT
from thread_poses import rotation, tilted

PAPER = ThreadGeometry.paper()
ZERO = np.zeros(6).tobytes()  # +0.0 everywhere


@pytest.fixture(scope="module")
def model():
    return ThreadModel(PAPER)


def offset(X, distance, angle):
    """X moved by ``distance`` (m) off the hole axis, towards ``angle`` about h_z."""
    Y = X.copy()
    Y[:2, 3] += distance * np.array([math.cos(angle), math.sin(angle)])
    return Y


def radial_message(distance):
    return re.escape(
        f"X_hs is outside the thread model's domain: the screw axis is {distance:g} m from the "
        "hole axis where the screw is in the hole (at most hole.major_radius - "
        "screw.minor_radius = 0.00155 m)"
    )


def tilt_message(tilt):
    return re.escape(
        f"X_hs is outside the thread model's domain: the screw is tilted by {tilt:g} rad from "
        "the hole axis with its thread in the hole (at most 0.523599 rad, 30 deg)"
    )


ANGLES = [0.0, math.pi / 4, math.pi / 2, 2.4, math.pi, 4.5]


@pytest.mark.parametrize("distance", [0.1, 1.0, 1e3, 1e40, 1e300])
def test_a_screw_off_axis_in_the_hole_is_refused_alike_in_every_direction(model, distance):
    """Before: 1 m off along x gave 1.5e6 N and at 45 deg exactly 0 (no section passed through
    the screw), and beyond ~1e300 m NaN. Now every direction, and every entry point (the raw
    binding too), raises the same error."""
    X0 = model.centred_pose(8.0)
    for angle in ANGLES:
        X = offset(X0, distance, angle)
        match = "^" + radial_message(distance) + "$"
        with pytest.raises(ValueError, match=match):
            model.wrench(X)
        with pytest.raises(ValueError, match=match):
            model.wrench_details(X, np.zeros(6))
        with pytest.raises(ValueError, match=match):
            model.section(0.3, X)
        with pytest.raises(ValueError, match=match):
            model._impl.wrench(X)
        batch = "^" + radial_message(distance).replace("X_hs", r"X_hs\[1\]")
        with pytest.raises(ValueError, match=batch):
            model.wrench_batch(np.stack([X0, X]))
        assert model.pose_domain(X) == "outside"
        # lifted out of the hole, the same screw feels nothing, exactly
        X[2, 3] = -0.05
        assert model.wrench(X).tobytes() == ZERO and model.pose_domain(X) == "out_of_hole"


def test_the_radial_bound_is_where_the_screws_core_has_cut_through_the_hole_thread(model):
    d_max = model.max_radial_offset
    assert d_max == model.hole.major_radius - model.screw.minor_radius
    assert d_max == pytest.approx(1.55e-3, rel=1e-12)
    X0 = model.centred_pose(8.0)
    forces = []
    for angle in ANGLES:
        forces.append(np.linalg.norm(model.wrench(offset(X0, d_max * (1 - 1e-9), angle))[:3]))
        with pytest.raises(ValueError, match="^" + radial_message(d_max * (1 + 1e-9))):
            model.wrench(offset(X0, d_max * (1 + 1e-9), angle))
    # a deep interpenetration, alike in every direction (to the sections' sampling)
    assert 300.0 < min(forces) and max(forces) < min(forces) * 1.01


def test_tilt_is_bounded_where_the_thread_is_in_the_hole_and_free_out_of_it(model):
    """A screw standing on its tip at the hole's entry, its band (the axis wherever its section
    can reach the threaded slab) centred on the hole axis: in the domain at 29 deg, refused at
    31 deg; lying on the plate beside the hole (tilt 90 deg, axis c1 above it) or inverted far
    above it: out of the hole, zero."""
    g = model.screw
    for deg, inside in ((29.0, True), (31.0, False)):
        t = math.radians(deg)
        X = model.centred_pose(0.0, axial_offset=0.2e-3)
        mid = -0.5 * (g.major_radius * math.sin(t) + g.pitch)  # the band's middle, about
        Y = tilted(X, [1.0, 0.0, 0.0], t, [0.0, 0.0, mid])
        info = model._impl.pose_domain(Y)
        assert info["tilt"] == pytest.approx(t, abs=1e-12)
        assert info["radial_offset"] < model.max_radial_offset
        if inside:
            assert model.pose_domain(Y) == "in_domain" and np.isfinite(model.wrench(Y)).all()
        else:
            assert model.pose_domain(Y) == "outside"
            with pytest.raises(ValueError, match="^" + tilt_message(t) + "$"):
                model.wrench(Y)
    X = model.centred_pose(8.0)
    for tilt in (math.pi / 2, 2.0, math.pi):  # in the hole: refused
        with pytest.raises(ValueError, match="^" + tilt_message(tilt) + "$"):
            model.wrench(tilted(X, [0.0, 1.0, 0.0], tilt, X[:3, 3]))
    with pytest.raises(ValueError, match="^" + tilt_message(math.pi) + "$"):
        model.wrench(np.eye(4))  # head first into the hole
    lying = np.eye(4)
    lying[:3, :3] = rotation([1.0, 0.0, 0.0], math.pi / 2)  # s_z = -h_y: horizontal
    lying[:3, 3] = [0.02, 0.0, -g.major_radius - 1e-6]  # on the plate, 2 cm from the hole
    inverted = np.eye(4)
    inverted[2, 3] = -0.1
    for X in (lying, inverted):
        assert model.pose_domain(X) == "out_of_hole" and model.wrench(X).tobytes() == ZERO


@pytest.mark.parametrize("z", [-1e300, -1e40, -1.0, "clear above", "clear below", 1.0, 1e300])
@pytest.mark.parametrize("x", [0.0, 3e-3, 1e300])
def test_out_of_the_hole_is_exactly_zero_however_far(model, x, z):
    g = model.screw
    X = model.centred_pose(0.0)
    if z == "clear above":  # the tip a pitch and a nanometre above the entry plane
        z = -(g.pitch + 1e-9)
    elif z == "clear below":  # the head end a pitch below the threaded depth
        z = model.hole_depth + g.length + g.pitch + 1e-9
    X[:3, 3] = [x, -x, z]
    assert model.pose_domain(X) == "out_of_hole"
    V = np.array([1.0, -2.0, 3.0, 10.0, -20.0, 30.0])
    assert model.wrench(X, V).tobytes() == ZERO
    assert model.wrench_batch(X[None], V[None]).tobytes() == ZERO
    d = model.wrench_details(X, V)
    assert d.wrench.tobytes() == ZERO and d.pieces == 0 and d.refined_intervals == 0
    assert d.normal_sum == d.friction_sum == d.overlap_volume == d.contact_radius == 0.0
    sec = model.section(1.0, X)
    assert sec.screw_profile.shape == (0, 2) and sec.regions == [] and sec.overlap_area == 0.0
    assert len(sec.hole_profile) > 2 and np.isfinite(sec.hole_profile).all()


def test_twists_past_the_bounds_are_refused(model):
    assert (MAX_LINEAR_SPEED, MAX_ANGULAR_SPEED, MAX_TILT) == (1e3, 1e4, math.pi / 6)
    X = model.centred_pose(8.0, axial_offset=2e-4)
    for V in ([1e3, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, -1e4], [0, -1e3, 0, 1e4, 0, 0]):
        assert np.isfinite(model.wrench(X, V)).all()  # at the bounds
    for V, v, w in (([1001.0, 0, 0, 0, 0, 0], "1001", "0"),
                    ([0, 0, 0, 0, 1.00001e4, 0], "0", "10000.1"),
                    ([1e304, 0, 0, 1e304, 0, 0], "1e+304", "1e+304"),
                    ([1e308, 1e308, 0, 0, 0, 0], "1.41421e+308", "0")):
        message = (f"V_hs must have |v| <= 1000 m/s and |w| <= 10000 rad/s (the thread "
                   f"model's domain), got |v| = {v} m/s, |w| = {w} rad/s")
        with pytest.raises(ValueError, match="^" + re.escape(message) + "$"):
            model.wrench(X, V)
        with pytest.raises(ValueError, match="^" + re.escape(message.replace("V_hs", "V_hs[1]"))):
            model.wrench_batch(np.stack([X, X]), np.stack([np.zeros(6), V]))
    # out of the hole too: the twist is checked first, whatever the pose
    with pytest.raises(ValueError, match=r"^V_hs must have \|v\| <= 1000 m/s"):
        model.wrench(model.centred_pose(-10.0), [2e3, 0, 0, 0, 0, 0])


def test_the_reference_draws_the_same_domain(model):
    """The NumPy reference's pose_domain, written apart, against the core's: near every bound
    (radial, tilt, the band's ends, the solid's ends), any direction."""
    rng = np.random.default_rng(2601)
    g, d_max = model.screw, model.max_radial_offset
    seen = set()
    for _ in range(3000):
        X = model.centred_pose(rng.uniform(-8.0, g.turns + 8.0),
                               axial_offset=rng.uniform(-1e-3, 1e-3))
        X = offset(X, d_max * rng.uniform(0.0, 2.0) * rng.choice([1.0, 0.3]), rng.uniform(0, 7))
        X = tilted(X, [*rng.normal(size=2), 0.0], rng.uniform(0, 1.0) * rng.choice([1.0, 0.3]),
                   X[:3, 3] + X[:3, 2] * rng.uniform(-1.0, 2.0) * g.length)
        info = model._impl.pose_domain(X)
        where, tilt, radial = ref.pose_domain(g, model.hole, X)
        if abs(tilt - MAX_TILT) < 1e-9 or abs(radial - d_max) < 1e-12:
            continue  # on a bound: rounding decides
        assert info["domain"] == where, X.tolist()
        assert info["tilt"] == pytest.approx(tilt, abs=1e-12)
        if where != "out_of_hole":
            assert info["radial_offset"] == pytest.approx(radial, rel=1e-9, abs=1e-15)
        seen.add(where)
    assert seen == {"in_domain", "out_of_hole", "outside"}


def test_the_core_equals_the_reference_at_the_edge_of_the_domain():
    """Deep radial contact just inside the bound, a steep tilt at the entry, and a screw just
    clear of the entry (the band's margin): the core's wrench is the reference's; just past a
    bound both give zero (the reference has no errors: it is the core's oracle)."""
    model = ThreadModel(PAPER, friction=0.2, damping=10.0, sections=8, refine=1)
    kw = dict(stiffness=model.stiffness, friction=model.friction,
              slip_velocity=model.slip_velocity, sections=model.sections, damping=model.damping)
    g, d_max = model.screw, model.max_radial_offset
    X0 = model.centred_pose(4.0)
    t = math.radians(29.0)
    poses = [offset(X0, d_max * 0.999, 0.7),
             offset(tilted(X0, [0.0, 1.0, 0.0], 0.03, X0[:3, 3]), d_max * 0.8, 2.0),
             tilted(model.centred_pose(0.3), [1.0, 0.0, 0.0], t,
                    [0.0, 0.0, -0.5 * (g.major_radius * math.sin(t) + g.pitch)])]
    V = np.array([1e-3, -2e-3, 3e-3, 0.5, -0.2, 2.0])
    for X in poses:
        assert model.pose_domain(X) == "in_domain"
        w, _ = ref.wrench(g, model.hole, X, V, **kw)
        np.testing.assert_allclose(model.wrench(X, V), w, rtol=1e-9, atol=1e-9 * np.abs(w).max())
        assert np.abs(w[:3]).max() > 1.0  # in contact
    # past the radial bound and past the tilt bound: the reference's zero, and the C++ entry
    # point's (the one the plugin calls; the Python API refuses these)
    native = model._impl._wrench_batch_native
    for X in (offset(X0, d_max * 1.001, 0.7), tilted(X0, [1.0, 0.0, 0.0], 0.6, X0[:3, 3])):
        assert ref.pose_domain(g, model.hole, X)[0] == "outside"
        w, det = ref.wrench(g, model.hole, X, V, **kw)
        assert w.tobytes() == ZERO and det["normal_sum"] == 0.0
        assert native(X[None], V[None]).tobytes() == ZERO
        assert np.abs(native(X[None], V[None], domain=False)).max() > 1.0  # the kernel's own
    # a twist past the bounds: both scale it down to them
    X = poses[0]
    fast = np.array([3e3, 0.0, 0.0, 0.0, 0.0, 5e4])
    w, _ = ref.wrench(g, model.hole, X, fast, **kw)
    np.testing.assert_allclose(native(X[None], fast[None])[0], w, rtol=1e-9,
                               atol=1e-9 * np.abs(w).max())
    bounded = np.array([1e3, 0.0, 0.0, 0.0, 0.0, 1e4])
    assert native(X[None], fast[None]).tobytes() == model.wrench(X, bounded).tobytes()
    assert not np.allclose(model.wrench(X, fast / 3e3), w)  # (the twist does matter)


def _plugin_wrench(scene, position=None, quat=None, qvel=None):
    m, d = scene.model, scene.data
    mujoco.mj_resetData(m, d)
    adr, dof = m.joint("screw_free").qposadr[0], m.joint("screw_free").dofadr[0]
    d.qpos[:] = m.qpos0
    if position is not None:
        d.qpos[adr:adr + 3] = position
    if quat is not None:
        d.qpos[adr + 3:adr + 7] = quat
    if qvel is not None:
        d.qvel[dof:dof + 6] = qvel
    mujoco.mj_forward(m, d)
    inst = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_PLUGIN, "thread")
    state = d.plugin_state[m.plugin_stateadr[inst]:m.plugin_stateadr[inst] + 11].copy()
    return state, d.qfrc_passive.copy()


def test_the_plugin_applies_no_thread_force_out_of_the_domain(tmp_path, monkeypatch):
    """A simulation gone astray must not get NaN from the thread (before: a screw 1e300 m off
    the hole axis in the plate gave a NaN wrench): out of the domain the plugin applies
    nothing, and raises nothing; the runner's divergence criteria end such a phase."""
    monkeypatch.chdir(tmp_path)  # (MuJoCo's warning log)
    scene = screwsim.build_scene()
    m = scene.model
    hole = scene.data.site("hole")
    mujoco.mj_forward(m, scene.data)
    p_wh, R_wh = hole.xpos.copy(), hole.xmat.reshape(3, 3).copy()
    q0 = m.qpos0[m.joint("screw_free").qposadr[0]:][:7]
    inside = p_wh + R_wh @ [0.0, 0.0, 0.01]  # 1 cm deep on the hole axis
    cases = {
        "1 m off the axis": (inside + [1.0, 0.0, 0.0], q0[3:], None),
        "1 m off at 45 deg": (inside + [0.7071, 0.7071, 0.0], q0[3:], None),
        "1e300 m off": (inside + [1e300, 0.0, 0.0], q0[3:], None),
        "lying in the hole": (inside, [math.sqrt(0.5), math.sqrt(0.5), 0.0, 0.0], None),
    }
    for name, (pos, quat, qvel) in cases.items():
        state, qfrc = _plugin_wrench(scene, pos, quat, qvel)
        assert np.isfinite(state).all() and np.isfinite(qfrc).all(), name
        assert state[:8].tobytes() == np.zeros(8).tobytes(), name
    # in its hole at a 30 km/s slide and 3e4 rad/s spin (past the twist's bounds): finite
    state, qfrc = _plugin_wrench(scene, qvel=[3e4, 0.0, 0.0, 0.0, 0.0, 3e4])
    assert np.isfinite(state).all() and np.isfinite(qfrc).all()
