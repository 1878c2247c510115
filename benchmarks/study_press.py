"""Study: the drive task's first press, landing the blade on the slot floor (prints, never
asserts; docs/CONTROL.md, "The first press").

    python benchmarks/study_press.py              # seeds 0 and 37, kv 250 and 100, ~10 s
    python benchmarks/study_press.py --seeds 0,5,37 --kv 100,250

For each axial damping kv of ``DriveParams.engage_force_gains`` (which the first press uses)
this runs one drive iteration and prints the blade's fastest fall during the press, its speed
just before contact, the largest filtered axial force (the controller's F/T signal in the
hole frame) and the trial's outcome.
"""

from __future__ import annotations

import argparse

import numpy as np

import screwsim
import screwsim.control as C
from screwsim.skills.drive import DriveParams

from _args import numbers


def press_landing(seed: int, kv: float) -> tuple[str, float, float, float]:
    """(outcome, fastest fall m/s, speed before contact m/s, peak filtered axial force N)."""
    box = {}
    params = DriveParams(engage_force_gains=C.ForceGains(
        ki=DriveParams().engage_force_gains.ki, kv=kv))
    r = screwsim.run_trial(seed=seed, task="drive", iterations=1, params=params,
                           record_every=1, inject=lambda rec, scene: box.setdefault("rec", rec))
    rec = box["rec"]
    for chunk, i in rec._chunks:
        if rec.phases[i].name == "press":
            t, z = chunk[:, 0], chunk[:, 24]           # time, control point's world z
            down = -np.gradient(z, t)
            axial = -chunk[:, 50]                     # filtered F/T, axial, in {h}
            k = int(np.argmax(axial > 0.5))
            return (r.failure or "success", float(down.max()), float(down[max(k - 3, 0)]),
                    float(axial.max()))
    return (r.failure or "success", float("nan"), float("nan"), float("nan"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=numbers(int), default="0,37",
                    help="drive seeds, comma-separated")
    ap.add_argument("--kv", type=numbers(float), default="250,100",
                    help="press damping values (1/s), comma-separated")
    a = ap.parse_args()
    seeds, kvs = a.seeds, a.kv
    print(f"{'kv':>5s} {'seed':>5s} {'outcome':>9s} {'fastest mm/s':>13s} "
          f"{'at contact mm/s':>16s} {'peak axial N':>13s}")
    for kv in kvs:
        for seed in seeds:
            out, fastest, contact, peak = press_landing(seed, kv)
            print(f"{kv:5g} {seed:5d} {out:>9s} {fastest * 1e3:13.2f} {contact * 1e3:16.2f} "
                  f"{peak:13.2f}")


if __name__ == "__main__":
    main()
