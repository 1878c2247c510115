"""The C++ phase runner: equivalence with a Python loop, monitors, logs, divergence, errors."""

from __future__ import annotations

import threading
import time

import mujoco
import numpy as np
import pytest

import screwsim
from screwsim import _core
from screwsim.sim import LOG_COLUMNS, Simulation, python_tick


def pd(q, kp=200.0, kd=20.0):
    return _core.JointPDController(q_ref=q, kp=[kp] * 7, kd=[kd] * 7)


def test_gravity_compensated_arm_holding_still_drifts_less_than_a_tenth_of_a_mm(
        above_head_posture):
    sim = Simulation(screwsim.build_scene())
    q = above_head_posture
    sim.reset(q)
    # pure compensation: tau = C qd + N, no feedback at all
    res = sim.run(_core.JointPDController(q_ref=q, kp=[0.0] * 7, kd=[0.0] * 7),
                  duration=2.0, log_every=10)
    assert res.reason == "duration" and res.ticks == 2000
    drift = np.linalg.norm(res.log.p_WP - res.log.p_WP[0], axis=1).max()
    assert drift < 1e-4
    # and the same with a PD hold after a kick of 0.05 rad/s on every joint: it settles back
    sim.reset(q)
    sim.data.qvel[:7] = 0.05
    res = sim.run(pd(q), duration=2.0, log_every=10)
    assert np.linalg.norm(res.log.p_WP[-1] - res.log.p_WP[0]) < 1e-4


def test_cpp_runner_and_python_tick_loop_give_identical_trajectories(above_head_posture):
    q = above_head_posture
    target = q + np.array([0.1, -0.05, 0.1, 0.05, -0.1, 0.1, 0.2])
    sim = Simulation(screwsim.build_scene())
    sim.reset(q)
    res = sim.run(pd(target), duration=0.3)
    qpos_cpp, qvel_cpp = sim.data.qpos.copy(), sim.data.qvel.copy()
    taus = res.log.tau

    sim.reset(q)
    c = pd(target)
    taus_py = [python_tick(sim, c) for _ in range(300)]
    np.testing.assert_array_equal(sim.data.qpos, qpos_cpp)
    np.testing.assert_array_equal(sim.data.qvel, qvel_cpp)
    np.testing.assert_array_equal(np.array(taus_py), taus[:300])

    # and the C++ tick() stepped from Python
    sim.reset(q)
    sim.begin(pd(target), duration=0.3)
    while sim.tick():
        pass
    np.testing.assert_array_equal(sim.data.qpos, qpos_cpp)
    assert sim.result().ticks == res.ticks == 300


def test_phase_runs_its_duration_in_whole_ticks_and_logs_at_the_decimation(above_head_posture):
    sim = Simulation(screwsim.build_scene())
    sim.reset(above_head_posture)
    res = sim.run(pd(above_head_posture), duration=0.25, log_every=10)
    assert res.ticks == 250
    assert res.t_end == pytest.approx(0.25, abs=1e-12)
    assert res.log.data.shape == (26, len(LOG_COLUMNS))  # ticks 0, 10, ..., 240 + final row
    np.testing.assert_allclose(np.diff(res.log.time[:-1]), 0.01, atol=1e-12)
    assert len(LOG_COLUMNS) == 68 and LOG_COLUMNS[0] == "time" and LOG_COLUMNS[55] == "aux7"
    assert LOG_COLUMNS[65:] == ("Fc_true_fx", "Fc_true_fy", "Fc_true_fz")
    assert LOG_COLUMNS[56] == "Fa_true_fx" and LOG_COLUMNS[64] == "p_true_z"
    # screw columns are the ground truth pose (the screw rests on its thread)
    np.testing.assert_allclose(res.log.screw_position[-1], sim.data.body("screw").xpos, atol=1e-12)


def test_monitor_ends_the_phase_with_its_label(above_head_posture):
    sim = Simulation(screwsim.build_scene())
    q = above_head_posture
    sim.reset(q)
    # move the tip down towards the head: the travel monitor fires after 5 mm
    s = sim.state()
    ctrl = _core.PoseHoldController(p_ref=s.p_WP - [0, 0, 0.01], R_ref=s.R_WP, kp_lin=500.0,
                                    kd_lin=60.0)
    mon = _core.TravelMonitor(label="moved_5mm", direction=[0, 0, -1], distance=0.005)
    res = sim.run(ctrl, monitors=[mon], duration=2.0)
    assert res.reason == "monitor" and res.label == "moved_5mm"
    assert res.ticks < 2000
    assert s.p_WP[2] - sim.state().p_WP[2] >= 0.005


def test_wrench_monitor_sees_a_force_pushed_on_the_tool(above_head_posture):
    sim = Simulation(screwsim.build_scene())
    q = above_head_posture
    sim.reset(q)
    sim.data.xfrc_applied[sim.model.body("screwdriver").id, :3] = [0.0, 0.0, 3.0]
    mon = _core.WrenchThresholdMonitor(label="pushed", signal=_core.WrenchSignal.CONTROL_POINT_WORLD,
                                       component=2, threshold=2.0, above=True, hold_ticks=3)
    res = sim.run(pd(q), monitors=[mon], duration=1.0)
    assert res.label == "pushed" and res.ticks == 3  # the sensor lags one physics step


def test_joint_limit_monitor(above_head_posture):
    sim = Simulation(screwsim.build_scene())
    q = above_head_posture
    sim.reset(q)
    target = q.copy()
    target[6] = 3.2  # beyond j7's limit
    res = sim.run(pd(target, kp=100.0), monitors=[_core.JointLimitMonitor(label="j_limit", margin=0.1)],
                  duration=5.0)
    assert res.label == "j_limit"
    assert sim.q[6] > 3.05433 - 0.1


def test_a_blow_up_ends_the_phase_as_diverged(above_head_posture):
    sim = Simulation(screwsim.build_scene())
    sim.reset(above_head_posture)
    body = sim.model.body("screwdriver").id
    sim.runner.add_force_source(_core.BodyWrenchSource(model=sim.model, body=body,
                                                       force=[0.0, 0.0, 1e12], torque=[0, 0, 0],
                                                       point=[0, 0, 0]))
    res = sim.run(pd(above_head_posture), duration=1.0)
    assert res.diverged and res.label == "diverged" and res.ticks < 1000
    assert res.detail


def test_force_sources_act_for_one_step_and_leave_user_forces_untouched(above_head_posture):
    sim = Simulation(screwsim.build_scene())
    sim.reset(above_head_posture)
    sim.data.qfrc_applied[:] = 0.123
    sim.runner.add_force_source(_core.BodyWrenchSource(model=sim.model, body=1, force=[1, 2, 3],
                                                       torque=[0, 0, 0], point=[0, 0, 0]))
    sim.run(pd(above_head_posture), duration=0.01)
    assert np.all(sim.data.qfrc_applied == 0.123)
    assert np.all(sim.data.xfrc_applied == 0.0)


def test_runner_releases_the_gil(above_head_posture):
    sim = Simulation(screwsim.build_scene())
    sim.reset(above_head_posture)
    counter = [0]
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            counter[0] += 1
            time.sleep(0.0005)

    t = threading.Thread(target=spin)
    t.start()
    try:
        time.sleep(0.01)
        before = counter[0]
        t0 = time.perf_counter()
        sim.run(pd(above_head_posture), duration=10.0, log_every=100)
        wall = time.perf_counter() - t0
        during = counter[0] - before
    finally:
        stop.set()
        t.join()
    # with the GIL held the other thread could not run at all until the phase ends
    assert wall > 0.05 and during > 10


@pytest.mark.parametrize(
    ("call", "exc", "message"),
    [
        (lambda s, q: s.run(pd(q), duration=-1.0), ValueError, "duration must be a finite number > 0"),
        (lambda s, q: s.run(pd(q), duration=float("nan")), ValueError, "duration must be a finite"),
        (lambda s, q: s.run(pd(q), duration=1.0, log_every=0), ValueError, "log_every must be an integer >= 1"),
        (lambda s, q: s.run(pd(q), monitors=[1], duration=1.0), TypeError, "monitors must be screwsim Monitor"),
        (lambda s, q: _core.JointPDController(q_ref=q[:6], kp=[1] * 7, kd=[1] * 7), ValueError,
         "q_ref must have shape (7,), got (6,)"),
        (lambda s, q: _core.JointPDController(q_ref=q, kp=[-1] * 7, kd=[1] * 7), ValueError,
         "kp must be finite and >= 0"),
        (lambda s, q: _core.JointPDController(q_ref=q * np.nan, kp=[1] * 7, kd=[1] * 7), ValueError,
         "q_ref must be finite"),
        (lambda s, q: _core.Runner(s.model, s.data, 0.0007), ValueError,
         "must be an integer multiple of the model timestep"),
        (lambda s, q: _core.Runner(1, s.data), TypeError, "model must be a mujoco.MjModel"),
        (lambda s, q: setattr(s, "control_point", [0, 0]), ValueError,
         "control_point must have shape (3,), got (2,)"),
        (lambda s, q: _core.TravelMonitor(label="x", direction=[0, 0, 1], distance=0.0), ValueError,
         "distance must be finite and > 0"),
        (lambda s, q: _core.WrenchThresholdMonitor(label="x", signal=_core.WrenchSignal.SENSOR,
                                                   component=7, threshold=1.0), ValueError,
         "component must be in [-2, 5]"),
        (lambda s, q: s.reset([0.0] * 6), ValueError, "q must have shape (7,)"),
    ],
)
def test_bad_runner_arguments_raise_clear_errors(above_head_posture, call, exc, message):
    sim = Simulation(screwsim.build_scene())
    with pytest.raises(exc) as err:
        call(sim, above_head_posture)
    assert message in str(err.value)


def test_native_module_matches_the_loaded_mujoco():
    assert _core.MJ_VERSION_HEADER == mujoco.mj_version() == _core.mj_version()
