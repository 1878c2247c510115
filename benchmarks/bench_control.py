"""Cost of one control tick (adapter read + full hybrid law, 7 DOF) against one bare mj_step of
the scene, measured side by side in the same process; optionally the normal-force bands of the
1 N press-and-slide under both friction models: the scene's (frictionless MuJoCo contact +
the screwsim.friction plugin's Coulomb law) and MuJoCo's own constraint friction (condim 3).

    .venv/bin/python benchmarks/bench_control.py            # timings
    .venv/bin/python benchmarks/bench_control.py --bands    # + force bands (about 10 s)

Prints; never asserts. Target: <= 2 us per tick for the law.
"""

from __future__ import annotations

import argparse
import platform
import sys
from pathlib import Path

import numpy as np
from screwsim import _core
from screwsim import control as C

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "control"))
from control_arm import PLATE_FRAME, contact_monitor, run_ticks, tilted_above_plate

SLIDE = ("position", "position", "force", "position", "position", "position")


def phases():
    """The hybrid laws timed: the torquing-like mix of all four modes, and the paper's form."""
    mixed = C.Phase(frame=PLATE_FRAME, modes=("admittance", "admittance", "force", "impedance",
                                              "admittance", "position"),
                    force=(0, 0, 1, 0, 0, 0), screw_pitch=1.3e-3,
                    motion=C.Motion.rotation(axis=(0, 0, 1), angle=1.0, speed=0.5))
    paper = mixed.replace(dynamics="pseudoinverse", orientation="euler_zyx",
                          null_space=C.NullSpace(projector="pseudoinverse"))
    position = C.Phase(frame=PLATE_FRAME)
    return {"hybrid, operational space, rotation vector, DC null space": mixed,
            "hybrid, paper form (M J+, Euler zyx, J+ null space)": paper,
            "all-position pose servo": position}


def cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def timings(n: int, repeats: int = 3) -> None:
    scene, _ = tilted_above_plate(0.005)
    m, d = scene.model, scene.data
    print(f"cpu: {cpu()}, python {platform.python_version()}; median of {repeats} runs after a warm-up")
    print(f"scene: nv = {m.nv}, timestep {m.opt.timestep * 1e3:.2f} ms, "
          f"{round(1e-3 / m.opt.timestep)} physics steps per 1 ms control tick; n = {n}")
    for name, ph in phases().items():
        ctl = ph.controller()
        _core.bench_control_tick(model=m, data=d, controller=ctl, n=max(n // 10, 1))  # warm-up
        runs = [_core.bench_control_tick(model=m, data=d, controller=ctl, n=n) for _ in range(repeats)]
        r = {k: float(np.median([x[k] for x in runs])) for k in runs[0]}
        print(f"  {name}:")
        print(f"    adapter read {r['adapter_read_ns'] / 1e3:6.3f} us | law {r['law_ns'] / 1e3:6.3f} us | "
              f"tick (read + law) {r['tick_ns'] / 1e3:6.3f} us | bare mj_step {r['mj_step_ns'] / 1e3:6.3f} us"
              f" | tick / mj_step {r['tick_ns'] / r['mj_step_ns']:.2f}")


def slide_band(friction: str, filter_hz: float):
    scene, runner = tilted_above_plate(0.0002)
    if friction == "mujoco":  # MuJoCo's constraint friction instead of the plugin's
        m = scene.model
        for name in ("blade", "blade_edge_p", "blade_edge_n", "substrate"):
            m.geom_condim[m.geom(name).id] = 3
    hook = None
    st = C.new_state()
    common = {"frame": PLATE_FRAME, "force_filter_hz": filter_hz}
    run_ticks(runner, C.Phase(duration=0.3, **common), state=st, before_tick=hook)
    run_ticks(runner, C.Phase(monitors=(contact_monitor(),), duration=5.0, **common,
                              motion=C.Motion.line(direction=(0, 0, 1), distance=0.002, speed=2e-4,
                                                   blend=0.05)), state=st, before_tick=hook)
    run_ticks(runner, C.Phase(modes=SLIDE, force=(0, 0, 1, 0, 0, 0), force_ramp=0.3, duration=1.0,
                              **common), state=st, before_tick=hook)
    res = run_ticks(runner, C.Phase(modes=SLIDE, force=(0, 0, 1, 0, 0, 0), duration=6.1, **common,
                                    motion=C.Motion.line(direction=(0, -1, 0), distance=0.03,
                                                         speed=0.005, blend=0.1)),
                    state=st, before_tick=hook)
    t = res.log.time - res.log.time[0]
    w = (t > 0.5) & (t < 6.0)
    seen, raw = -res.log.rho_F[w, 2], res.log.F_ext_P_W[w, 2]
    return seen, raw


def bands() -> None:
    print("normal force while sliding 3 cm at 5 mm/s, f_d = 1 N, blade tilted pi/10, mu = 0.3,"
          " window 0.5 .. 6.0 s of the slide:")
    for friction in ("plugin", "mujoco"):
        for fc in (20.0, 5.0):
            seen, raw = slide_band(friction, fc)
            print(f"  {friction:8s} friction, filter {fc:4.0f} Hz: seen by the servo "
                  f"[{seen.min():.4f}, {seen.max():.4f}] N (sd {seen.std():.4f}); raw sensor "
                  f"[{raw.min():.4f}, {raw.max():.4f}] N (sd {raw.std():.4f})")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=200_000, help="repetitions per timing")
    ap.add_argument("--bands", action="store_true", help="also measure the force bands")
    a = ap.parse_args(argv)
    timings(a.n)
    if a.bands:
        bands()


if __name__ == "__main__":
    main()
