"""Force servo, II-B.1, on a spring: f -> f_d with the predicted time constant (no MuJoCo)."""

from __future__ import annotations

import numpy as np
import pytest
from control_plant import LinearPlant
from screwsim import control as C

MODES = ("position", "position", "force", "position", "position", "position")
K_ENV = 1.0e4  # N/m: the spring the tool presses on (a surface at z = 0, z into it)


def pressing_plant(seed, disturbance_N=0.0, preload_N=0.0):
    plant = LinearPlant(seed=seed)
    plant.external = lambda x, v, t: np.array([0, 0, -K_ENV * max(x[2], 0.0), 0, 0, 0])
    # start at rest, the spring already compressed to preload_N
    plant.q = np.linalg.lstsq(plant.J, np.array([0, 0, preload_N / K_ENV, 0, 0, 0]), rcond=None)[0]
    # an unmodelled constant force along z on the tool (e.g. a tool-mass error), in joint space
    plant.disturbance = -plant.J.T @ np.array([0, 0, disturbance_N, 0, 0, 0])
    return plant


def applied_force(rec):
    return -rec["F"][:, 2]  # what the tool applies to the spring along +z


@pytest.mark.parametrize("ki, kp", [(0.5, 0.0), (2.0, 1.0)])
def test_force_error_decays_with_time_constant_one_plus_kp_over_ki(ki, kp):
    # in equilibrium at f_d, then an unmodelled force d appears
    f_d, d = 1.0, 0.2
    plant = pressing_plant(seed=4, disturbance_N=d, preload_N=f_d)
    phase = C.Phase(modes=MODES, force=(0, 0, f_d, 0, 0, 0),
                    force_gains=C.ForceGains(ki=ki, kp=kp, kv=100.0),
                    null_space=C.NullSpace(posture=False, d=0.0), blend_time=0.0)
    T_f = (1 + kp) / ki
    rec = plant.run(phase.controller(), 3.0 * T_f)
    t, f = rec["t"], applied_force(rec)
    # quasi-static prediction: f_e(t) = -d/(1+kp) exp(-t/T_f), after the mechanical transient
    win = (t > 0.2 * T_f) & (t < 2.5 * T_f)
    slope, _ = np.polyfit(t[win], np.log(f[win] - f_d), 1)
    assert -1.0 / slope == pytest.approx(T_f, rel=0.02)
    pred = f_d + d / (1 + kp) * np.exp(-t / T_f)
    assert np.abs(f[win] - pred[win]).max() < 0.02 * d


def test_force_step_from_touching_reaches_f_d():
    # from touching (0 N) to 1.5 N: the feed-forward f_d gives the force at once; the integral
    # charged while the spring compressed then decays with T_f = 1/ki = 0.5 s
    plant = pressing_plant(seed=5)
    phase = C.Phase(modes=MODES, force=(0, 0, 1.5, 0, 0, 0),
                    force_gains=C.ForceGains(ki=2.0, kv=100.0),
                    null_space=C.NullSpace(posture=False, d=0.0), blend_time=0.0)
    rec = plant.run(phase.controller(), 3.0)
    f = applied_force(rec)
    assert np.abs(f[rec["t"] > 0.2] - 1.5).max() < 0.05
    assert np.abs(f[rec["t"] > 2.5] - 1.5).max() < 1e-3
    # the filtered reading the controller saw (aux 2 = rho_F z, the wrench on the tool)
    assert rec["aux"][-1, 2] == pytest.approx(-1.5, abs=1e-3)


def test_force_ramp_starts_from_the_applied_force():
    # already pressing with 0.5 N; a ramp to 1 N over 0.2 s leaves no step in the command
    plant = pressing_plant(seed=6)
    plant.q = np.linalg.lstsq(plant.J, np.array([0, 0, 0.5 / K_ENV, 0, 0, 0]), rcond=None)[0]
    phase = C.Phase(modes=MODES, force=(0, 0, 1.0, 0, 0, 0), force_ramp=0.2,
                    force_gains=C.ForceGains(kv=100.0), null_space=C.NullSpace(posture=False, d=0.0),
                    blend_time=0.0)
    rec = plant.run(phase.controller(), 0.5)
    f = applied_force(rec)
    assert f[0] == pytest.approx(0.5, abs=1e-9)
    assert np.abs(np.diff(f)).max() < 0.02   # no jump
    assert f[-1] == pytest.approx(1.0, abs=0.01)
