"""Trials: seeded randomization (paper IV-B protocol), determinism, the parallel table."""

from __future__ import annotations

import numpy as np
import pytest

import screwsim
from screwsim.trial import ProtocolConfig, draw_setup


def test_protocol_draws_the_head_in_the_cube_and_the_estimate_in_the_disc():
    proto = ProtocolConfig()
    heads, errs, angles = [], [], []
    for seed in range(300):
        s = draw_setup(seed, proto, screwsim.SceneConfig())
        heads.append(s.scene.head_position)
        errs.append(s.head_estimate - np.array(s.scene.head_position))
        angles.append(s.scene.drive_angle)
    heads, errs = np.array(heads), np.array(errs)
    assert np.all(np.abs(heads - [0.3, 0.0, 0.4]) <= 0.025)
    assert np.all(np.abs(heads - [0.3, 0.0, 0.4]).max(axis=0) > 0.02)  # it fills the cube
    assert np.all(errs[:, 2] == 0.0) and np.all(np.hypot(errs[:, 0], errs[:, 1]) <= 1e-3)
    assert np.hypot(errs[:, 0], errs[:, 1]).max() > 0.9e-3
    assert 0.0 <= min(angles) and max(angles) < 2 * np.pi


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
    with pytest.raises(ValueError, match=r"estimate_error must be a finite number in \[0.0, 0.01\]"):
        ProtocolConfig(estimate_error=-1.0)
