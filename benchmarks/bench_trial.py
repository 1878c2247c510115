"""Speed of whole trials: the `screwsim bench` table, and the throughput of a sweep.

    python benchmarks/bench_trial.py [--quick] [--trials 20] [--workers 1 2]

1. The `screwsim bench` table (screwsim.cli.bench): real-time factor of a whole trial on one
   core, thread wrench, control tick and runner overhead, each beside a bare mj_step of the
   same scene measured in the same run. The whole trial is the 'fasten' task when it exists,
   else the 'hold' task, labelled as a stand-in.
2. Sweep throughput: the same trials through screwsim.sweep.run_sweep on 1, 2, ... local
   processes (spawned workers, Parquet appends included): trials per wall second and the
   speed-up over one process.

Printed, never asserted.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from screwsim.cli import bench, bench_report
from screwsim.config import TrialConfig
from screwsim.sweep import SweepSpec, load_results, run_sweep
from screwsim.trial import TASKS


def throughput(trials: int, workers: list[int]) -> None:
    task = "fasten" if "fasten" in TASKS else "hold"
    base = TrialConfig().with_changes({"task": task, **({} if task == "fasten" else
                                                        {"options.duration": 2.0})})
    print(f"\nsweep throughput: {trials} '{task}' trials"
          + (" (2 s held pose: a stand-in until 'fasten' exists)" if task == "hold" else ""))
    first = None
    for n in workers:
        with tempfile.TemporaryDirectory() as tmp:
            spec = SweepSpec(base=base, seeds=tuple(range(trials)), out=Path(tmp) / "d",
                             workers=n)
            t = time.perf_counter()
            report = run_sweep(spec, progress=False)
            wall = time.perf_counter() - t
            df = load_results(spec.out)
        rate = report.ran / wall
        first = first or rate
        sim = df["sim_time_s"].sum()
        print(f"  {n} process(es): {wall:6.2f} s wall, {rate:6.2f} trials/s, "
              f"{sim / wall:6.1f} simulated s per wall s, x{rate / first:.2f} vs 1 process")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    ap.add_argument("--trials", type=int, default=20, help="trials in the throughput run")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2],
                    help="process counts to time")
    a = ap.parse_args(argv)
    print(bench_report(bench(quick=a.quick)))
    throughput(a.trials, a.workers)


if __name__ == "__main__":
    main()
