"""The screw-coupled state zeta and the pitch coupling of eq. (4)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from control_plant import LinearPlant
from screwsim import _core
from screwsim import control as C

PITCH = 1.30e-3  # the paper's screw, m per turn


def test_sigma_ties_the_axial_velocity_to_the_rotation_rate():
    S = _core.screw_sigma(PITCH)
    assert S.shape == (6, 5)
    zeta_dot_T = np.array([1.0, 2.0, 0.1, 0.2, 3.0])  # [xd, yd, wx, wy, wz]
    v = S @ zeta_dot_T
    np.testing.assert_allclose(v, [1.0, 2.0, PITCH / (2 * math.pi) * 3.0, 0.1, 0.2, 3.0])


def test_screw_coupled_jacobian_recovers_zeta_dot_of_a_coupled_motion():
    rng = np.random.default_rng(30)
    J_H = rng.normal(size=(6, 7))
    abg = np.array([0.4, -0.2, 3.0])  # alpha, beta, gamma (screw upside down in {h}: gamma ~ pi)
    zeta_dot = rng.normal(size=5)
    v = _core.screw_sigma(PITCH) @ _core.screw_T(abg) @ zeta_dot  # a motion obeying eq. (4)
    qd = np.linalg.pinv(J_H) @ v                                   # J_H qd = v exactly
    Jz = _core.screw_coupled_jacobian(J_H, abg, PITCH)
    np.testing.assert_allclose(Jz @ qd, zeta_dot, rtol=1e-9, atol=1e-9)


def test_zeta_reads_the_papers_state_from_a_pose():
    R = _core.rotation_exp([0, 0, 0.7]) @ np.diag([1.0, -1.0, -1.0])  # turned 0.7, z flipped
    z = _core.screw_zeta([1e-3, -2e-3, 5e-3], R)
    np.testing.assert_allclose(z[:2], [1e-3, -2e-3])
    np.testing.assert_allclose(_core.rotation_exp([0, 0, z[2]]) @ _core.rotation_exp([0, z[3], 0])
                               @ _core.rotation_exp([z[4], 0, 0]), R, atol=1e-12)


def test_pitch_coupling_advances_the_tool_p_over_two_pi_per_radian():
    plant = LinearPlant(seed=31)
    phase = C.Phase(motion=C.Motion.rotation(axis=(0, 0, 1), angle=2.0, speed=1.0, blend=0.3),
                    screw_pitch=PITCH, null_space=C.NullSpace(posture=False, d=0.0), duration=3.0)
    rec = plant.run(phase.controller(), 3.0)
    theta, z = rec["x"][:, 5], rec["x"][:, 2]
    np.testing.assert_allclose(z, PITCH / (2 * math.pi) * theta, atol=2e-7)
    assert z[-1] == pytest.approx(PITCH / math.pi, rel=1e-3)


def test_pitch_coupling_keeps_the_axial_force_while_turning_into_a_thread():
    # pressing 5 N on a surface that recedes p/2pi per radian turned (the screw advancing)
    k_env = 2.0e4

    def run(pitch):
        plant = LinearPlant(seed=32)
        plant.q = np.linalg.lstsq(plant.J, np.array([0, 0, 5.0 / k_env, 0, 0, 0]), rcond=None)[0]
        plant.external = lambda x, v, t: np.array(
            [0, 0, -k_env * max(x[2] - PITCH / (2 * math.pi) * x[5], 0.0), 0, 0, 0])
        phase = C.Phase(modes=("position", "position", "force", "position", "position", "position"),
                        force=(0, 0, 5.0, 0, 0, 0), screw_pitch=pitch, blend_time=0.0,
                        motion=C.Motion.rotation(axis=(0, 0, 1), angle=3.0, speed=1.0, blend=0.3),
                        null_space=C.NullSpace(posture=False, d=0.0), duration=3.3)
        rec = plant.run(phase.controller(), 3.3)
        return np.abs(-rec["F"][:, 2] - 5.0).max()

    err_coupled, err_plain = run(PITCH), run(0.0)
    assert err_coupled < 0.2 * err_plain
    assert err_coupled < 2e-3
