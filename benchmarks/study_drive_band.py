"""Study: the steady-torquing axial band of the driving protocol over more seeds than the
paper's 20 (prints, never asserts; docs/CONTROL.md, "Steady torquing, measured").

    python benchmarks/study_drive_band.py                  # seeds 0-79, two variants, ~2 min
    python benchmarks/study_drive_band.py --trials 20 --stroke-kv 100,150,250

For the default DriveParams and for each stroke damping in ``--stroke-kv`` (the axial servo's
kv during strokes, ``DriveParams.stroke_force_gains``) this runs task "drive" on seeds
0..trials-1 and prints how many trials keep the steady-torquing axial force inside
5 +- 0.02 N, which trials do not (seed, band), the failures and the iteration time.
Every change to the skill moves every trial's path, so a count over 20 seeds moves by one or
two with any change; over 80 the differences mean more.
"""

from __future__ import annotations

import argparse

import screwsim
import screwsim.control as C
from screwsim.skills.drive import DriveParams
from screwsim.trial import inside_axial_band

from _args import numbers, positive_int


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--trials", type=positive_int, default=80)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--stroke-kv", type=numbers(float), default="100,150",
                    help="strokes' axial damping values (1/s), comma-separated (100: default)")
    a = ap.parse_args()
    kvs = a.stroke_kv
    base = DriveParams().stroke_force_gains
    print(f"screwsim {screwsim.__version__}; task drive, seeds 0-{a.trials - 1}; strokes' "
          f"axial servo ki {base.ki:g}, default kv {base.kv:g}")
    for kv in kvs:
        params = DriveParams(stroke_force_gains=C.ForceGains(ki=base.ki, kv=kv))
        d = screwsim.run_trials(range(a.trials), task="drive", workers=a.workers, params=params)
        ok = inside_axial_band(d)
        fails = d["failure"].dropna().value_counts().to_dict()
        print(f"\nstroke kv {kv:g}: {int(ok.sum())}/{len(d)} inside 5 +- 0.02 N "
              f"(seeds 0-19: {int(ok[d.seed < 20].sum())}/{int((d.seed < 20).sum())}); "
              f"success {int(d.success.sum())}/{len(d)} {fails or ''}; iteration median "
              f"{d['mean_iteration_time_s'].median():.2f} s, mean "
              f"{d['mean_iteration_time_s'].mean():.2f} s")
        out = d.loc[~ok, ["seed", "axial_force_cruise_min_n", "axial_force_cruise_max_n"]]
        for s, x, y in out.itertuples(index=False):
            print(f"  outside: seed {s:3d}  [{x:.4f}, {y:.4f}] N")


if __name__ == "__main__":
    main()
