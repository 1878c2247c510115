"""Trials: seeded randomization (paper IV-B protocol), determinism, the parallel table."""

from __future__ import annotations

import numpy as np
import pytest

import screwsim
from screwsim.scene import thread_placement
from screwsim.trial import ProtocolConfig, draw_setup


def test_protocol_draws_the_head_in_the_cube_and_a_camera_grade_estimate():
    proto = ProtocolConfig()
    heads, errs, angles, gaps = [], [], [], []
    for seed in range(300):
        s = draw_setup(seed, proto, screwsim.SceneConfig())
        heads.append(s.scene.head_position)
        errs.append(s.head_estimate - np.array(s.scene.head_position))
        angles.append(s.scene.drive_angle)
        gaps.append(thread_placement(s.scene)[1])
    heads, errs, angles, gaps = map(np.array, (heads, errs, angles, gaps))
    assert np.all(np.abs(heads - [0.3, 0.0, 0.4]) <= 0.025)
    assert np.all(np.abs(heads - [0.3, 0.0, 0.4]).max(axis=0) > 0.02)  # it fills the cube
    # in-plane error uniform in the 6 mm disc, height error uniform in +-1 mm (SPEC)
    r = np.hypot(errs[:, 0], errs[:, 1])
    assert r.max() <= 6e-3 and r.max() > 5.8e-3
    assert np.mean(r < 3e-3) == pytest.approx(0.25, abs=0.07)   # uniform over the area
    assert np.abs(errs[:, 2]).max() <= 1e-3 and np.abs(errs[:, 2]).max() > 0.95e-3
    assert np.mean(errs[:, 2] > 0) == pytest.approx(0.5, abs=0.08)
    assert 0.0 <= min(angles) and max(angles) < 2 * np.pi
    # the hole's thread phase is drawn too, so the premount gap (and the substrate's height)
    # spreads over a pitch whatever the slot's angle, and says nothing about it
    pitch = screwsim.ScrewSpec().pitch
    assert np.ptp(gaps) > 0.9 * pitch and np.all(np.abs(gaps - 3.0e-3) <= pitch / 2 + 1e-12)
    assert abs(np.corrcoef(np.cos(angles), gaps)[0, 1]) < 0.15
    assert abs(np.corrcoef(np.sin(angles), gaps)[0, 1]) < 0.15


def test_the_knowledge_comes_from_the_estimate_and_the_drawing_only():
    s = draw_setup(11, ProtocolConfig(), screwsim.SceneConfig())
    kn = s.knowledge()
    np.testing.assert_array_equal(kn.head_estimate, s.head_estimate)
    sc = s.scene.screw
    # the substrate from the estimate and the drawing (head height, nominal 3 mm gap): off the
    # truth by the height error plus the gap's spread, within the bound the robot is told
    np.testing.assert_allclose(kn.substrate, s.head_estimate - [0, 0, sc.head_height + 3e-3])
    true_substrate = s.scene.head_position[2] - sc.head_height - thread_placement(s.scene)[1]
    assert abs(kn.substrate[2] - true_substrate) <= kn.substrate_error
    assert kn.error_bound == 6e-3 and kn.height_error == 1e-3
    # the same estimate with other truth (slot, hole phase, head elsewhere): the same knowledge
    other = type(s)(seed=s.seed, scene=s.scene.replace(drive_angle=1.0, hole_phase=2.0,
                                                        head_position=(0.31, 0.01, 0.41)),
                    head_estimate=s.head_estimate, error_bound=s.error_bound,
                    height_error=s.height_error)
    ko = other.knowledge()
    for f in ("head_estimate", "axis", "substrate"):
        np.testing.assert_array_equal(getattr(kn, f), getattr(ko, f))


def test_same_seed_same_trial_and_different_seeds_differ():
    a = screwsim.run_trial(seed=7, task="hold")
    b = screwsim.run_trial(seed=7, task="hold")
    c = screwsim.run_trial(seed=8, task="hold")
    for k in a.signals:
        np.testing.assert_array_equal(a.signals[k], b.signals[k])
    assert not np.array_equal(a.signals["tip_position"], c.signals["tip_position"])
    assert a.success and a.failure is None and a.metrics["tip_drift_m"] < 1e-4


def test_run_trials_gives_one_row_per_seed_whatever_the_workers():
    one = screwsim.run_trials([3, 1, 2], task="hold", workers=1)
    two = screwsim.run_trials([3, 1, 2], task="hold", workers=2)
    assert list(one["seed"]) == [3, 1, 2]
    assert one.drop(columns="wall_time_s").equals(two.drop(columns="wall_time_s"))


def test_bad_trial_arguments():
    with pytest.raises(ValueError, match=r"task must be one of \["):
        screwsim.run_trial(seed=0, task="dance")
    with pytest.raises(ValueError, match=r"seed must be an integer in \[0, inf\], got -1"):
        screwsim.run_trial(seed=-1)
    with pytest.raises(TypeError, match="seed must be an integer, got float"):
        screwsim.run_trial(seed=1.5)
    with pytest.raises(ValueError, match=r"estimate_error must be a finite number in \[0.0, 0.02\]"):
        ProtocolConfig(estimate_error=-1.0)
    with pytest.raises(ValueError, match=r"estimate_error must be a finite number in \[0.0, 0.02\]"):
        ProtocolConfig(estimate_error=0.021)
    with pytest.raises(ValueError, match=r"estimate_error_z must be a finite number in \[0.0, 0.005\]"):
        ProtocolConfig(estimate_error_z=0.006)
    with pytest.raises(ValueError, match="estimate_error_shape must be 'disc' or 'circle'"):
        ProtocolConfig(estimate_error_shape="ring")


def test_insertion_is_scored_from_the_simulator_against_the_slot():
    """The scoring (truth only, after the trial): a tool posed with its blade on the slot's
    floor, along the slot, is inserted; lifted 2 mm, turned 20 deg, or shifted 0.6 mm across
    the slot (its edge then inside a wall) it is not."""
    import math

    import mujoco

    from screwsim.kinematics import solve_ik, tool_down
    from screwsim.trial import _score_insertion

    cfg = screwsim.SceneConfig(drive_angle=0.6, hole_phase=1.1)
    scene = screwsim.build_scene(cfg)
    m, d = scene.model, scene.data
    sc = cfg.screw
    floor = np.array(cfg.head_position) - [0.0, 0.0, sc.slot_depth - 0.05e-3]
    across = np.array([-math.sin(cfg.drive_angle), math.cos(cfg.drive_angle), 0.0])

    def score(p, yaw):
        d.qpos[:7] = solve_ik(m, p, tool_down(yaw=yaw + math.pi, tilt=0.0))
        mujoco.mj_forward(m, d)
        return _score_insertion(cfg, m, d)

    ok = score(floor, cfg.drive_angle)
    assert ok["inserted"] and ok["tip_depth_mm"] == pytest.approx(2.45, abs=0.01)
    assert ok["blade_yaw_error_deg"] < 0.01 and abs(ok["tip_lateral_mm"]) < 0.01
    assert not score(floor + [0, 0, 2e-3], cfg.drive_angle)["inserted"]          # above
    assert not score(floor, cfg.drive_angle + math.radians(20))["inserted"]      # turned
    assert not score(floor + 0.6e-3 * across, cfg.drive_angle)["inserted"]       # in a wall
    assert score(floor + 0.15e-3 * across, cfg.drive_angle)["inserted"]          # clearance
