"""The screwsim.friction plugin: Coulomb friction on the tool's contacts, seen by the F/T."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import screwsim
from screwsim.kinematics import solve_ik, tool_down
from screwsim.sim import Simulation


def slide_on_plate(mu: float, *, tilt: float = 0.0, speed: float = 0.005, duration: float = 1.5):
    """Press the tip on the substrate (a fixed plate) and slide it along world y. A plain
    Cartesian PD in a NumPy loop (not a screwsim controller: this tests the physics)."""
    scene = screwsim.build_scene(contact_friction=mu)
    sim = Simulation(scene)
    m, d = sim.model, sim.data
    top = m.site("hole").pos[2]
    R = tool_down(tilt=tilt)
    p0 = np.array([scene.config.head_position[0] + 0.02, -0.01, top])
    sim.reset(solve_ik(m, p0 + [0, 0, 0.001], R))
    adapter = sim.runner.adapter
    quat, e_r = np.zeros(4), np.zeros(3)
    rows = []
    for k in range(int(duration / 1e-3)):
        t = k * 1e-3
        for sub in range(sim.runner.substeps):
            mujoco.mj_step1(m, d)
            if sub == 0:
                s = adapter.read(m, d)
                y_ref = p0[1] + speed * max(0.0, t - 0.3)
                e = np.array([p0[0], y_ref, 0.0]) - s.p_WP
                mujoco.mju_mat2Quat(quat, (R @ s.R_WP.T).ravel())
                mujoco.mju_quat2Vel(e_r, quat, 1.0)
                F = np.zeros(6)
                F[:2] = 3000.0 * e[:2] - 150.0 * (s.V_WP[:2] - [0.0, speed if t > 0.3 else 0.0])
                F[2] = 500.0 * (top - 0.002 - s.p_WP[2]) - 40.0 * s.V_WP[2]  # ~1 N into the plate
                F[3:] = 30.0 * e_r - 1.5 * s.V_WP[3:]
                d.ctrl[:7] = s.J_WP.T @ F + s.bias
                rows.append(np.concatenate([[t], s.F_ext_P_W, s.V_WP[:3]]))
            mujoco.mj_step2(m, d)
    return np.array(rows)


@pytest.mark.parametrize("mu", [0.1, 0.3])
def test_sliding_tip_feels_coulomb_friction_and_a_smooth_normal_force(mu):
    L = slide_on_plate(mu)
    sliding = L[:, 0] > 0.8
    fn, fx, fy = L[sliding, 3], L[sliding, 1], L[sliding, 2]
    assert fn.mean() == pytest.approx(1.0, abs=0.05)
    assert fn.std() < 0.01  # MuJoCo's own friction makes this hop between 0 and ~2 N
    # friction opposes the motion with magnitude mu * f_n, seen by the F/T sensor
    # (a contact that appears has no stored normal force for its first step: rare 1-step dips)
    rel = np.abs(np.hypot(fx, fy) / (mu * fn) - 1.0)
    assert np.percentile(rel, 99) < 0.01 and rel.max() < 0.03
    v = L[sliding, 7:9]
    v_hat = v / np.linalg.norm(v, axis=1, keepdims=True)
    np.testing.assert_allclose(np.c_[fx, fy], -mu * fn[:, None] * v_hat, atol=0.05 * mu)
    assert np.all(v[:, 1] > 0.004)


def test_frictionless_contact_has_no_tangential_force():
    L = slide_on_plate(0.0)
    sliding = L[:, 0] > 0.8
    # what is left is the tool's own inertia (the sensor compensates gravity only)
    assert np.abs(L[sliding, 1:3]).max() < 5e-3
    assert L[sliding, 3].std() < 0.01


def test_friction_state_is_reset_with_the_data():
    scene = screwsim.build_scene()
    m, d = scene.model, scene.data
    inst = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_PLUGIN, "contact_friction")
    adr = m.plugin_stateadr[inst]
    d.plugin_state[adr:adr + 6] = 1.0
    mujoco.mj_resetData(m, d)
    assert np.all(d.plugin_state[adr:adr + 6] == 0.0)
    # a copied data carries its own plugin object: stepping both gives the same result
    import copy

    for _ in range(5):
        mujoco.mj_step(m, d)
    d2 = copy.copy(d)
    for _ in range(20):
        mujoco.mj_step(m, d)
        mujoco.mj_step(m, d2)
    np.testing.assert_array_equal(d.qpos, d2.qpos)
