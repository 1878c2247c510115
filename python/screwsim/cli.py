"""The ``screwsim`` command line.

    screwsim hold [--seconds 2] [--plot hold.png]   hold the tool above the screw, print the F/T

Exit codes: 0 success, 1 the run failed (e.g. diverged), 2 bad usage or input.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np


def _hold(args) -> int:
    from . import _core
    from .kinematics import solve_ik, tool_down
    from .scene import build_scene
    from .sim import Simulation

    scene = build_scene()
    sim = Simulation(scene)
    p = np.array(scene.config.head_position) + [0.0, 0.0, 0.02]
    R = tool_down(tilt=scene.config.tilt)
    q = solve_ik(scene.model, p, R)
    sim.reset(q)
    ctrl = _core.PoseHoldController(p_ref=p, R_ref=R)
    t0 = time.perf_counter()
    res = sim.run(ctrl, duration=args.seconds, log_every=1)
    wall = time.perf_counter() - t0
    log = res.log
    drift = np.linalg.norm(log.p_WP - p, axis=1).max()
    s = sim.state()
    print("screwsim hold: the tool held 20 mm above the screw head, tilted by eta = "
          f"{scene.config.tilt:.4f} rad, task-space PD, {args.seconds:g} s simulated")
    print(f"  phase ended by      {res.reason} ({res.ticks} ticks of "
          f"{scene.config.control_period * 1e3:g} ms, {sim.runner.substeps} physics substeps each)")
    print(f"  tip position        {np.array2string(s.p_WP, precision=5)} m  (max drift "
          f"{drift * 1e6:.2f} um)")
    print(f"  F/T raw  (sensor)   force {np.array2string(s.F_raw_A[:3], precision=4)} N, "
          f"torque {np.array2string(s.F_raw_A[3:], precision=5)} N m")
    print(f"  F/T compensated     force {np.array2string(s.F_ext_A[:3], precision=2)} N, "
          f"torque {np.array2string(s.F_ext_A[3:], precision=2)} N m")
    print(f"  tool below sensor   {sim.runner.adapter.tool_mass * 1e3:.1f} g")
    print(f"  speed               {args.seconds / wall:.1f}x real time ({wall * 1e3:.0f} ms wall)")
    if args.plot:
        from .plots import plot_wrench

        fig = plot_wrench(log, title="holding still: gravity-compensated F/T wrench rho_a")
        fig.savefig(args.plot, dpi=120)
        print(f"  plot                {args.plot}")
    return 1 if res.diverged else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="screwsim", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    h = sub.add_parser("hold", help="hold the tool above the screw head and print the F/T sensor")
    h.add_argument("--seconds", type=float, default=2.0, help="simulated seconds (default 2)")
    h.add_argument("--plot", metavar="PNG", help="save a plot of the sensor signals")
    h.set_defaults(func=_hold)
    args = parser.parse_args(argv)
    if getattr(args, "seconds", 1.0) <= 0 or not np.isfinite(getattr(args, "seconds", 1.0)):
        parser.error("--seconds must be a finite number > 0")
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
