"""The sensor model in the 1 kHz loop: controllers and monitors see the corrupted signals, the
log keeps the truth beside them, latency is exact in ticks, encoder noise moves the whole robot
model, sampling is once per tick, and nothing allocates per tick."""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
import textwrap

import mujoco
import numpy as np
import pytest
import screwsim
from screwsim import SensorConfig, _core
from screwsim import control as C
from screwsim.kinematics import solve_ik, tool_down
from screwsim.sim import Simulation


def hold_sim(tilt=math.pi / 10):
    sim = Simulation(screwsim.build_scene())
    p = np.array(sim.scene.config.head_position) + [0.0, 0.0, 0.02]
    R = tool_down(tilt=tilt)
    sim.reset(solve_ik(sim.model, p, R))
    return sim, p, R


def hold(p, R):
    return _core.PoseHoldController(p_ref=p, R_ref=R)


def test_without_a_sensor_model_the_truth_columns_equal_what_the_controller_saw():
    sim, p, R = hold_sim()
    log = sim.run(hold(p, R), duration=0.2).log
    assert log.F_ext_A_true.tobytes() == log.F_ext_A.tobytes()
    assert log.p_WP_true.tobytes() == log.p_WP.tobytes()


def test_a_perfect_sensor_config_is_the_identity_bit_for_bit():
    logs = []
    for config in (None, SensorConfig(), {}):
        sim, p, R = hold_sim()
        if isinstance(config, dict):
            sim.runner.set_sensor_model(config, 5)  # the native path, all stages off
        else:
            sim.set_sensor_model(config, seed=5)
        logs.append(sim.run(hold(p, R), duration=0.3).log.data)
    assert logs[0].tobytes() == logs[1].tobytes() == logs[2].tobytes()


def test_monitors_see_the_biased_reading():
    # a +3 N bias of the raw fz reading reads as rho_a fz = -3 N: the monitor fires as soon as
    # its hold time is over. (Tick 0 reads the reset's free-fall sample: rho_a is the tool's
    # weight there, about -1.2 N in fz; hence 3 ticks.)
    for bias, fires in ((0.0, False), (3.0, True)):
        sim, p, R = hold_sim()
        sim.set_sensor_model(SensorConfig(force_bias=(0.0, 0.0, bias)), seed=0)
        mon = C.wrench_below(2, -2.0, signal="sensor", hold_ticks=3, label="pressed")
        res = sim.run(hold(p, R), monitors=[mon], duration=0.3)
        assert (res.label == "pressed") == fires
        if fires:
            assert res.ticks == 2
            assert abs(res.log.F_ext_A_true[-1, 2]) < 0.05  # nothing touches the tool


def test_controllers_see_the_corrupted_wrench_and_the_log_keeps_the_truth():
    sim, _, _ = hold_sim()
    cfg = SensorConfig(force_noise=0.05, force_bias=(0.2, -0.1, 0.3), latency=0.004)
    sim.set_sensor_model(cfg, seed=9)
    # a hybrid phase in {w}: its aux0..5 are the wrench its force loops saw (unfiltered here)
    phase = C.Phase(force_filter_hz=0.0, duration=0.3)
    log = sim.run(phase.controller(), duration=0.3).log
    assert log.aux[:-1, :6].tobytes() == log.F_ext_P_W[:-1].tobytes()
    np.testing.assert_array_equal(C.Log(log.data).F_ext_A_true, log.F_ext_A_true)
    np.testing.assert_array_equal(C.Log(log.data).p_WP_true, log.p_WP_true)
    err = log.F_ext_A[10:, :3] - log.F_ext_A_true[10:, :3]  # after the reset's first sample
    np.testing.assert_allclose(err.mean(axis=0), [-0.2, 0.1, -0.3], atol=0.01)
    np.testing.assert_allclose(err.std(axis=0), 0.05, rtol=0.1)


@pytest.mark.parametrize("ticks", [0, 2, 5, 10])
def test_a_force_step_reaches_the_controller_exactly_latency_ticks_after_the_truth(ticks):
    sim, p, R = hold_sim()
    sim.set_sensor_model(SensorConfig(latency=ticks * 1e-3), seed=0)
    sim.begin(hold(p, R), duration=0.1)
    for _ in range(20):
        sim.tick()
    body = sim.model.body("screwdriver").id
    sim.runner.add_force_source(
        _core.BodyWrenchSource(
            model=sim.model, body=body, force=[0.0, 0.0, 5.0], torque=[0, 0, 0], point=[0, 0, 0.288]
        )
    )
    while sim.tick():
        pass
    log = sim.result().log
    fw_true = np.linalg.norm(log.F_ext_A_true[:, :3], axis=1)
    fw_seen = np.linalg.norm(log.F_ext_A[:, :3], axis=1)
    k_true = int(np.argmax(fw_true > 2.5))
    k_seen = int(np.argmax(fw_seen > 2.5))
    assert k_true > 20
    assert k_seen - k_true == ticks
    # the delayed signal is the true one shifted: the same reading, with the compensation of
    # the current pose (the arm barely moves: within 1 mN)
    n = len(log) - 1
    np.testing.assert_allclose(log.F_ext_A[ticks:n], log.F_ext_A_true[: n - ticks], atol=1e-3)


def test_encoder_noise_is_added_to_q_and_qd_and_the_robot_model_follows_the_measured_q():
    sim, p, R = hold_sim()
    cfg = SensorConfig(joint_noise=2e-4, joint_velocity_noise=1e-3)
    sim.set_sensor_model(cfg, seed=4)
    reference = _core.SensorModel(cfg.to_core(), 1e-3, 4)
    m, d = sim.model, sim.data
    qadr = [m.joint(f"j{i}").qposadr[0] for i in range(1, 8)]
    dadr = [m.joint(f"j{i}").dofadr[0] for i in range(1, 8)]
    sim.begin(hold(p, R), duration=0.05)
    scratch = mujoco.MjData(m)
    for _ in range(30):
        q_true, qd_true = d.qpos[qadr].copy(), d.qvel[dadr].copy()
        sim.tick()
        s = sim.runner.state
        dq, dqd = reference.sample_joints(1)
        np.testing.assert_array_equal(s.q, q_true + dq[0])
        np.testing.assert_array_equal(s.qd, qd_true + dqd[0])
    # the kinematics and dynamics are those of the measured state
    scratch.qpos[:] = d.qpos
    scratch.qvel[:] = d.qvel
    scratch.qpos[qadr] = s.q
    scratch.qvel[dadr] = s.qd
    mujoco.mj_forward(m, scratch)
    tip = m.site("tip").id
    np.testing.assert_allclose(s.p_WP, scratch.site_xpos[tip], rtol=0, atol=1e-12)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, scratch, M)
    np.testing.assert_allclose(s.M, M[np.ix_(dadr, dadr)], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(s.bias, scratch.qfrc_bias[dadr], rtol=1e-12, atol=1e-12)
    assert np.linalg.norm(s.p_WP - sim.runner.log[-1, 62:65]) > 1e-6  # the truth differs


def test_the_encoder_path_with_zero_error_is_mujocos_own_robot_model_bit_for_bit():
    sim, _, _ = hold_sim(tilt=0.3)
    sim.data.qvel[:7] = 0.1
    mujoco.mj_forward(sim.model, sim.data)
    s0 = sim.state()
    # errors of 1e-300 rad vanish in q + dq: the private copy is evaluated at the true state
    sim.set_sensor_model(SensorConfig(joint_noise=1e-300, joint_velocity_noise=1e-300), seed=1)
    s1 = sim.state()
    for k in (
        "q",
        "qd",
        "M",
        "bias",
        "J_WP",
        "Jdot_qd_WP",
        "V_WP",
        "p_WP",
        "R_WP",
        "p_WA",
        "R_WA",
        "F_raw_A",
        "F_ext_A",
        "F_ext_P_W",
    ):
        assert getattr(s0, k).tobytes() == getattr(s1, k).tobytes(), k


def test_the_sensor_is_sampled_once_per_tick_and_reset_replays_it():
    cfg = SensorConfig(
        force_noise=0.05,
        torque_noise=1e-3,
        force_drift=0.01,
        dropout=0.1,
        latency=0.003,
        joint_noise=1e-4,
    )

    def run(extra_reads):
        sim, p, R = hold_sim()
        sim.set_sensor_model(cfg, seed=3)
        rows = []
        for _ in range(2):
            rows.append(sim.run(hold(p, R), duration=0.1).log.data)
            if extra_reads:  # reading the state between phases must not consume samples
                a, b = sim.state(), sim.state()
                assert a.F_ext_A.tobytes() == b.F_ext_A.tobytes()
                assert a.q.tobytes() == b.q.tobytes()
        return np.vstack(rows), sim, p, R

    plain, sim, p, R = run(False)
    assert run(True)[0].tobytes() == plain.tobytes()
    # going back in time (a reset) restarts the sensor from its seed
    sim.reset(solve_ik(sim.model, p, R))
    again = sim.run(hold(p, R), duration=0.1).log.data
    assert again.tobytes() == plain[: len(again)].tobytes()


def test_bad_sensor_configs_raise_clear_errors():
    sim, _, _ = hold_sim()
    with pytest.raises(TypeError, match="config must be a SensorConfig or None, got dict"):
        sim.set_sensor_model({"noise_std": [0.1] * 6}, seed=0)
    with pytest.raises(
        ValueError,
        match=r"latency must be a whole number of control periods "
        r"\(0.001 s\), got 0.0025",
    ):
        sim.set_sensor_model(SensorConfig(latency=0.0025), seed=0)
    with pytest.raises(ValueError, match=r"seed must be an integer in \[0, inf\], got -2"):
        sim.set_sensor_model(SensorConfig(force_noise=0.1), seed=-2)
    with pytest.raises(TypeError, match="sensor must be a SensorConfig or None, got float"):
        screwsim.run_trial(seed=0, sensor=0.05)


@pytest.mark.parametrize(
    "kwargs, exc, message",
    [
        (
            {"force_noise": -0.01},
            ValueError,
            "force_noise must be a finite number in [0.0, 580.0], got -0.01",
        ),
        ({"force_noise": (0.1, 0.1)}, ValueError, "force_noise must have shape (3,), got (2,)"),
        (
            {"torque_resolution": (0, -1e-3, 0)},
            ValueError,
            "torque_resolution must be in [0.0, 20.0] on every axis, got [0.0, -0.001, 0.0]",
        ),
        (
            {"force_bias": math.nan},
            ValueError,
            "force_bias must be a finite number in [-580.0, 580.0], got nan",
        ),
        (
            {"force_bias": True},
            TypeError,
            "force_bias must be a number or a sequence of 3 numbers, got bool",
        ),
        ({"torque_noise": "0.1"}, TypeError, "torque_noise must be a real number, got str"),
        (
            {"drift_time_constant": 0.0},
            ValueError,
            "drift_time_constant must be > 0 (inf: a random walk), got 0.0",
        ),
        (
            {"filter_cutoff": -5.0},
            ValueError,
            "filter_cutoff must be a finite number in [0.0, 100000.0], got -5.0",
        ),
        ({"latency": 1.5}, ValueError, "latency must be a finite number in [0.0, 1.0], got 1.5"),
        ({"dropout": 1.0}, ValueError, "dropout must be a finite number in [0.0, 1.0), got 1.0"),
        ({"joint_noise": [1e-4] * 6}, ValueError, "joint_noise must have shape (7,), got (6,)"),
    ],
)
def test_sensor_config_validates_every_field(kwargs, exc, message):
    with pytest.raises(exc) as e:
        SensorConfig(**kwargs)
    assert str(e.value) == message


def test_sensor_config_maps_to_the_native_fields():
    cfg = SensorConfig(
        force_noise=(0.01, 0.02, 0.03),
        torque_noise=1e-3,
        force_bias=0.1,
        latency=0.005,
        joint_noise=1e-4,
    )
    core = cfg.to_core()
    assert core["noise_std"] == (0.01, 0.02, 0.03, 1e-3, 1e-3, 1e-3)
    assert core["bias"] == (0.1,) * 3 + (0.0,) * 3
    assert core["q_noise_std"] == (1e-4,) * 7
    native = _core.SensorModel(core, 1e-3, 0)
    assert native.latency_ticks == cfg.latency_ticks(1e-3) == 5
    assert cfg.enabled and not SensorConfig().enabled
    assert cfg.replace(latency=0.0).latency == 0.0


SHIM = r"""
#include <stddef.h>
extern void *__libc_malloc(size_t);
extern void *__libc_calloc(size_t, size_t);
extern void *__libc_realloc(void *, size_t);
static long count = 0;
static int on = 0;
void *malloc(size_t n) { if (on) __atomic_add_fetch(&count, 1, __ATOMIC_RELAXED); return __libc_malloc(n); }
void *calloc(size_t a, size_t b) { if (on) __atomic_add_fetch(&count, 1, __ATOMIC_RELAXED); return __libc_calloc(a, b); }
void *realloc(void *p, size_t n) { if (on) __atomic_add_fetch(&count, 1, __ATOMIC_RELAXED); return __libc_realloc(p, n); }
long screwsim_alloc_count(void) { return count; }
void screwsim_alloc_enable(int e) { on = e; }
"""

CHILD = textwrap.dedent("""
    import ctypes, math
    import numpy as np
    import screwsim
    from screwsim import SensorConfig, _core
    from screwsim.kinematics import solve_ik, tool_down
    from screwsim.sim import Simulation
    lib = ctypes.CDLL(None)
    lib.screwsim_alloc_count.restype = ctypes.c_long
    sim = Simulation(screwsim.build_scene())
    p = np.array(sim.scene.config.head_position) + [0, 0, 0.02]
    R = tool_down(tilt=math.pi / 10)
    sim.reset(solve_ik(sim.model, p, R))
    sim.set_sensor_model(SensorConfig(force_noise=0.05, torque_noise=1e-3, force_bias=0.1,
                                      force_drift=0.01, force_resolution=1e-3, filter_cutoff=200,
                                      latency=0.005, dropout=0.05, joint_noise=1e-4,
                                      joint_velocity_noise=1e-3), seed=1)
    ctl = _core.PoseHoldController(p_ref=p, R_ref=R)
    counts = []
    for duration in (0.2, 5.2):
        lib.screwsim_alloc_enable(1)
        c0 = lib.screwsim_alloc_count()
        sim.runner.run(controller=ctl, monitors=[], duration=duration, log_every=100000)
        counts.append(lib.screwsim_alloc_count() - c0)
        lib.screwsim_alloc_enable(0)
    print(counts[0], counts[1])
""")


@pytest.mark.skipif(
    shutil.which("gcc") is None or not sys.platform.startswith("linux"),
    reason="needs gcc and glibc",
)
def test_the_loop_with_every_sensor_fault_on_does_not_allocate(tmp_path):
    src = tmp_path / "shim.c"
    src.write_text(SHIM)
    lib = tmp_path / "libshim.so"
    subprocess.run(["gcc", "-O2", "-shared", "-fPIC", "-o", str(lib), str(src)], check=True)
    env = dict(os.environ, LD_PRELOAD=str(lib))
    out = subprocess.run(
        [sys.executable, "-c", CHILD],
        env=env,
        capture_output=True,
        text=True,
        check=True,
        timeout=120,
    )
    few, many = map(int, out.stdout.split()[-2:])
    # 5000 more ticks: any per-tick allocation would add >= 5000
    assert many - few < 50, (few, many)
