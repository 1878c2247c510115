"""Checking the determinism contract of a task (reusable by any task's tests):

    from determinism import assert_deterministic     # (from tests/robust; or robust.determinism)
    assert_deterministic([0, 1, 2], task="fasten", sensor=SensorConfig(force_noise=0.05))

Same seed and configs must give bit-identical results (``TrialResult.digest``: everything but
the wall time, every signal byte) when run again in the same process, and from
``run_trials`` with any number of worker processes.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
import screwsim


def assert_deterministic(
    seeds: Iterable[int], *, task: str = "hold", workers: Sequence[int] = (1, 2), **run_kwargs
) -> list[str]:
    """Run each seed twice with ``run_trial`` here, then all of them with ``run_trials`` for each
    worker count; assert that every run of a seed has the same signals and digest. Returns the
    digests, in the order of ``seeds``. ``run_kwargs`` go to both (protocol, scene, sensor and
    the task's options)."""
    seeds = list(seeds)
    digests = []
    for seed in seeds:
        first = screwsim.run_trial(seed=seed, task=task, **run_kwargs)
        again = screwsim.run_trial(seed=seed, task=task, **run_kwargs)
        assert first.signals.keys() == again.signals.keys()
        for name in first.signals:
            a, b = np.asarray(first.signals[name]), np.asarray(again.signals[name])
            assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes(), (
                f"seed {seed}: signal {name!r} differs between two runs in one process"
            )
        assert first.digest() == again.digest(), f"seed {seed}: digest differs between runs"
        digests.append(first.digest())
    for n in workers:
        table = screwsim.run_trials(seeds, task=task, workers=n, **run_kwargs)
        got = table["digest"].tolist()
        bad = [s for s, d, g in zip(seeds, digests, got) if d != g]
        assert not bad, f"seeds {bad}: run_trials(workers={n}) differs from run_trial"
    return digests
