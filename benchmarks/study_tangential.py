"""Study: where the tangential force of a torquing stroke comes from, and what the strokes'
admittance does to it (prints, never asserts; docs/CONTROL.md, "Tangential forces").

    python benchmarks/study_tangential.py                # 20 seeds per preset, ~2 min
    python benchmarks/study_tangential.py --trials 6     # quicker

1. Mechanism, one drive trial per preset: the contact forces the screw's head takes from the
   blade in steady strokes (MuJoCo's contacts, read every 10 physics steps through
   ``mujoco.set_mjcb_control``; study only, the skill never reads them), split into the slot
   floor's tangential friction and the two slot walls' pushes. A blade turning the screw
   through one wall only pushes the head sideways with torque / lever; through both walls it
   applies a couple and no net force.
2. The paper protocol's drive trials with the paper's stroke admittance (M_o 10, K_d 4000,
   K_s 100 on every tangential axis) and with the default (soft across the axis): the
   tangential and axial force bands of steady strokes and the iteration time.
"""

from __future__ import annotations

import argparse

import mujoco
import numpy as np
import screwsim
import screwsim.control as C
from screwsim.skills.drive import DriveParams

PRESETS = {
    "paper (M_o 10, K_d 4000, K_s 100)": DriveParams(stroke_admittance=C.AdmittanceGains()),
    "default (across: M_o 1, K_d 8, K_s 15)": DriveParams(),
}


def contact_probe(rows: list):
    """An ``inject`` hook recording, every 10 steps, the forces on the screw's head from the
    slot floor (tangential part) and from each slot wall, in the tool's frame."""
    def inject(rec, scene):
        m = scene.model
        tool = m.body("screwdriver").id
        parts = {m.geom(n).id: n for n in ("slot_floor", "head_half_p", "head_half_n")}
        f6 = np.zeros(6)
        count = [0]

        def cb(m_, d_):
            count[0] += 1
            if count[0] % 10:
                return
            acc = {n: np.zeros(3) for n in parts.values()}
            for i in range(d_.ncon):
                c = d_.contact[i]
                g = c.geom2 if c.geom2 in parts else c.geom1 if c.geom1 in parts else None
                if g is None:
                    continue
                mujoco.mj_contactForce(m_, d_, i, f6)
                f = c.frame.reshape(3, 3).T @ f6[:3]  # on geom2, in {w}
                acc[parts[g]] += f if g == c.geom2 else -f
            R = d_.xmat[tool].reshape(3, 3)
            rows.append((d_.time, {k: R.T @ v for k, v in acc.items()}))
        mujoco.set_mjcb_control(cb)
    return inject


def mechanism(seed: int) -> None:
    print(f"\n== 1. contact forces on the head in steady strokes (drive, seed {seed}) ==")
    print(f"{'stroke admittance':40s} {'floor |f_t| N':>14s} {'wall + N':>9s} {'wall - N':>9s} "
          f"{'net across N':>13s} {'one wall only':>14s} {'sensor max |f_t| N':>19s}")
    for name, params in PRESETS.items():
        rows: list = []
        try:
            r = screwsim.run_trial(seed=seed, task="drive", params=params,
                                   inject=contact_probe(rows))
        finally:
            mujoco.set_mjcb_control(None)
        t = np.array([x[0] for x in rows])
        keep = np.zeros(len(t), bool)
        for p in r.phases:
            if p.name == "stroke":
                keep |= (t >= p.t_start + 0.1) & (t <= p.t_end - 0.05)
        sel = [rows[i][1] for i in np.flatnonzero(keep)]
        floor = np.array([np.hypot(*s["slot_floor"][:2]) for s in sel])
        wp = np.array([abs(s["head_half_p"][1]) for s in sel])
        wn = np.array([abs(s["head_half_n"][1]) for s in sel])
        net = np.array([s["head_half_p"][1] + s["head_half_n"][1] for s in sel])
        single = np.mean((wp > 1e-3) != (wn > 1e-3))
        print(f"{name:40s} {floor.mean():14.4f} {wp.mean():9.3f} {wn.mean():9.3f} "
              f"{np.abs(net).mean():13.3f} {single * 100:13.0f}% "
              f"{r.metrics['tangential_force_max_n']:19.3f}")


def protocol(trials: int, workers: int) -> None:
    print(f"\n== 2. paper protocol, {trials} drive trials per preset (steady strokes) ==")
    print(f"{'stroke admittance':40s} {'ok':>6s} {'max |f_t| median':>17s} {'worst':>7s} "
          f"{'<= 0.03 N':>10s} {'RMS median':>11s} {'axial band median':>19s} "
          f"{'iteration s':>12s}")
    for name, params in PRESETS.items():
        df = screwsim.run_trials(range(trials), task="drive", workers=workers, params=params,
                                 progress=False)
        ft = df["tangential_force_max_n"]
        band = f"[{df['axial_force_min_n'].median():.3f}, {df['axial_force_max_n'].median():.3f}]"
        print(f"{name:40s} {int(df.success.sum()):3d}/{len(df):<2d} {ft.median():17.3f} "
              f"{ft.max():7.3f} {int((ft <= 0.03).sum()):6d}/{len(df):<3d} "
              f"{df['tangential_force_rms_n'].median():11.4f} {band:>19s} "
              f"{df['mean_iteration_time_s'].median():12.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0, help="the mechanism trial's seed")
    a = ap.parse_args()
    print(f"screwsim {screwsim.__version__}, mujoco {mujoco.__version__}")
    mechanism(a.seed)
    protocol(a.trials, a.workers)


if __name__ == "__main__":
    main()
