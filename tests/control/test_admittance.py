"""Admittance, III-B: the rule alone (no robot, as ros2's AdmittanceRule) and in the hybrid law."""

from __future__ import annotations

import numpy as np
import pytest
from control_plant import LinearPlant
from screwsim import _core
from screwsim import control as C


def response(M, D, K, f, t):
    s1, s2 = np.roots([M, D, K])
    return np.real(f / K * (1 - (s2 * np.exp(s1 * t) - s1 * np.exp(s2 * t)) / (s2 - s1)))


def params(M, D, K):
    p = _core.AdmittanceParams()
    p.M_o, p.K_d, p.K_s = np.full(6, M), np.full(6, D), np.full(6, K)
    return p


@pytest.mark.parametrize("M, D, K", [(10.0, 4000.0, 100.0),   # the paper: zeta = 63
                                     (1.0, 2.0, 100.0),       # zeta = 0.1, rings
                                     (2.0, 30.0, 200.0)])  # zeta = 0.75
def test_admittance_rule_follows_the_target_dynamics_under_a_constant_wrench(M, D, K):
    p, s = params(M, D, K), _core.AdmittanceState()
    f = np.array([1.0, -2.0, 0.5, 0.1, 0.0, -0.3])
    dt, n = 1e-3, 5000
    e = np.empty((n, 6))
    for k in range(n):
        _core.admittance_update(params=p, state=s, wrench=f, dt=dt)
        e[k] = s.e
    t = dt * np.arange(1, n + 1)
    for i in range(6):
        if f[i] == 0.0:
            assert np.all(e[:, i] == 0.0)
            continue
        ref = response(M, D, K, f[i], t)
        assert np.abs(e[:, i] - ref).max() < 2e-3 * abs(f[i]) / K


def test_paper_admittance_is_a_strong_damper():
    p = params(10.0, 4000.0, 100.0)
    assert p.damping_ratio() == pytest.approx(np.full(6, 4000 / (2 * np.sqrt(1000))))
    s = _core.AdmittanceState()
    for _ in range(1000):  # 1 s under 1 N: yields at ~ f / K_d = 0.25 mm/s
        _core.admittance_update(params=p, state=s, wrench=np.full(6, 1.0), dt=1e-3)
    assert s.e_dot[0] == pytest.approx(1.0 / 4000.0 * np.exp(-0.025), rel=2e-3)


def test_admittance_axes_yield_to_a_modelled_wrench():
    # x under admittance driven by a modelled 1 N (e.g. the thread model), the F/T reads nothing
    plant = LinearPlant(seed=7)
    est = _core.ConstantWrenchEstimate(wrench=[1.0, 0, 0, 0, 0, 0])
    phase = C.Phase(modes=("admittance",) + ("position",) * 5,
                    admittance=C.AdmittanceGains(M_o=1.0, K_d=40.0, K_s=100.0),
                    admittance_uses_estimate=True, null_space=C.NullSpace(posture=False, d=0.0),
                    blend_time=0.0)
    ctl = phase.controller(estimate=est)
    rec = plant.run(ctl, 2.0)
    ref = response(1.0, 40.0, 100.0, 1.0, rec["t"])
    # the PID tracks the desired trajectory p_ref + e: the tool follows the admittance
    assert np.abs(rec["x"][:, 0] - ref).max() < 0.02 * 0.01
    assert rec["x"][-1, 0] == pytest.approx(0.01 * (1 - 0.0052), rel=1e-3)
    assert ctl.state.admittance_offset[0] == pytest.approx(ref[-1], rel=1e-3)


def test_admittance_from_the_measured_wrench_needs_no_estimate():
    plant = LinearPlant(seed=8)
    plant.external = lambda x, v, t: np.array([0, 2.0, 0, 0, 0, 0])
    phase = C.Phase(modes=("position", "admittance") + ("position",) * 4,
                    admittance=C.AdmittanceGains(M_o=1.0, K_d=40.0, K_s=100.0), force_filter_hz=0.0,
                    null_space=C.NullSpace(posture=False, d=0.0), blend_time=0.0)
    rec = plant.run(phase.controller(), 4.0)
    assert rec["x"][-1, 1] == pytest.approx(0.02, rel=2e-3)
