"""Property-based tests of every control law, through the Python Phase API and the C++
bindings: valid gains and references -> finite torques on random robot states (and on a small
plant), within the actuator limits when saturating; NaN, negative, infinite or mis-sized
parameters -> the documented ValueError naming the parameter. Profiles: see conftest.py."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import assume, event, example, given
from hypothesis import strategies as st
from screwsim import _core
from screwsim import control as C


def floats(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


def log_uniform(lo, hi):
    return floats(math.log10(lo), math.log10(hi)).map(lambda e: 10.0**e)


def random_rotation(rng) -> np.ndarray:
    q = rng.normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


# ---- strategies ------------------------------------------------------------------------------


@st.composite
def robot_states(draw, n=1):
    """n consecutive random states: M SPD (condition up to ~1e4), J of rank 6 whose smallest
    singular value may be as low as 1e-6 (near a singular posture), any pose, velocities,
    external wrench and limits. Drawn from a NumPy generator seeded by hypothesis, with the
    structure (conditioning, scales) drawn by hypothesis itself."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    m_min = draw(log_uniform(1e-3, 1.0))
    sing = draw(st.one_of(st.just(1.0), log_uniform(1e-6, 1.0)))
    speed = draw(st.sampled_from([0.0, 0.1, 2.0]))
    wrench = draw(st.sampled_from([0.0, 1.0, 50.0]))
    A = rng.normal(size=(7, 7))
    M = A @ A.T / 7 + np.diag(rng.uniform(m_min, 2.0, 7))
    U, _, Vt = np.linalg.svd(rng.normal(size=(6, 7)))
    svals = np.geomspace(1.0, sing, 6) * rng.uniform(0.5, 2.0)
    J = U @ np.diag(svals) @ Vt[:6]
    q_min = -rng.uniform(1.5, 3.0, 7)
    q_max = rng.uniform(1.5, 3.0, 7)
    states, t = [], 0.0
    for _ in range(n):
        qd = rng.normal(size=7) * speed
        states.append(
            _core.make_robot_state(
                q=rng.uniform(q_min, q_max),
                qd=qd,
                M=M,
                bias=rng.normal(size=7) * 30,
                J_WP=J,
                Jdot_qd_WP=rng.normal(size=6) * speed,
                p_WP=rng.uniform(-1, 1, 3),
                R_WP=random_rotation(rng),
                F_ext_P_W=rng.normal(size=6) * wrench,
                q_min=q_min,
                q_max=q_max,
                tau_max=rng.uniform(5.0, 320.0, 7),
                time=t,
            )
        )
        t += 1e-3
    return states


def axis_gains(lo, hi):
    """A scalar or a (6,) array, as the Phase API takes them."""
    return st.one_of(floats(lo, hi), st.lists(floats(lo, hi), min_size=6, max_size=6).map(np.array))


@st.composite
def position_gains(draw):
    kp = draw(floats(0.0, 1e4))
    kv = draw(floats(0.0, 300.0))
    # ki < kv kp (Hurwitz), kept out of the subnormal range where 0.99 kv kp rounds to kv kp
    ki = draw(floats(0.0, 0.99)) * kv * kp if kv * kp > 1e-300 else 0.0
    lim = draw(st.one_of(st.just(math.inf), floats(1e-3, 10.0)))
    return C.PositionGains(kp=kp, kv=kv, ki=ki, integral_limit=lim)


@st.composite
def impedance_gains(draw, stable):
    """Any valid impedance, or (stable=True) one the explicit 1 kHz law keeps stable: the
    closed-loop rates k_d / m_o and sqrt(k_s / m_o) below 500 1/s (an impedance with
    k_d / m_o dt > 2 is valid but rings up tick by tick; the runner ends such a phase as
    diverged)."""
    m_o = draw(axis_gains(0.01, 100.0))
    if not stable:
        return C.ImpedanceGains(
            m_o=m_o, k_d=draw(axis_gains(0.0, 1e4)), k_s=draw(axis_gains(0.0, 1e4))
        )
    m = np.broadcast_to(np.asarray(m_o, dtype=float), (6,))
    return C.ImpedanceGains(
        m_o=m_o, k_d=draw(floats(0.0, 500.0)) * m, k_s=draw(floats(0.0, 2.5e5)) * m
    )


@st.composite
def phases(draw, stable=False):
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    modes = tuple(draw(st.lists(st.sampled_from(C.MODES), min_size=6, max_size=6)))
    frame = draw(st.sampled_from(["world", "pose", "start"]))
    frame = {
        "world": C.TaskFrame.world(),
        "pose": C.TaskFrame.from_pose(random_rotation(rng), rng.uniform(-1, 1, 3)),
        "start": C.TaskFrame.at_control_point(),
    }[frame]
    kind = draw(st.sampled_from(["hold", "line", "rotation"]))
    offset = rng.normal(size=6) * draw(st.sampled_from([0.0, 1e-3]))
    if kind == "hold":
        motion = C.Motion.hold(offset=offset)
    elif kind == "line":  # (a blend longer than distance / speed is rejected)
        distance, speed = draw(log_uniform(1e-4, 0.1)), draw(log_uniform(1e-4, 0.5))
        motion = C.Motion.line(
            direction=rng.normal(size=3),
            distance=distance,
            speed=speed,
            blend=draw(floats(0.0, 1.0)) * min(0.2, distance / speed),
            offset=offset,
        )
    else:
        angle, speed = draw(floats(-6.3, 6.3)), draw(log_uniform(1e-3, 3.0))
        motion = C.Motion.rotation(
            axis=rng.normal(size=3),
            angle=angle,
            speed=speed,
            blend=draw(floats(0.0, 1.0)) * min(0.3, abs(angle) / speed),
            offset=offset,
        )
    use_estimate = draw(st.booleans())
    return C.Phase(
        frame=frame,
        modes=modes,
        motion=motion,
        force=rng.normal(size=6) * draw(floats(0.0, 10.0)),
        force_ramp=draw(floats(0.0, 1.0)),
        duration=1.0,
        position=draw(position_gains()),
        impedance=draw(impedance_gains(stable)),
        force_gains=C.ForceGains(
            ki=draw(axis_gains(0.0, 10.0)),
            kp=draw(axis_gains(0.0, 10.0)),
            kv=draw(axis_gains(0.0, 100.0)),
            integral_limit=draw(st.one_of(st.just(math.inf), floats(1e-3, 10.0))),
        ),
        admittance=C.AdmittanceGains(
            M_o=draw(axis_gains(0.01, 100.0)),
            K_d=draw(axis_gains(0.0, 1e4)),
            K_s=draw(axis_gains(0.0, 1e4)),
        ),
        null_space=C.NullSpace(
            posture=draw(st.booleans()),
            k=draw(floats(0.0, 100.0)),
            d=draw(floats(0.0, 20.0)),
            projector=draw(st.sampled_from(sorted(C._PROJECTOR))),
        ),
        orientation=draw(st.sampled_from(sorted(C._ORIENTATION))),
        dynamics=draw(st.sampled_from(sorted(C._DYNAMICS))),
        wrench_feedforward=tuple(draw(st.lists(st.booleans(), min_size=6, max_size=6))),
        force_filter_hz=draw(st.one_of(st.just(0.0), log_uniform(0.1, 500.0))),
        screw_pitch=draw(st.one_of(st.just(0.0), log_uniform(1e-4, 3e-3))),
        admittance_uses_estimate=use_estimate,
        blend_time=draw(floats(0.0, 0.1)),
        saturate=draw(st.booleans()),
        label="fuzz",
    )


def controller_of(phase, rng_seed=0):
    est = None
    if phase.admittance_uses_estimate:
        est = _core.ConstantWrenchEstimate(wrench=np.random.default_rng(rng_seed).normal(size=6))
    return phase.controller(state=C.new_state(), estimate=est), est


# ---- valid input -----------------------------------------------------------------------------


@given(phases(), robot_states(n=4))
def test_hybrid_law_gives_finite_torques_within_the_limits(phase, states):
    event(f"orientation={phase.orientation}")
    ctl, _est = controller_of(phase)
    ctl.reset(states[0])
    for s in states:
        tau = ctl.compute(s, 1e-3)
        assert tau.shape == (7,) and np.all(np.isfinite(tau)), (phase, tau)
        if phase.saturate:
            assert np.all(np.abs(tau) <= s.tau_max * (1 + 1e-12))
    assert np.all(np.isfinite(ctl.aux()))


@given(phases(stable=True), st.integers(0, 2**32 - 1))
def test_hybrid_law_on_a_small_plant_stays_finite(phase, seed):
    from control_plant import LinearPlant

    plant = LinearPlant(seed=seed % 1000, substeps=2)
    rng = np.random.default_rng(seed)
    F = rng.normal(size=6)
    plant.external = lambda x, v, t: F
    ctl, _est = controller_of(phase, seed)
    rec = plant.run(ctl, 0.03)
    for k in ("x", "v", "tau", "aux"):
        assert np.all(np.isfinite(np.asarray(rec[k]))), k


@given(robot_states(), st.data())
def test_joint_pd_is_its_equation(states, data):
    s = states[0]
    q_ref = np.array(data.draw(st.lists(floats(-3.0, 3.0), min_size=7, max_size=7)))
    kp = np.array(data.draw(st.lists(floats(0.0, 1e4), min_size=7, max_size=7)))
    kd = np.array(data.draw(st.lists(floats(0.0, 1e3), min_size=7, max_size=7)))
    tau = _core.JointPDController(q_ref=q_ref, kp=kp, kd=kd).compute(s, 1e-3)
    np.testing.assert_allclose(tau, kp * (q_ref - s.q) - kd * s.qd + s.bias, rtol=1e-12, atol=1e-9)


@given(robot_states(n=3), st.data())
def test_pose_hold_gives_finite_torques(states, data):
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    g = [data.draw(floats(0.0, 1e4)) for _ in range(5)]
    ctl = _core.PoseHoldController(
        p_ref=rng.uniform(-1, 1, 3),
        R_ref=random_rotation(rng),
        kp_lin=g[0],
        kd_lin=g[1],
        kp_rot=g[2],
        kd_rot=g[3],
        d_null=g[4],
    )
    for s in states:
        assert np.all(np.isfinite(ctl.compute(s, 1e-3)))
    assert np.all(np.isfinite(ctl.aux()))


@given(robot_states(), st.data())
def test_null_space_and_task_torques_are_finite_and_consistent(states, data):
    s = states[0]
    p = _core.NullSpaceParams()
    p.k, p.d = data.draw(floats(0.0, 100.0)), data.draw(floats(0.0, 20.0))
    p.posture = data.draw(st.booleans())
    p.projector = _core.NullSpaceProjector.DYNAMICALLY_CONSISTENT
    tau_n = _core.null_space_torque(state=s, params=p)
    assert np.all(np.isfinite(tau_n))
    # dynamically consistent: no task acceleration, J M^-1 tau_null = 0
    J, M = s.J_WP, s.M
    leak = J @ np.linalg.solve(M, tau_n)
    assert (
        np.linalg.norm(leak)
        <= 1e-6 * (np.linalg.norm(J, 2) * np.linalg.norm(np.linalg.solve(M, tau_n)) + 1e-12) + 1e-9
    )
    a = np.array(data.draw(st.lists(floats(-10.0, 10.0), min_size=6, max_size=6)))
    W = np.array(data.draw(st.lists(floats(-10.0, 10.0), min_size=6, max_size=6)))
    for form in (_core.TaskDynamicsForm.OPERATIONAL_SPACE, _core.TaskDynamicsForm.PSEUDOINVERSE):
        assert np.all(np.isfinite(_core.task_torque(state=s, form=form, accel=a, wrench=W)))


@given(st.data())
def test_admittance_rule_stays_finite_and_at_rest_under_no_wrench(data):
    p = _core.AdmittanceParams()
    p.M_o = np.array(data.draw(st.lists(log_uniform(1e-3, 1e3), min_size=6, max_size=6)))
    p.K_d = np.array(data.draw(st.lists(floats(0.0, 1e5), min_size=6, max_size=6)))
    p.K_s = np.array(data.draw(st.lists(floats(0.0, 1e5), min_size=6, max_size=6)))
    s = _core.AdmittanceState()
    f = np.array(data.draw(st.lists(floats(-100.0, 100.0), min_size=6, max_size=6)))
    dt = data.draw(log_uniform(1e-5, 1e-1))
    for _ in range(20):
        _core.admittance_update(params=p, state=s, wrench=f, dt=dt)
        assert np.all(np.isfinite(s.e)) and np.all(np.isfinite(s.e_dot))
    rest = _core.AdmittanceState()
    _core.admittance_update(params=p, state=rest, wrench=np.zeros(6), dt=dt)
    assert not rest.e.any() and not rest.e_dot.any()


@given(st.lists(floats(-1.0, 1.0), min_size=3, max_size=3), floats(0.0, math.pi - 1e-6))
def test_rotation_exp_and_log_are_inverse_below_pi(axis, angle):
    a = np.array(axis)
    assume(np.linalg.norm(a) > 1e-3)
    v = a / np.linalg.norm(a) * angle
    R = _core.rotation_exp(v)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(_core.rotation_log(R), v, atol=1e-7)


@given(
    floats(-math.pi, math.pi),
    floats(-math.pi / 2 + 1e-3, math.pi / 2 - 1e-3),
    floats(-math.pi, math.pi),
)
def test_euler_zyx_round_trips_away_from_its_singularity(gamma, beta, alpha):
    R = (
        _core.rotation_exp([alpha * 0, 0, alpha])
        @ _core.rotation_exp([0, beta, 0])
        @ _core.rotation_exp([gamma, 0, 0])
    )
    gba = _core.euler_zyx_from_rotation(R)
    np.testing.assert_allclose(gba, [gamma, beta, alpha], atol=1e-6)
    assert np.all(np.isfinite(_core.euler_zyx_rate_matrix(gba)))


@example(t=5e-324, duration=2.225073858507e-311, blend_fraction=0.0)  # was inf (slow profile)
@given(floats(-1.0, 5.0), floats(0.0, 3.0), floats(0.0, 0.5))
def test_time_scaling_goes_from_zero_to_one_monotonically(t, duration, blend_fraction):
    blend = blend_fraction * duration
    s, s_dot, _ = _core.time_scaling(t, duration, blend)
    assert 0.0 <= s <= 1.0 and 0.0 <= s_dot < math.inf
    s2, _, _ = _core.time_scaling(t + 1e-3, duration, blend)
    assert s2 >= s


@given(robot_states(), log_uniform(1e-4, 3e-3))
def test_screw_coupling_maps_are_finite(states, pitch):
    s = states[0]
    gba = _core.euler_zyx_from_rotation(s.R_WP)
    assume(abs(gba[1]) < math.pi / 2 - 1e-3)
    abg = gba[::-1]
    assert np.all(np.isfinite(_core.screw_zeta(p_HoPo_H=s.p_WP, R_HP=s.R_WP)))
    assert np.all(
        np.isfinite(_core.screw_coupled_jacobian(J_H=s.J_WP, alpha_beta_gamma=abg, pitch=pitch))
    )
    assert np.all(np.isfinite(_core.screw_sigma(pitch)))


# ---- invalid input ---------------------------------------------------------------------------

# (Phase field, gain class, gain field) -> the C++ name in the messages, and whether it must be
# > 0 (masses) or is a limit that may be inf
GAINS = {
    ("position", C.PositionGains, "kp"): ("position.kp", ">="),
    ("position", C.PositionGains, "kv"): ("position.kv", ">="),
    ("position", C.PositionGains, "ki"): ("position.ki", ">="),
    ("position", C.PositionGains, "integral_limit"): ("position.integral_limit", "limit"),
    ("impedance", C.ImpedanceGains, "m_o"): ("impedance.m_o", ">"),
    ("impedance", C.ImpedanceGains, "k_d"): ("impedance.k_d", ">="),
    ("impedance", C.ImpedanceGains, "k_s"): ("impedance.k_s", ">="),
    ("force_gains", C.ForceGains, "ki"): ("force.ki", ">="),
    ("force_gains", C.ForceGains, "kp"): ("force.kp", ">="),
    ("force_gains", C.ForceGains, "kv"): ("force.kv", ">="),
    ("force_gains", C.ForceGains, "integral_limit"): ("force.integral_limit", "limit"),
    ("admittance", C.AdmittanceGains, "M_o"): ("admittance.M_o", ">"),
    ("admittance", C.AdmittanceGains, "K_d"): ("admittance.K_d", ">="),
    ("admittance", C.AdmittanceGains, "K_s"): ("admittance.K_s", ">="),
}


@given(st.sampled_from(sorted(GAINS, key=lambda k: (k[0], k[2]))), st.data())
def test_a_bad_gain_raises_the_documented_value_error(key, data):
    attr, cls, field = key
    name, kind = GAINS[key]
    how = data.draw(st.sampled_from(["nan", "negative", "inf", "size", "one_axis"]))
    if how == "inf" and kind == "limit":
        how = "negative"  # inf is a valid limit (none)
    if how == "nan":
        value = math.nan
        expected = f"^{re.escape(name)} must (be finite|not be nan)$"
    elif how == "inf":
        value = math.inf
        expected = f"^{re.escape(name)} must be finite$"
    elif how == "size":
        n = data.draw(st.integers(0, 12).filter(lambda k: k != 6))
        value = np.ones(n)
        expected = "^" + re.escape(f"{name} must have shape (6,), got ({n},)") + "$"
    else:
        v = -data.draw(log_uniform(1e-9, 1e9))
        i = data.draw(st.integers(0, 5)) if how == "one_axis" else 0
        value = np.ones(6) if how == "one_axis" else v
        if how == "one_axis":
            value[i] = v
        rule = {
            ">=": "must be finite and >= 0",
            ">": "must be finite and > 0",
            "limit": "must be > 0 (inf: no limit)",
        }[kind]
        expected = "^" + re.escape(f"{name}[{i}] {rule}, got ") + r"(\S+)$"
    with pytest.raises(ValueError) as e:
        C.Phase(**{attr: cls(**{field: value})})
    m = re.match(expected, str(e.value))
    assert m, (str(e.value), expected)
    if m.groups() and m.group(1) is not None and how in ("negative", "one_axis"):
        assert float(m.group(1)) == v


SCALARS = {
    "force_filter_hz": "force_filter_hz must be finite and >= 0, got ",
    "blend_time": "blend_time must be finite and >= 0, got ",
    "force_ramp": "trajectory.force_ramp must be finite and >= 0, got ",
}


@given(st.sampled_from(sorted(SCALARS)), log_uniform(1e-9, 1e9))
def test_a_negative_phase_setting_raises_the_documented_value_error(name, v):
    with pytest.raises(ValueError) as e:
        C.Phase(**{name: -v})
    msg = str(e.value)
    assert msg.startswith(SCALARS[name]) and float(msg[len(SCALARS[name]) :]) == -v


@given(st.sampled_from(["force_filter_hz", "blend_time", "force_ramp", "screw_pitch"]))
def test_a_nan_phase_setting_is_rejected_by_name(name):
    with pytest.raises(
        ValueError, match=f"^{name} must be a finite number in \\[-inf, inf\\], got nan$"
    ):
        C.Phase(**{name: math.nan})


@given(st.sampled_from(["kp", "kd"]), st.integers(0, 6), log_uniform(1e-9, 1e9), st.data())
def test_joint_pd_rejects_bad_gains_and_sizes(name, i, v, data):
    kw = {"q_ref": np.zeros(7), "kp": np.ones(7), "kd": np.ones(7)}
    kw[name] = kw[name].copy()
    kw[name][i] = -v
    with pytest.raises(ValueError, match=f"^{name} must be finite and >= 0, got .* at index {i}$"):
        _core.JointPDController(**kw)
    n = data.draw(st.integers(0, 12).filter(lambda k: k != 7))
    kw[name] = np.ones(n)
    with pytest.raises(
        ValueError, match="^" + re.escape(f"{name} must have shape (7,), got ({n},)") + "$"
    ):
        _core.JointPDController(**kw)
    kw[name] = np.full(7, math.nan)
    with pytest.raises(ValueError, match=f"^{name} must be finite$"):
        _core.JointPDController(**kw)


@given(
    st.sampled_from(["kp_lin", "kd_lin", "kp_rot", "kd_rot", "d_null"]),
    st.sampled_from([-1.0, -1e-12, math.nan, math.inf]),
)
def test_pose_hold_rejects_bad_gains(name, value):
    with pytest.raises(ValueError, match=f"^{name} must be finite and >= 0, got "):
        _core.PoseHoldController(p_ref=np.zeros(3), R_ref=np.eye(3), **{name: value})


@given(st.lists(floats(-2.0, 2.0), min_size=9, max_size=9))
def test_pose_hold_rejects_a_non_rotation(entries):
    R = np.array(entries).reshape(3, 3)
    assume(np.abs(R.T @ R - np.eye(3)).max() > 1e-3 or np.linalg.det(R) < 0)
    with pytest.raises(ValueError, match="^R_ref must be a rotation matrix$"):
        _core.PoseHoldController(p_ref=np.zeros(3), R_ref=R)


@given(
    st.sampled_from(["q", "qd", "bias", "q_min", "q_max", "tau_max"]),
    st.integers(0, 12).filter(lambda k: k != 7),
    st.booleans(),
)
def test_robot_state_construction_checks_shapes_and_finiteness(name, n, nan):
    kw = {
        "q": np.zeros(7),
        "qd": np.zeros(7),
        "M": np.eye(7),
        "bias": np.zeros(7),
        "J_WP": np.zeros((6, 7)),
        "Jdot_qd_WP": np.zeros(6),
        "p_WP": np.zeros(3),
        "R_WP": np.eye(3),
        "F_ext_P_W": np.zeros(6),
        "q_min": -np.ones(7),
        "q_max": np.ones(7),
        "tau_max": np.ones(7),
    }
    if nan:
        kw[name] = np.full(7, math.nan)
        message = f"{name} must be finite"
    else:
        kw[name] = np.zeros(n)
        message = f"{name} must have shape (7,), got ({n},)"
    with pytest.raises(ValueError, match="^" + re.escape(message) + "$"):
        _core.make_robot_state(**kw)
