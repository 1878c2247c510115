"""Study: the engaging turn's axial damping against the steady-torquing axial band (prints,
never asserts; docs/CONTROL.md, "The start of a stroke after a return").

    python benchmarks/study_engage.py                    # kv 100..300, 20 seeds, ~7 min
    python benchmarks/study_engage.py --kv 100,250 --trials 6

After a return the blade lands on the slot floor bouncing, and the engaging turn (until the
torque is felt, ~0.09 s) hands the bounce to the stroke. For each kv of
``DriveParams.engage_force_gains`` this runs the paper protocol's drive and fasten trials
and prints how many drive trials keep the steady-torquing axial force inside 5 +- 0.02 N
(``axial_force_cruise_min_n`` / ``_max_n``), and both tasks' success.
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
    ap.add_argument("--kv", type=numbers(float), default="100,150,200,250,300",
                    help="engaging turn's axial damping values (1/s), comma-separated")
    ap.add_argument("--trials", type=positive_int, default=20)
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    kvs = a.kv
    default = DriveParams().engage_force_gains
    print(f"screwsim {screwsim.__version__}; engaging turn ki {default.ki:g}, default kv "
          f"{default.kv:g}; {a.trials} seeds per task")
    print(f"{'kv':>6s} {'inside +-0.02 N':>16s} {'axial median band':>19s} {'worst':>17s} "
          f"{'drive ok':>9s} {'fasten ok':>10s} {'iteration s':>12s}")
    for kv in kvs:
        params = DriveParams(engage_force_gains=C.ForceGains(ki=default.ki, kv=kv))
        d = screwsim.run_trials(range(a.trials), task="drive", workers=a.workers, params=params)
        f = screwsim.run_trials(range(a.trials), task="fasten", workers=a.workers,
                                drive_params=params)
        lo, hi = d["axial_force_cruise_min_n"], d["axial_force_cruise_max_n"]
        inside = int(inside_axial_band(d).sum())
        print(f"{kv:6g} {inside:10d}/{len(d):<5d} "
              f"{f'[{lo.median():.3f}, {hi.median():.3f}]':>19s} "
              f"{f'[{lo.min():.3f}, {hi.max():.3f}]':>17s} "
              f"{int(d.success.sum()):5d}/{len(d):<3d} {int(f.success.sum()):6d}/{len(f):<3d} "
              f"{d['mean_iteration_time_s'].median():12.2f}")


if __name__ == "__main__":
    main()
