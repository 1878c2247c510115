"""Determinism: same seed + config, bit-identical results across runs and worker counts, with
the sensor model off (the paper protocol) and on (every fault)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import screwsim
from determinism import assert_deterministic
from screwsim import SensorConfig
from screwsim.trial import signals_digest

ALL_FAULTS = SensorConfig(
    force_noise=0.05,
    torque_noise=1e-3,
    force_bias=(0.0, 0.0, 0.1),
    force_drift=0.01,
    drift_time_constant=2.0,
    force_resolution=1 / 64,
    filter_cutoff=100.0,
    latency=0.005,
    dropout=0.05,
    joint_noise=1e-4,
    joint_velocity_noise=1e-3,
)
SEEDS = [4, 0, 9]


@pytest.mark.parametrize("sensor", [None, ALL_FAULTS], ids=["perfect", "faulty"])
def test_hold_trials_are_bit_identical_across_runs_and_worker_counts(sensor):
    digests = assert_deterministic(SEEDS, task="hold", workers=(1, 2), sensor=sensor, duration=0.2)
    assert len(set(digests)) == len(SEEDS)  # and the seeds do differ


def test_the_sensor_model_changes_the_signals_and_its_seed_is_the_trial_seed():
    off = screwsim.run_trial(seed=4, duration=0.2)
    on = screwsim.run_trial(seed=4, duration=0.2, sensor=ALL_FAULTS)
    assert off.digest() != on.digest()
    # what the controller saw differs; the tool still holds its pose (within 20 um)
    np.testing.assert_allclose(on.signals["tip_position"], off.signals["tip_position"], atol=2e-5)
    assert not np.array_equal(on.signals["wrench"], off.signals["wrench"])


def test_the_digest_sees_every_bit_of_the_signals_and_ignores_the_wall_time():
    r = screwsim.run_trial(seed=1, duration=0.1)
    d = r.digest()
    assert dataclasses.replace(r, wall_time_s=r.wall_time_s + 1.0).digest() == d
    w = r.signals["wrench"].copy()
    w[3, 2] = np.nextafter(w[3, 2], np.inf)
    assert dataclasses.replace(r, signals={**r.signals, "wrench": w}).digest() != d
    assert dataclasses.replace(r, metrics={**r.metrics, "x": 0.0}).digest() != d
    assert dataclasses.replace(r, failure="jam").digest() != d
    # names, dtypes and shapes count, not only the bytes
    a = np.zeros(4)
    assert signals_digest({"a": a}) != signals_digest({"b": a})
    assert signals_digest({"a": a}) != signals_digest({"a": a.reshape(2, 2)})
    assert signals_digest({"a": a}) != signals_digest({"a": a.view(np.int64)})  # same bytes
    assert r.row()["digest"] == d and len(d) == 32


def test_a_whole_fastening_trial_is_bit_identical_across_runs_and_worker_counts():
    # mount, drive to seat, tighten: ~40 s simulated, hundreds of phases, the skills' own
    # decisions (search, realignment) all replayed exactly
    digests = assert_deterministic([2], task="fasten", workers=(1, 2))
    # and what was replayed is the whole job: the digest of a full, successful trial, with a
    # search on the way (the camera-grade estimate) and the run to seat
    r = screwsim.run_trial(seed=2, task="fasten")
    assert r.digest() == digests[0] and r.success
    names = {p.name for p in r.phases}
    assert {"slide", "rotation_1", "stroke", "tighten"} <= names and len(r.phases) > 50


def test_a_faulty_sensor_driving_trial_is_bit_identical_too():
    assert_deterministic([5], task="drive", workers=(1,), sensor=ALL_FAULTS)
