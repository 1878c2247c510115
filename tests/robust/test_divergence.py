"""A simulation that goes unstable ends its phase as "diverged" (each criterion provoked on
purpose), a trial turns that into failure="diverged", and a sweep carries on past it."""

from __future__ import annotations

import math

import numpy as np
import pytest
import screwsim
from screwsim import SceneConfig, _core
from screwsim.kinematics import solve_ik, tool_down
from screwsim.sim import Simulation


@pytest.fixture(autouse=True)
def _mujoco_log_elsewhere(tmp_path, monkeypatch):
    """MuJoCo appends its warnings to MUJOCO_LOG.TXT in the working directory."""
    monkeypatch.chdir(tmp_path)


def held_sim(config=None, *, height=0.02):
    sim = Simulation(screwsim.build_scene(config))
    p = np.array(sim.scene.config.head_position) + [0.0, 0.0, height]
    R = tool_down(tilt=math.pi / 10)
    q = solve_ik(sim.model, p, R)
    sim.reset(q)
    return sim, q, _core.PoseHoldController(p_ref=p, R_ref=R)


def test_an_absurd_thread_stiffness_makes_mujoco_reset_and_the_phase_diverge():
    sim, _, ctl = held_sim(SceneConfig(thread_stiffness=1e16))
    res = sim.run(ctl, duration=0.5)
    assert res.diverged and res.label == "diverged"
    assert res.detail == "MuJoCo warning: bad qacc (simulation reset by MuJoCo)"
    # the end time is when it blew up, not the time MuJoCo's reset left in the data
    assert res.t_end == pytest.approx(res.ticks * 1e-3, abs=1e-3) and res.t_end > 0.01


def test_a_stiff_thread_that_rings_up_diverges_on_speed():
    sim, _, ctl = held_sim(SceneConfig(thread_stiffness=1e15))  # (1e14 is still stable)
    res = sim.run(ctl, duration=0.5)
    assert res.diverged
    assert res.detail.startswith("qvel[") and res.detail.endswith("exceeds 1000.000000")


def test_a_huge_kinetic_energy_diverges_before_any_speed_limit():
    sim, _, ctl = held_sim()
    sim.data.qvel[:7] = 100.0  # rad/s, below the 1e3 speed limit
    res = sim.run(ctl, duration=0.5)
    assert res.diverged and res.ticks == 1
    assert res.detail.startswith("kinetic energy ") and res.detail.endswith(
        " J exceeds 1000.000000 J"
    )


def test_a_deep_contact_penetration_diverges():
    # the tip starts 3 mm inside the screw head
    head_top = SceneConfig().head_position[2]
    sim, _, ctl = held_sim(height=-0.003)
    assert sim.state().p_WP[2] < head_top - 0.0025
    res = sim.run(ctl, duration=0.5)
    assert res.diverged and res.ticks == 1
    assert "penetrates" in res.detail and "(limit 1.000000 mm)" in res.detail


def test_a_non_finite_torque_ends_the_phase_before_it_reaches_the_arm():
    sim, q, _ = held_sim()
    ctl = _core.JointPDController(q_ref=q + 10.0, kp=[1e308] * 7, kd=[0.0] * 7)  # kp e = inf
    qpos = sim.data.qpos.copy()
    res = sim.run(ctl, duration=0.5)
    assert res.diverged and res.ticks == 0
    assert res.detail == "controller 'joint_pd' returned a non-finite torque"
    np.testing.assert_array_equal(sim.data.qpos, qpos)  # no step was taken


def test_a_diverged_hold_trial_is_labelled_diverged():
    r = screwsim.run_trial(seed=2, scene=SceneConfig(thread_stiffness=1e15))
    assert not r.success and r.failure == "diverged"
    assert r.phases[0].reason == "diverged" and r.phases[0].label == "diverged"
    assert r.phases[0].detail  # which criterion, e.g. MuJoCo's bad-qacc warning
    assert 0.01 < r.sim_time_s < 0.5
    assert all(np.isfinite(v) for v in r.metrics.values())


def blow_up_odd_seeds(sim, setup):
    """Fault injection (picklable for worker processes): a 1e12 N push on odd seeds."""
    if setup.seed % 2:
        body = sim.model.body("screwdriver").id
        sim.runner.add_force_source(
            _core.BodyWrenchSource(
                model=sim.model,
                body=body,
                force=[0.0, 0.0, 1e12],
                torque=[0, 0, 0],
                point=[0, 0, 0],
            )
        )


@pytest.mark.parametrize("workers", [1, 2])
def test_a_sweep_carries_on_after_a_diverged_trial(workers):
    seeds = [0, 1, 2, 3]
    table = screwsim.run_trials(
        seeds, task="hold", workers=workers, inject=blow_up_odd_seeds, duration=0.2
    )
    assert list(table["seed"]) == seeds
    assert table["failure"].fillna("none").tolist() == ["none", "diverged", "none", "diverged"]
    assert list(table["success"]) == [True, False, True, False]
    # the trials around the diverged ones are exactly those of a sweep without the fault
    clean = screwsim.run_trials([0, 2], task="hold", duration=0.2)
    assert list(table["digest"][[0, 2]]) == list(clean["digest"])
