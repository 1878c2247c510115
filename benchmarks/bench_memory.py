"""Memory of one process running many consecutive trials: does it stay flat?

    python benchmarks/bench_memory.py [--task hold] [--trials 1000] [--every 50] [--sensor]
                                      [--option duration=0.5 ...]

Runs ``screwsim.run_trial(seed=i, task=TASK)`` for i = 0 .. trials-1 in this process (a fresh
scene, simulation and runner each time, as a sweep worker does) and prints, every ``--every``
trials, the resident set size (VmRSS), the number of live Python objects (after a
``gc.collect()``) and the elapsed time. At the end: the least-squares slope of RSS against the
trial index over the trials after the first 10 % (warm-up: allocator pools, caches), in
KiB/trial, and the verdict "flat" when that slope projects to less than 4 MiB over the run.
``--sensor`` turns every sensor fault on (the encoder path has its own mjData). Printed, never
asserted.
"""

from __future__ import annotations

import argparse
import gc
import math
import resource
import time

import numpy as np
import screwsim
from screwsim import SensorConfig
from screwsim.trial import TASKS

FLAT_MIB = 4.0  # growth over the whole run still called flat


def rss_kib() -> float:
    """Resident set size now (KiB): VmRSS from /proc, else the peak from getrusage."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return float(line.split()[1])
    except OSError:
        pass
    return float(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)


def parse_option(text: str):
    key, _, value = text.partition("=")
    if not key or not _:
        raise argparse.ArgumentTypeError(f"--option must be KEY=VALUE, got {text!r}")
    for cast in (int, float):
        try:
            return key, cast(value)
        except ValueError:
            pass
    return key, value


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="hold", choices=sorted(TASKS))
    ap.add_argument("--trials", type=int, default=1000)
    ap.add_argument("--every", type=int, default=50)
    ap.add_argument("--sensor", action="store_true", help="every sensor fault on")
    ap.add_argument(
        "--option",
        type=parse_option,
        action="append",
        default=[],
        help="a task option KEY=VALUE (repeatable)",
    )
    args = ap.parse_args(argv)
    options = dict(args.option)
    sensor = (
        SensorConfig(
            force_noise=0.05,
            torque_noise=1e-3,
            force_bias=(0.0, 0.0, 0.1),
            force_drift=0.01,
            force_resolution=1 / 64,
            filter_cutoff=100.0,
            latency=0.005,
            dropout=0.05,
            joint_noise=1e-4,
            joint_velocity_noise=1e-3,
        )
        if args.sensor
        else None
    )

    print(
        f"task={args.task} trials={args.trials} sensor={'on' if sensor else 'off'} "
        f"options={options} screwsim {screwsim.__version__}"
    )
    print(f"{'trials':>7} {'RSS MiB':>9} {'objects':>9} {'seconds':>8} {'failures':>8}")
    gc.collect()
    marks = [(0, rss_kib())]
    print(f"{0:>7} {marks[0][1] / 1024:>9.1f} {len(gc.get_objects()):>9} {0.0:>8.1f} {0:>8}")
    t0 = time.perf_counter()
    failures = 0
    for i in range(args.trials):
        r = screwsim.run_trial(seed=i, task=args.task, sensor=sensor, **options)
        failures += not r.success
        del r
        if (i + 1) % args.every == 0 or i + 1 == args.trials:
            gc.collect()
            marks.append((i + 1, rss_kib()))
            print(
                f"{i + 1:>7} {marks[-1][1] / 1024:>9.1f} {len(gc.get_objects()):>9} "
                f"{time.perf_counter() - t0:>8.1f} {failures:>8}",
                flush=True,
            )

    n = np.array([m[0] for m in marks], dtype=float)
    kib = np.array([m[1] for m in marks])
    keep = n >= max(args.every, math.ceil(0.1 * args.trials))
    slope = float(np.polyfit(n[keep], kib[keep], 1)[0]) if keep.sum() >= 2 else float("nan")
    growth = slope * args.trials / 1024
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(
        f"RSS: start {kib[0] / 1024:.1f} MiB, after warm-up {kib[keep][0] / 1024:.1f} MiB, "
        f"end {kib[-1] / 1024:.1f} MiB, peak {peak:.1f} MiB"
    )
    print(
        f"slope after warm-up: {slope:+.2f} KiB/trial ({growth:+.2f} MiB per {args.trials} trials)"
        f" -> {'flat' if abs(growth) < FLAT_MIB else 'GROWING'} (threshold {FLAT_MIB} MiB)"
    )
    print(f"{args.trials} trials in {time.perf_counter() - t0:.1f} s, {failures} failed")


if __name__ == "__main__":
    main()
