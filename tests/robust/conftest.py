"""Hypothesis profiles for the fuzz tests (tests/robust/test_fuzz_*.py).

- ``ci`` (default): a few dozen examples per property, derandomized (the same examples on
  every run, so CI is stable), no example database, no deadline.
- ``slow``: ``SCREWSIM_FUZZ_EXAMPLES`` examples per property (default 10 000; about 20
  properties, so >= 2e5 examples), random, run by ``python benchmarks/fuzz_slow.py``.

Choose with ``HYPOTHESIS_PROFILE=slow``.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from hypothesis import HealthCheck, settings

# the thread tests' independent oracles (exact overlap area, polygon moments) and the control
# tests' linear plant
for _helpers in ("thread", "control"):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / _helpers))

_QUIET = [HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much]
settings.register_profile(
    "ci",
    max_examples=40,
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=_QUIET,
    print_blob=True,
)
settings.register_profile(
    "slow",
    max_examples=int(os.environ.get("SCREWSIM_FUZZ_EXAMPLES", "10000")),
    derandomize=False,
    deadline=None,
    database=None,
    suppress_health_check=_QUIET,
    print_blob=True,
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
