"""Impedance, eq. (2)-(3), against the analytic second-order response (no MuJoCo)."""

from __future__ import annotations

import numpy as np
import pytest
from control_plant import LinearPlant
from screwsim import control as C


def second_order_step(m, c, k, F, t):
    """x(t) of m x'' + c x' + k x = F from rest (overdamped or underdamped)."""
    s1, s2 = np.roots([m, c, k])
    x = F / k * (1 - (s2 * np.exp(s1 * t) - s1 * np.exp(s2 * t)) / (s2 - s1))
    return np.real(x)


def impedance_phase(**kw):
    return C.Phase(modes=("position", "position", "impedance", "position", "position", "position"),
                   force_filter_hz=0.0, null_space=C.NullSpace(posture=False, d=0.0),
                   blend_time=0.0, **kw)


@pytest.mark.parametrize("gains", [C.ImpedanceGains(),  # the paper's m_o 10, k_d 200, k_s 50
                                   C.ImpedanceGains(m_o=2.0, k_d=8.0, k_s=200.0)])
def test_impedance_on_a_point_mass_follows_the_second_order_response(gains):
    F = 2.0
    plant = LinearPlant(seed=1)
    plant.external = lambda x, v, t: np.array([0, 0, F, 0, 0, 0])
    ctl = impedance_phase(impedance=gains).controller()
    T = 8.0
    rec = plant.run(ctl, T)
    m, c, k = (getattr(gains, n) for n in ("m_o", "k_d", "k_s"))
    x_ref = second_order_step(m, c, k, F, rec["t"])
    err = np.abs(rec["x"][:, 2] - x_ref).max()
    assert err < 0.02 * F / k, (err, F / k)
    # the other axes stay put
    assert np.abs(rec["x"][:, [0, 1, 3, 4, 5]]).max() < 1e-6


def test_impedance_equilibrium_offset_sets_the_contact_force():
    # a stiff wall at z = 0; equilibrium 20 mm behind it -> k_s * 0.02 = 1 N
    plant = LinearPlant(seed=2)
    k_env = 2.0e4
    plant.external = lambda x, v, t: np.array([0, 0, -k_env * max(x[2], 0.0) - 50 * v[2] * (x[2] > 0),
                                               0, 0, 0])
    ctl = impedance_phase(motion=C.Motion.hold(offset=(0, 0, 0.02, 0, 0, 0))).controller()
    rec = plant.run(ctl, 3.0)
    f = -rec["F"][:, 2]
    # k_s (d - f / k_env) = f: the wall yields a little
    assert f[-500:].mean() == pytest.approx(50.0 * 0.02 / (1 + 50.0 / k_env), rel=1e-4)


def test_virtual_wall_stops_a_sliding_tool_within_the_impedance_overshoot():
    # slide along x at 5 mm/s under position control, then the virtual wall of II-B.2
    v0 = 0.005
    plant = LinearPlant(seed=3)
    state = C.new_state()
    line = C.Phase(motion=C.Motion.line(direction=(1, 0, 0), distance=0.01, speed=v0, blend=0.1),
                   force_filter_hz=0.0, null_space=C.NullSpace(posture=False, d=0.0))
    plant.run(line.controller(state=state), 1.0)
    x_switch, v_switch = plant.x[0], plant.v[0]
    assert v_switch == pytest.approx(v0, rel=1e-3)
    wall = C.Phase.virtual_wall(C.TaskFrame.world(), force_filter_hz=0.0, blend_time=0.0,
                                null_space=C.NullSpace(posture=False, d=0.0))
    rec = plant.run(wall.controller(state=state), 3.0)
    # analytic: m x'' + c x' + k x = 0, x(0) = 0, x'(0) = v -> x = v (e^{s1 t} - e^{s2 t}) / (s1 - s2)
    s1, s2 = np.roots([10.0, 200.0, 50.0])
    t = rec["t"] - rec["t"][0]
    x_an = v_switch * (np.exp(s1 * t) - np.exp(s2 * t)) / (s1 - s2)
    x = rec["x"][:, 0] - x_switch
    assert x.max() == pytest.approx(x_an.max(), rel=0.02)
    assert np.abs(x - x_an).max() < 0.02 * x_an.max()
