"""The sensor model on its own (no MuJoCo): each stage against its analytic statistics or
response, determinism, independence of the random streams, and the exact error messages."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from screwsim import SensorConfig, _core

DT = 1e-3
W0 = np.array([0.3, -1.2, 2.9, 0.01, -0.02, 0.005])  # a typical raw reading (tool weight)


def model(seed=1, **config):
    return _core.SensorModel(config, DT, seed)


def constant(n, w=W0):
    return np.tile(w, (n, 1))


def test_no_configuration_is_the_identity_bit_for_bit():
    rng = np.random.default_rng(0)
    w = rng.normal(size=(1000, 6)) * 10.0
    w[0, 2] = -0.0
    for m in (model(), model(**SensorConfig().to_core())):
        assert not m.ft_active and not m.encoder_active
        out = m.sample_batch(w)
        assert out.tobytes() == w.tobytes()
        dq, dqd = m.sample_joints(10)
        assert not dq.any() and not dqd.any()


def test_white_noise_has_the_configured_sigma_per_axis_zero_mean_and_no_correlation():
    sigma = np.array([0.01, 0.03, 0.05, 1e-4, 2e-4, 5e-4])
    n = 200_000
    e = model(noise_std=sigma).sample_batch(constant(n)) - W0
    se = sigma / math.sqrt(n)
    assert np.all(np.abs(e.mean(axis=0)) < 5 * se)
    np.testing.assert_allclose(e.std(axis=0), sigma, rtol=0.01)  # sd of the estimate: 0.16 %
    z = e / sigma
    # Gaussian: 68.27 % within one sigma, 95.45 % within two
    assert abs(np.mean(np.abs(z) < 1) - 0.6827) < 0.004
    assert abs(np.mean(np.abs(z) < 2) - 0.9545) < 0.002
    for i in range(6):
        assert abs(np.corrcoef(z[:-1, i], z[1:, i])[0, 1]) < 0.01  # white
    c = np.corrcoef(z.T)
    assert np.abs(c - np.eye(6)).max() < 0.01  # axes independent


def test_bias_is_a_constant_offset_of_the_reading():
    b = np.array([0.1, -0.3, 0.2, 0.001, 0.0, -0.002])
    w = np.random.default_rng(1).normal(size=(500, 6))
    out = model(bias=b).sample_batch(w)
    assert out.tobytes() == (w + b).tobytes()


def test_quantization_rounds_each_axis_to_its_resolution():
    r = np.array([1 / 16, 1 / 16, 1 / 8, 1 / 752, 1 / 752, 0.0])  # Mini45-like; tz unquantized
    w = np.random.default_rng(2).uniform(-5, 5, size=(20_000, 6))
    out = model(resolution=r).sample_batch(w)
    steps = out[:, :5] / r[:5]  # whole steps (1/752 is not a binary fraction: 1e-9)
    np.testing.assert_allclose(steps, np.round(steps), rtol=0, atol=1e-9)
    assert np.all(np.abs(out[:, :5] - w[:, :5]) <= r[:5] / 2 + 1e-15)
    np.testing.assert_array_equal(out, np.where(r > 0, r * np.round(w / np.where(r > 0, r, 1)), w))
    # every level is hit: the error is uniform over a step, sd r / sqrt(12)
    np.testing.assert_allclose((out - w)[:, :5].std(axis=0), r[:5] / math.sqrt(12), rtol=0.03)


@pytest.mark.parametrize("fc", [5.0, 30.0, 200.0])
def test_sensor_filter_step_response_is_the_analytic_first_order_response(fc):
    k0, n = 50, 400
    w = np.zeros((n, 6))
    w[k0:] = W0
    out = model(cutoff_hz=fc).sample_batch(w)
    t = (np.arange(n - k0) + 1) * DT  # the sample at the step already moves by alpha
    expected = 1.0 - np.exp(-2 * math.pi * fc * t)
    np.testing.assert_allclose(out[k0:] / W0, np.tile(expected[:, None], 6), rtol=0, atol=1e-12)
    assert not out[:k0].any()


def test_filter_starts_at_the_first_sample():
    out = model(cutoff_hz=10.0).sample_batch(constant(100))
    np.testing.assert_array_equal(out, constant(100))


def test_noise_is_added_after_the_filter_so_sigma_is_that_of_the_output():
    sigma = 0.05
    e = model(cutoff_hz=5.0, noise_std=[sigma] * 6).sample_batch(constant(100_000)) - W0
    np.testing.assert_allclose(e.std(axis=0), sigma, rtol=0.015)


@pytest.mark.parametrize("ticks", [1, 2, 5, 10, 37])
def test_latency_delays_every_sample_by_exactly_the_configured_ticks(ticks):
    w = np.random.default_rng(ticks).normal(size=(300, 6))
    m = model(latency=ticks * DT)
    assert m.latency_ticks == ticks
    out = m.sample_batch(w)
    assert out[ticks:].tobytes() == w[:-ticks].tobytes()
    # before the ring has filled, the first sample is held (the sensor was on before)
    assert np.all(out[:ticks] == w[0])


def test_dropped_samples_hold_the_last_value_with_the_configured_probability():
    p, n = 0.2, 100_000
    w = np.zeros((n, 6))
    w[:, 0] = np.arange(n)  # every true sample differs
    out = model(dropout=p).sample_batch(w)
    held = out[1:, 0] == out[:-1, 0]
    assert abs(held.mean() - p) < 4 * math.sqrt(p * (1 - p) / n)
    delivered = ~held
    np.testing.assert_array_equal(out[1:][delivered, 0], w[1:][delivered, 0])  # fresh, not late
    assert out[0, 0] == 0.0  # the first sample always arrives
    # runs of drops are geometric: P(two in a row) = p^2
    both = held[1:] & held[:-1]
    assert abs(both.mean() - p * p) < 4 * math.sqrt(p * p * (1 - p * p) / n)


def test_random_walk_drift_grows_as_q_sqrt_t():
    q = np.array([0.02, 0.02, 0.05, 1e-3, 1e-3, 1e-3])  # N/sqrt(s)
    n = 200_000
    m = model(seed=3, drift_density=q)
    d = m.sample_batch(np.zeros((n, 6)))
    np.testing.assert_array_equal(d[-1], m.drift)
    steps = np.diff(np.vstack([np.zeros(6), d]), axis=0)
    np.testing.assert_allclose(steps.std(axis=0), q * math.sqrt(DT), rtol=0.01)
    assert np.all(np.abs(steps.mean(axis=0)) < 5 * q * math.sqrt(DT / n))
    # across 400 trials (seeds), the drift after 1 s has sd q sqrt(1 s)
    ends = np.array(
        [model(seed=s, drift_density=q).sample_batch(np.zeros((1000, 6)))[-1] for s in range(400)]
    )
    np.testing.assert_allclose(ends.std(axis=0), q, rtol=0.12)  # sd of the estimate: 3.5 %


def test_ornstein_uhlenbeck_drift_is_stationary_with_sd_q_sqrt_tau_over_2():
    q, tau, n = 0.02, 0.05, 400_000
    d = model(drift_density=[q] * 6, drift_time_constant=tau).sample_batch(np.zeros((n, 6)))
    sd = q * math.sqrt(tau / 2)
    # n dt / tau = 8000 correlation times: sd of the estimate ~ 1 / sqrt(8000) = 1.1 %
    np.testing.assert_allclose(d[n // 10 :].std(axis=0), sd, rtol=0.05)
    a = math.exp(-DT / tau)
    for i in range(6):
        assert np.corrcoef(d[:-1, i], d[1:, i])[0, 1] == pytest.approx(a, abs=2e-3)


def test_encoder_noise_has_the_configured_sigmas_and_q_and_qd_are_independent():
    sq = np.array([1e-4, 2e-4, 1e-4, 5e-5, 1e-4, 1e-4, 3e-4])
    sqd = 1e-3
    dq, dqd = model(q_noise_std=sq, qd_noise_std=[sqd] * 7).sample_joints(100_000)
    np.testing.assert_allclose(dq.std(axis=0), sq, rtol=0.015)
    np.testing.assert_allclose(dqd.std(axis=0), sqd, rtol=0.015)
    c = np.corrcoef(np.hstack([dq / sq, dqd / sqd]).T)
    assert np.abs(c - np.eye(14)).max() < 0.015


def test_same_seed_same_samples_other_seed_other_samples_and_restart_replays():
    cfg = {
        "noise_std": [0.05] * 6,
        "drift_density": [0.01] * 6,
        "dropout": 0.1,
        "latency": 0.003,
        "cutoff_hz": 50.0,
        "resolution": [1e-3] * 6,
    }
    w = np.random.default_rng(5).normal(size=(2000, 6))
    a = model(seed=11, **cfg).sample_batch(w)
    b_model = model(seed=11, **cfg)
    b = b_model.sample_batch(w)
    assert a.tobytes() == b.tobytes()
    assert not np.array_equal(a, model(seed=12, **cfg).sample_batch(w))
    b_model.restart()
    assert b_model.sample_batch(w).tobytes() == a.tobytes()
    assert model(seed=2**64 - 1, **cfg).sample(W0).shape == (6,)


def test_each_random_component_has_its_own_stream():
    """Switching one fault on does not change another's draws (common random numbers)."""
    w = constant(5000)
    noise_only = model(noise_std=[0.05] * 6).sample_batch(w)
    with_drop = model(noise_std=[0.05] * 6, dropout=0.3).sample_batch(w)
    fresh = with_drop[1:] != with_drop[:-1]  # delivered samples
    np.testing.assert_array_equal(with_drop[1:][fresh], noise_only[1:][fresh])
    a = model(noise_std=[0.05] * 6, q_noise_std=[1e-4] * 7)
    assert a.sample_batch(w).tobytes() == noise_only.tobytes()
    # the noise scales: sigma 0.1 gives twice the error of sigma 0.05, sample by sample
    doubled = model(noise_std=[0.1] * 6).sample_batch(w)
    np.testing.assert_allclose(doubled - W0, 2 * (noise_only - W0), rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize(
    "config, message",
    [
        (
            {"noise_std": [0.1, 0.1, -0.1, 0, 0, 0]},
            "noise_std[2] must be finite and >= 0, got -0.1",
        ),
        ({"bias": [0, 0, 0, math.inf, 0, 0]}, "bias must be finite"),
        ({"bias": [0, 0, 0]}, "bias must have shape (6,), got (3,)"),
        (
            {"resolution": [0, 0, 0, 0, 0, -1e-3]},
            "resolution[5] must be finite and >= 0, got -0.001",
        ),
        (
            {"drift_time_constant": 0.0},
            "drift_time_constant must be > 0 (inf: a random walk), got 0",
        ),
        (
            {"drift_time_constant": math.nan},
            "drift_time_constant must be > 0 (inf: a random walk), got nan",
        ),
        ({"cutoff_hz": -1.0}, "cutoff_hz must be finite and >= 0, got -1"),
        ({"latency": 0.0025}, "latency (0.0025 s) must be a whole number of samples of 0.001 s"),
        ({"latency": 2.0}, "latency must be <= 1 s, got 2"),
        ({"latency": -0.001}, "latency must be finite and >= 0, got -0.001"),
        ({"dropout": 1.0}, "dropout must be a probability in [0, 1), got 1"),
        ({"q_noise_std": [1e-4] * 6}, "q_noise_std must have shape (7,), got (6,)"),
        ({"qd_noise_std": [0, 0, 0, 0, 0, 0, math.nan]}, "qd_noise_std must be finite"),
        (
            {"sigma": 0.1},
            (
                "unknown sensor parameter 'sigma'; known: 'noise_std', 'bias', "
                "'drift_density', 'drift_time_constant', 'resolution', 'cutoff_hz', "
                "'latency', 'dropout', 'q_noise_std', 'qd_noise_std'"
            ),
        ),
    ],
)
def test_native_model_rejects_bad_parameters_with_exact_messages(config, message):
    with pytest.raises(ValueError, match="^" + re.escape(message) + "$"):
        _core.SensorModel(config, DT, 0)


def test_native_model_rejects_bad_seeds_and_batches():
    with pytest.raises(
        ValueError, match=re.escape("seed must be an integer in [0, 2**64 - 1], got -1")
    ):
        _core.SensorModel({}, DT, -1)
    with pytest.raises(TypeError, match="seed must be an integer"):
        _core.SensorModel({}, DT, 1.5)
    with pytest.raises(ValueError, match=re.escape("sample_period must be finite and > 0, got 0")):
        _core.SensorModel({}, 0.0, 0)
    m = model()
    with pytest.raises(ValueError, match=re.escape("wrenches must have shape (n, 6), got (3, 5)")):
        m.sample_batch(np.zeros((3, 5)))
    with pytest.raises(ValueError, match="wrenches must be finite"):
        m.sample_batch(np.full((2, 6), math.nan))
