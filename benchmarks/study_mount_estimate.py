"""Study: mounting from a camera-grade estimate, on held-out seeds (the estimate issue's
targets). Writes benchmarks/results/mount_estimate.json and .md (regenerated, not appended).

    python benchmarks/study_mount_estimate.py                 # 200 trials a protocol, ~10 min
    python benchmarks/study_mount_estimate.py --trials 40 --protocols default,circle7

For each protocol it runs task "mount" on seeds first_seed .. first_seed + trials - 1
(default 100000: held-out seeds, which no tuning has looked at) and reports, scored against
the simulator's truth: the share inserted (with its Wilson 95 % interval) against the target,
every failure's label, the median mounting time, how often the search ran (>= 1 pass), the
passes and touch probes per trial, the sliding normal force's share of time in 1 +- 0.03 N
(pooled), and the head-centre error of the estimate and after localization.

Protocols (ProtocolConfig; the sensors perfect unless said):
    default   6 mm disc in the head plane + +-1 mm in height  (inserted >= 98 %)
    circle7   exactly 7 mm off in the plane + +-1 mm           (>= 95 %)
    disc12    12 mm disc (often off the head) + +-1 mm         (>= 90 %)
    disc20    20 mm disc + +-1 mm                              (>= 80 %, every failure labelled)
    faults    default + F/T noise 0.05 N, bias 0.1 N, latency 5 ms  (>= 95 %)
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

import screwsim
from screwsim.robustness import wilson

from _args import nonnegative_int, positive_int

PROTOCOLS = {
    "default": (dict(), None, 0.98, "6 mm disc + +-1 mm (default)"),
    "circle7": (dict(estimate_error=7e-3, estimate_error_shape="circle"), None, 0.95,
                "exactly 7 mm off + +-1 mm"),
    "disc12": (dict(estimate_error=12e-3), None, 0.90, "12 mm disc + +-1 mm"),
    "disc20": (dict(estimate_error=20e-3), None, 0.80, "20 mm disc + +-1 mm"),
    "faults": (dict(), dict(force_noise=0.05, force_bias=0.1, latency=0.005), 0.95,
               "default + F/T noise 0.05 N, bias 0.1 N, latency 5 ms"),
}
RESULTS = Path(__file__).resolve().parent / "results"


def summarize(name: str, table, target: float, label: str, wall: float) -> dict:
    n = len(table)
    ins = int(table["inserted"].astype(bool).sum())
    lo, hi = wilson(ins, n)
    slid = table["sliding_time_s"] > 0
    w = table.loc[slid, "sliding_time_s"]
    band = float((w * table.loc[slid, "normal_force_in_band_frac"]).sum() / w.sum()) \
        if slid.any() else math.nan
    fails = table["failure"].dropna().value_counts().to_dict()
    unlabelled = int(((~table["success"].astype(bool)) & table["failure"].isna()).sum())
    return {
        "protocol": name, "label": label, "trials": n,
        "seeds": [int(table["seed"].min()), int(table["seed"].max())],
        "inserted": ins, "inserted_rate": ins / n, "inserted_ci95": [lo, hi],
        "target_rate": target, "target_met": ins / n >= target,
        "failures": {str(k): int(v) for k, v in fails.items()}, "unlabelled_failures": unlabelled,
        "drive_found": int(table["drive_found"].astype(bool).sum()),
        "mount_time_median_s": float(table["mount_time_s"].median()),
        "mount_time_max_s": float(table["mount_time_s"].max()),
        "searched_share": float((table["search_passes"] >= 1).mean()),
        "passes_median": float(table["search_passes"].median()),
        "passes_max": int(table["search_passes"].max()),
        "probes_trials": int((table["head_probes"] > 0).sum()),
        "probes_max": int(table["head_probes"].max()),
        "sliding_in_band_share": band,
        "sliding_time_s": float(w.sum()),
        "centre_error_estimate_median_mm": float(table["centre_error_estimate_mm"].median()),
        "centre_error_localized_median_mm": float(table["centre_error_localized_mm"].median()),
        "centre_error_localized_p90_mm": float(table["centre_error_localized_mm"].quantile(0.9)),
        "wall_s": wall,
    }


def markdown(rows: list[dict], header: str) -> str:
    out = [header, "",
           "| protocol | inserted | 95 % CI | target | failures | median mount | search ran | "
           "passes (med/max) | probes (trials/max) | sliding in 1 +- 0.03 N | centre error: "
           "estimate -> localized (median) |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        fails = ", ".join(f"{k} {v}" for k, v in r["failures"].items()) or "-"
        lo, hi = r["inserted_ci95"]
        out.append(
            f"| {r['label']} | {r['inserted']}/{r['trials']} ({r['inserted_rate'] * 100:.1f} %) | "
            f"{lo * 100:.1f}-{hi * 100:.1f} % | >= {r['target_rate'] * 100:.0f} % "
            f"({'met' if r['target_met'] else 'not met'}) | {fails} | "
            f"{r['mount_time_median_s']:.1f} s | {r['searched_share'] * 100:.0f} % | "
            f"{r['passes_median']:.0f}/{r['passes_max']} | {r['probes_trials']}/{r['probes_max']} | "
            f"{r['sliding_in_band_share'] * 100:.1f} % of {r['sliding_time_s']:.0f} s | "
            f"{r['centre_error_estimate_median_mm']:.2f} -> "
            f"{r['centre_error_localized_median_mm']:.2f} mm |")
    return "\n".join(out) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--trials", type=positive_int, default=200)
    ap.add_argument("--first-seed", type=nonnegative_int, default=100000)
    ap.add_argument("--workers", type=positive_int, default=2)
    ap.add_argument("--protocols", default=",".join(PROTOCOLS),
                    help=f"comma-separated, of {', '.join(PROTOCOLS)}")
    ap.add_argument("--no-write", action="store_true",
                    help="print only (a development run: do not touch benchmarks/results)")
    a = ap.parse_args()
    names = [x.strip() for x in a.protocols.split(",") if x.strip()]
    bad = [x for x in names if x not in PROTOCOLS]
    if bad:
        ap.error(f"--protocols: unknown {bad[0]!r}; valid: {', '.join(PROTOCOLS)}")
    seeds = range(a.first_seed, a.first_seed + a.trials)
    header = (f"screwsim {screwsim.__version__}: task mount, seeds {seeds.start}-{seeds.stop - 1}"
              f", {a.workers} worker(s); inserted scored against the simulator's truth")
    print(header, flush=True)
    rows = []
    for name in names:
        proto_kw, sensor_kw, target, label = PROTOCOLS[name]
        sensor = screwsim.SensorConfig(**sensor_kw) if sensor_kw else None
        t0 = time.perf_counter()
        table = screwsim.run_trials(seeds, task="mount", workers=a.workers,
                                    protocol=screwsim.ProtocolConfig(**proto_kw), sensor=sensor,
                                    progress=False)
        rows.append(summarize(name, table, target, label, time.perf_counter() - t0))
        r = rows[-1]
        print(f"  {label}: inserted {r['inserted']}/{r['trials']}, median mount "
              f"{r['mount_time_median_s']:.1f} s, failures {r['failures'] or '-'} "
              f"({r['wall_s']:.0f} s wall)", flush=True)
    text = markdown(rows, header)
    print(text)
    if not a.no_write:
        RESULTS.mkdir(exist_ok=True)
        (RESULTS / "mount_estimate.json").write_text(json.dumps(
            {"header": header, "protocols": rows}, indent=1, default=float) + "\n")
        (RESULTS / "mount_estimate.md").write_text(text)
        print(f"wrote {RESULTS / 'mount_estimate.json'} and mount_estimate.md")


if __name__ == "__main__":
    main()
