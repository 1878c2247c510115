"""The F/T sensor: gravity compensation (paper II-A) and the sign/frames of rho_a."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import screwsim
from screwsim import _core
from screwsim.kinematics import solve_ik, tool_down
from screwsim.sim import Simulation

POSES = [  # (tip position in {w}, yaw, tilt) away from the screw
    ((0.45, 0.10, 0.35), 0.0, 0.0),
    ((0.50, -0.20, 0.30), 1.0, 0.3),
    ((0.40, 0.20, 0.40), -1.0, 0.4),
    ((0.55, 0.0, 0.25), 2.5, 0.1),
    ((0.45, -0.25, 0.45), -0.7, 0.5),
]


def hold(sim, q, duration=0.5):
    """Hold joint angles q with gravity-compensated joint PD; return the phase result."""
    c = _core.JointPDController(q_ref=q, kp=[300.0] * 7, kd=[30.0] * 7)
    return sim.run(c, duration=duration, log_every=10)


@pytest.mark.parametrize("pose", POSES)
def test_static_free_tool_reads_no_external_force_after_compensation(pose):
    sim = Simulation(screwsim.build_scene())
    p, yaw, tilt = pose
    q = solve_ik(sim.model, p, tool_down(yaw=yaw, tilt=tilt))
    sim.reset(q)
    hold(sim, q)
    s = sim.state()
    assert np.linalg.norm(s.F_raw_A[:3]) > 1.0  # the raw sensor carries the tool's weight
    assert np.linalg.norm(s.F_ext_A[:3]) < 1e-3
    assert np.linalg.norm(s.F_ext_A[3:]) < 1e-4


def test_tool_mass_and_com_come_from_the_model():
    sim = Simulation(screwsim.build_scene())
    m = sim.model
    sd = m.body("screwdriver")
    assert sim.runner.adapter.tool_mass == pytest.approx(sd.subtreemass[0], rel=1e-12)
    com = sim.runner.adapter.tool_com_A
    assert abs(com[0]) < 1e-9 and abs(com[1]) < 1e-9 and 0.0 < com[2] < ToolSpec_tip()


def ToolSpec_tip():
    return screwsim.ToolSpec().tip_offset


def test_known_force_at_the_tip_is_read_within_two_percent():
    """A known 5 N force (and the moment it makes about the sensor) pushed on the tip."""
    sim = Simulation(screwsim.build_scene())
    q = solve_ik(sim.model, (0.5, 0.0, 0.42), tool_down(yaw=0.3, tilt=0.2))
    sim.reset(q)
    f = np.array([1.5, -2.0, 4.3])  # N, in {w}; |f| ~ 5 N
    body = sim.model.body("screwdriver").id
    tip_B = np.array([0.0, 0.0, screwsim.ToolSpec().tip_offset])  # the tip, in the body frame
    sim.runner.add_force_source(_core.BodyWrenchSource(model=sim.model, body=body, force=f,
                                                       torque=np.zeros(3), point=tip_B))
    hold(sim, q, duration=1.0)
    s = sim.state()
    # in {w} at the control point (= the tip): the force, no moment
    np.testing.assert_allclose(s.F_ext_P_W[:3], f, rtol=0.02, atol=0.02 * np.linalg.norm(f))
    assert np.linalg.norm(s.F_ext_P_W[3:]) < 0.02 * np.linalg.norm(f) * 0.2
    # in {a}: the same force rotated, and the moment r x f of the tip about the sensor
    R = s.R_WA
    np.testing.assert_allclose(s.F_ext_A[:3], R.T @ f, atol=0.02 * np.linalg.norm(f))
    tau_A = np.cross(tip_B, R.T @ f)
    np.testing.assert_allclose(s.F_ext_A[3:], tau_A, atol=0.02 * np.linalg.norm(tau_A))


def test_tip_pressed_on_a_plate_reads_the_contact_force_within_two_percent():
    """Push the tip onto the substrate (a fixed plate) with a pose servo aimed below it; the
    compensated reading must equal the contact force on the blade: MuJoCo's normal force plus
    the screwsim.friction plugin's friction."""
    scene = screwsim.build_scene()
    sim = Simulation(scene)
    top = scene.model.site("hole").pos[2]
    p_plate = np.array([scene.config.head_position[0] + 0.02, 0.0, top])
    R = tool_down(tilt=0.0)
    q = solve_ik(sim.model, p_plate + [0, 0, 0.003], R)
    sim.reset(q)
    # stiffness 2000 N/m aimed 2.5 mm into the plate: about 5 N
    ctrl = _core.PoseHoldController(p_ref=p_plate - [0, 0, 0.0025], R_ref=R, kp_lin=2000.0,
                                    kd_lin=60.0, kp_rot=300.0, kd_rot=10.0, d_null=2.0)
    sim.run(ctrl, duration=1.5, log_every=50)
    m, d = sim.model, sim.data
    mujoco.mj_forward(m, d)  # contact forces of the current state
    sd = m.body("screwdriver").id
    total = np.zeros(3)
    f6 = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        b1, b2 = m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]
        if sd not in (b1, b2):
            continue
        mujoco.mj_contactForce(m, d, i, f6)
        f_W = c.frame.reshape(3, 3).T @ f6[:3]  # force on geom2 by geom1, in {w}
        total += f_W if b2 == sd else -f_W
    # plus the friction the screwsim.friction plugin applied to the tool (its state)
    inst = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_PLUGIN, "contact_friction")
    adr = m.plugin_stateadr[inst]
    total += d.plugin_state[adr:adr + 3]
    s = sim.state()
    assert total[2] > 4.0  # the plate pushes the tool up
    np.testing.assert_allclose(s.F_ext_P_W[:3], total, atol=0.02 * np.linalg.norm(total))


def test_tare_removes_a_constant_sensor_bias_and_leaves_the_truth_alone():
    """A biased sensor zeroed on a free, still tool reads ~0 again; the truth log never moved."""
    sim = Simulation(screwsim.build_scene())
    q = solve_ik(sim.model, (0.45, 0.1, 0.35), tool_down(yaw=0.4, tilt=0.2))
    sim.reset(q)
    bias = (0.3, -0.2, 0.5)
    sim.set_sensor_model(screwsim.SensorConfig(force_bias=bias), seed=0)
    before = hold(sim, q, duration=0.3)
    F = before.log.F_ext_A[-20:].mean(axis=0)
    assert np.linalg.norm(F[:3]) > 0.5  # the bias shows
    a = sim.runner.adapter
    np.testing.assert_array_equal(a.wrench_offset, np.zeros(6))
    a.wrench_offset = F
    after = hold(sim, q, duration=0.3)
    assert np.linalg.norm(after.log.F_ext_A[-20:].mean(axis=0)[:3]) < 1e-3
    assert np.linalg.norm(after.log.F_ext_A_true[-20:, :3]) < 1e-3
    np.testing.assert_allclose(a.wrench_offset, F)


@pytest.mark.parametrize("bad", [(0.0,) * 5, (np.nan, 0, 0, 0, 0, 0), "x"])
def test_wrench_offset_rejects_bad_input(bad):
    a = Simulation(screwsim.build_scene()).runner.adapter
    with pytest.raises((ValueError, TypeError)):
        a.wrench_offset = bad
