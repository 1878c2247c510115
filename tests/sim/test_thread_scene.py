"""The thread model as the screw-hole physics in the scene (screwsim.thread plugin): stepped by
plain mujoco.mj_step here, so it holds for any caller (the C++ runner, Python, the viewer)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import screwsim
from screwsim.scene import thread_placement


def screw_angle(d, b):
    R = d.xmat[b].reshape(3, 3)
    return math.atan2(R[1, 0], R[0, 0])


def turn_screw(*, timestep=5e-4, omega=-1.0, push=5.0, angle=2 * math.pi, drive_angle=0.3,
               premount_gap=3e-3, max_time=30.0, gain=0.05):
    """Push the screw into its hole with ``push`` N and turn it at ``omega`` rad/s (< 0:
    clockwise seen from the head, tightening) until it has turned ``angle`` or the time runs
    out. The drive is a velocity servo tau = gain (omega - w) about the screw's axis, made of
    implicit joint damping (gain, N m s/rad) plus the torque gain * omega: an explicit servo that
    stiff would be unstable on the screw's 6e-7 kg m^2.
    Returns (turned rad, advance m along world -z, mean drive torque N m, scene, data)."""
    scene = screwsim.build_scene(timestep=timestep, drive_angle=drive_angle,
                                 premount_gap=premount_gap)
    m, d = scene.model, scene.data
    b = m.body("screw").id
    dof = m.joint("screw_free").dofadr[0]
    mujoco.mj_forward(m, d)
    d.xfrc_applied[b, :3] = [0.0, 0.0, -push]
    for _ in range(int(0.3 / timestep)):
        mujoco.mj_step(m, d)
    z0, a_prev, turned, t0 = d.xpos[b, 2], screw_angle(d, b), 0.0, d.time
    m.dof_damping[dof + 5] = gain           # about the screw's own z axis (= world z here)
    d.xfrc_applied[b, 3:] = [0.0, 0.0, gain * omega]
    torques = []
    while abs(turned) < angle and d.time - t0 < max_time:
        wz = (d.xmat[b].reshape(3, 3) @ d.qvel[dof + 3:dof + 6])[2]
        torques.append(gain * (omega - wz))
        mujoco.mj_step(m, d)
        a = screw_angle(d, b)
        turned += (a - a_prev + math.pi) % (2 * math.pi) - math.pi
        a_prev = a
    return turned, z0 - d.xpos[b, 2], float(np.mean(np.abs(torques))), scene, d


def test_screw_turned_one_revolution_advances_one_pitch_within_one_percent():
    turned, advance, _, scene, _ = turn_screw()
    assert turned == pytest.approx(-2 * math.pi, abs=0.05)
    per_rev = advance / (abs(turned) / (2 * math.pi))
    assert per_rev == pytest.approx(scene.config.screw.pitch, rel=0.01)


def test_screw_turned_the_other_way_backs_out_one_pitch_per_revolution():
    turned, advance, _, scene, _ = turn_screw(omega=1.0, push=-2.0)
    assert turned == pytest.approx(2 * math.pi, abs=0.05)
    assert advance / (turned / (2 * math.pi)) == pytest.approx(-scene.config.screw.pitch, rel=0.01)


def test_halving_the_physics_timestep_changes_the_advance_by_less_than_one_percent():
    a1 = turn_screw(timestep=5e-4)
    a2 = turn_screw(timestep=2.5e-4)
    per_rev = [adv / abs(t) for t, adv, *_ in (a1, a2)]
    assert per_rev[1] == pytest.approx(per_rev[0], rel=0.01)


def test_screw_left_alone_neither_sinks_drifts_nor_chatters_for_ten_seconds():
    scene = screwsim.build_scene(drive_angle=0.7)
    m, d = scene.model, scene.data
    b = m.body("screw").id
    dof = m.joint("screw_free").dofadr[0]
    mujoco.mj_forward(m, d)
    z_start = d.xpos[b, 2]
    steps = int(10.0 / m.opt.timestep)
    z, ang, ke = [], [], []
    for i in range(steps):
        mujoco.mj_step(m, d)
        if i % 100 == 0:
            z.append(d.xpos[b, 2])
            ang.append(screw_angle(d, b))
            v = d.qvel[dof:dof + 6]
            ke.append(0.5 * m.body_mass[b] * v[:3] @ v[:3] + 0.5 * m.body_inertia[b] @ v[3:] ** 2)
    z, ang, ke = np.array(z), np.unwrap(np.array(ang)), np.array(ke)
    settled = slice(len(z) // 10, None)  # after the first second
    # it drops onto a flank: the free play plus a few um under its own weight, and stays
    model = screwsim.ThreadModel(scene.config.screw, stiffness=scene.config.thread_stiffness)
    drop = z_start - z[-1]
    assert model.axial_free_play < drop < model.axial_free_play + 20e-6
    assert np.ptp(z[settled]) < 1e-6            # no drift or sinking: < 1 um in 9 s
    assert np.ptp(ang[settled]) < 5e-3          # < 5 mrad of creep about its axis in 9 s
    assert ke[settled].max() < 1e-9             # no chatter: energy bounded and tiny (J)
    assert np.all(np.isfinite(d.qpos))


def test_head_seats_on_the_substrate_and_stops_the_screw():
    # clamped between its head and the thread, the screw's axial mode is the thread's stiffness
    # (~1e7 N/m at 100 N) on 18 g: that needs the finer step the driving skill seats with
    turned, advance, torque, scene, d = turn_screw(premount_gap=0.5e-3, angle=4 * math.pi,
                                                   max_time=5.0, timestep=2.5e-4)
    m = scene.model
    # the screw went down until the head's underside met the substrate, and no further
    sc = scene.config.screw
    underside = d.xpos[m.body("screw").id, 2] + sc.length
    top = m.site("hole").pos[2]
    assert abs(underside - top) < 20e-6
    assert 0.0 < advance < thread_placement(scene.config)[1]
    assert abs(turned) < 4 * math.pi - 1.0      # stalled: the drive's torque is not enough now
    # the head rests on the substrate: bearing contacts carry the clamp load
    bearing = [i for i in range(d.ncon) if m.geom(d.contact[i].geom1).name.startswith("bearing")
               or m.geom(d.contact[i].geom2).name.startswith("bearing")]
    assert len(bearing) >= 4


def test_thread_plugin_state_reports_the_wrench_and_the_friction_capacity():
    scene = screwsim.build_scene()
    m, d = scene.model, scene.data
    for _ in range(2000):
        mujoco.mj_step(m, d)
    inst = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_PLUGIN, "thread")
    st = d.plugin_state[m.plugin_stateadr[inst]:m.plugin_stateadr[inst] + 11]
    weight = m.body_mass[m.body("screw").id] * 9.81
    # holding the screw's weight: in {h} (z down) the thread pushes up, i.e. -z
    assert st[2] == pytest.approx(-weight, rel=0.02)
    assert st[6] > weight and 0.8 * 3.8e-3 < st[7] < 1.07 * 5e-3
    assert st[8] == pytest.approx(scene.config.thread_friction * st[6] * st[7], rel=1e-12)
    # the spin's Coulomb friction (regularized below the slip speed v_s at the contact) is
    # integrated implicitly: its slope capacity / sqrt(w^2 + (v_s / r)^2) is the spin dof's
    # damping, and the torque applied is -slope * w (no bearing load: the head is free)
    dof = m.joint("screw_free").dofadr[0]
    w = d.qvel[dof + 5]
    v_s = scene.config.spin_slip_velocity
    slope = st[8] / math.sqrt(w**2 + (v_s / st[7]) ** 2)
    assert m.dof_damping[dof + 5] == pytest.approx(slope, rel=1e-9)
    assert st[9] == 0.0 and st[10] == pytest.approx(-slope * w, rel=1e-9)
    assert m.dof_frictionloss[dof + 5] == 0.0


@pytest.mark.parametrize("thread_kernel", screwsim.thread_kernels(), indirect=True)
@pytest.mark.parametrize("refine", [1, 4])
@pytest.mark.parametrize("compliance", [True, False])
def test_thread_plugin_applies_the_thread_models_wrench_with_its_refinement(refine, compliance,
                                                                            thread_kernel):
    """The plugin's wrench (state[0:6], in {h}) is ThreadModel's with the scene's sections,
    refinement (SceneConfig.thread_refine) and load over the turns (thread_compliance), here
    for a screw tilted onto its flanks, where the refinement acts; with each wrench kernel
    (the plugin follows set_thread_kernel)."""
    assert screwsim.thread_kernel() == thread_kernel
    scene = screwsim.build_scene(thread_refine=refine, thread_compliance=compliance)
    m, d = scene.model, scene.data
    cfg = scene.config
    adr = m.joint("screw_free").qposadr[0]
    q = d.qpos[adr + 3:adr + 7].copy()
    tilt = np.zeros(4)
    mujoco.mju_axisAngle2Quat(tilt, np.array([1.0, 0.0, 0.0]), 0.025)
    mujoco.mju_mulQuat(d.qpos[adr + 3:adr + 7], q, tilt)
    mujoco.mj_forward(m, d)
    inst = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_PLUGIN, "thread")
    st = d.plugin_state[m.plugin_stateadr[inst]:m.plugin_stateadr[inst] + 6]
    R_wh, p_wh = d.site("hole").xmat.reshape(3, 3), d.site("hole").xpos
    b = m.body("screw").id
    X = np.eye(4)
    X[:3, :3] = R_wh.T @ d.xmat[b].reshape(3, 3)
    X[:3, 3] = R_wh.T @ (d.xpos[b] - p_wh)
    geo = screwsim.ThreadGeometry.from_spec(cfg.screw)
    depth = cfg.hole_depth if cfg.hole_depth is not None else cfg.screw.length + 5e-3
    model = screwsim.ThreadModel(geo, geo.tapped_hole(scale=cfg.hole_scale, depth=depth),
                                 stiffness=cfg.thread_stiffness, friction=0.0,
                                 sections=cfg.thread_sections, refine=refine,
                                 compliance=cfg.thread_compliance)
    det = model.wrench_details(X)
    assert (det.elastic_shift > 0.0) == compliance
    assert np.linalg.norm(det.wrench[:3]) > 1.0  # in contact
    assert (det.refined_intervals > 0) == (refine > 1)
    np.testing.assert_allclose(st, det.wrench, rtol=1e-9, atol=1e-9 * np.abs(det.wrench).max())


def test_scene_without_thread_has_no_thread_plugin():
    m0 = screwsim.build_scene().without_thread()
    names = [mujoco.mj_id2name(m0, mujoco.mjtObj.mjOBJ_PLUGIN, i) for i in range(m0.nplugin)]
    assert "thread" not in names and m0.nplugin == screwsim.build_scene().model.nplugin - 1


@pytest.mark.parametrize("value, message", [
    ("2.5", "config 'refine' must be an integer"),
    ("0", "refine must be an integer in [1, 64], got 0"),
    ("12.5", "config 'sections' must be an integer"),
])
def test_thread_plugin_rejects_a_bad_sections_or_refine_naming_it(value, message):
    """A hand-written MJCF's plugin config: no silent truncation of a fractional count."""
    import re

    xml = screwsim.build_scene().to_xml()
    key = "sections" if "sections" in message else "refine"
    bad = re.sub(rf'(key="{key}" value=")[^"]*"', rf"\g<1>{value}\"", xml)
    assert bad != xml
    with pytest.raises(ValueError, match=re.escape(message)):
        mujoco.MjModel.from_xml_string(bad)
