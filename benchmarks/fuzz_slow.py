"""The slow fuzz profile: every property of tests/robust/test_fuzz_*.py with many examples.

    python benchmarks/fuzz_slow.py [--examples 10000] [-k EXPR]

Runs pytest with ``HYPOTHESIS_PROFILE=slow`` and ``SCREWSIM_FUZZ_EXAMPLES`` examples per
property (random, not derandomized: a new sample of the input space on every run), then prints
one line per property (passing / failing / invalid examples, seconds) and the totals. A
property whose input space is small (a few sampled values) stops early once it has tried them
all. Exit status: pytest's. A failure prints hypothesis's falsifying example and the
``@reproduce_failure`` blob to replay it.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STAT = re.compile(r"^(?P<test>\S+::\S+):\s*$")
COUNTS = re.compile(
    r"(?P<ok>\d+) passing examples?, (?P<bad>\d+) failing examples?, "
    r"(?P<invalid>\d+) invalid examples?"
)
PHASE = re.compile(r"during (?P<phase>\w+) phase \((?P<s>[\d.]+) seconds\)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--examples", type=int, default=10000, help="examples per property")
    ap.add_argument("-k", default=None, help="pytest -k expression (a subset of properties)")
    args = ap.parse_args(argv)

    env = dict(os.environ, HYPOTHESIS_PROFILE="slow", SCREWSIM_FUZZ_EXAMPLES=str(args.examples))
    cmd = [
        sys.executable,
        "-m",
        "pytest",
        *sorted(str(p) for p in (ROOT / "tests/robust").glob("test_fuzz_*.py")),
        "-q",
        "-p",
        "no:cacheprovider",
        "--hypothesis-show-statistics",
        # hypothesis formats failing examples with libcst where installed, whose old
        # versions import a deprecated mypy_extensions API (an error under filterwarnings)
        "-W",
        "ignore:mypy_extensions.TypedDict is deprecated:DeprecationWarning",
    ]
    if args.k:
        cmd += ["-k", args.k]
    print(
        f"$ HYPOTHESIS_PROFILE=slow SCREWSIM_FUZZ_EXAMPLES={args.examples} {' '.join(cmd[2:])}",
        flush=True,
    )
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    out = proc.stdout + proc.stderr

    rows, test = {}, None
    for line in out.splitlines():
        m = STAT.match(line)
        if m:
            test = m.group("test").split("::")[-1]
            rows[test] = [0, 0, 0, 0.0]
            continue
        if test is None:
            continue
        m = PHASE.search(line)
        if m:
            rows[test][3] += float(m.group("s"))
        m = COUNTS.search(line)
        if m:
            for i, k in enumerate(("ok", "bad", "invalid")):
                rows[test][i] += int(m.group(k))
    if proc.returncode != 0 or not rows:
        print(out)
    width = max((len(t) for t in rows), default=10)
    print(f"\n{'property':<{width}}  {'passing':>8} {'failing':>8} {'invalid':>8} {'seconds':>8}")
    for t, (ok, bad, inv, s) in rows.items():
        print(f"{t:<{width}}  {ok:>8} {bad:>8} {inv:>8} {s:>8.1f}")
    tot = [sum(r[i] for r in rows.values()) for i in range(3)]
    total = f"TOTAL ({len(rows)} properties)"
    print(f"{total:<{width}}  {tot[0]:>8} {tot[1]:>8} {tot[2]:>8} {wall:>8.1f}")
    summary = [line for line in out.splitlines() if re.search(r"\d+ (passed|failed)", line)]
    print(summary[-1] if summary else "(no pytest summary)")
    return proc.returncode


if __name__ == "__main__":
    sys.exit(main())
