"""Benchmark of the thread-interaction model (prints, never asserts).

    python benchmarks/bench_thread.py            # everything, ~3 min
    python benchmarks/bench_thread.py --quick    # fewer repeats and poses
    python benchmarks/bench_thread.py --only-convergence --seed 6 --poses 80   # section 3 on
                                                 # other poses (THREAD_MODEL.md, seven seeds)

Reports:
  1. wrench time at the default sections for 2, 8, 32, 128 engaged threads, and per thread;
  2. against the NumPy reference (ratio) and one bare mujoco.mj_step of the scene
     without the thread plugin (the scene's own physics);
  3. default sections against the converged wrench (convergence study);
  4. the effective axial stiffness of the default k and the explicit-integration margin.
Times are the best of several repeats of a C++ batch (GIL released), per wrench; section 2
times the wrench batches and the bare steps interleaved (interleaved_best).
"""

from __future__ import annotations

import argparse
import math
import platform
import time

import mujoco
import numpy as np
import screwsim
from screwsim import ThreadGeometry, ThreadModel
from screwsim.reference import thread_numpy as ref

from _args import nonnegative_int, positive_int, section_configs


def best_time(fn, repeats: int, inner: int) -> float:
    """Best wall time of ``fn`` over ``repeats`` runs of ``inner`` calls, per call (s)."""
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(inner):
            fn()
        best = min(best, (time.perf_counter() - t0) / inner)
    return best


def interleaved_best(fns: dict, rounds: int) -> dict:
    """Best wall time of each callable over ``rounds`` rounds that call every one of them once
    in turn: a slow spell of the machine hits all of them alike, so their ratios hold up
    better than those of timings taken one after another."""
    best = dict.fromkeys(fns, math.inf)
    for _ in range(rounds):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            best[k] = min(best[k], time.perf_counter() - t0)
    return best


def loaded(model: ThreadModel, turns: float, push: float = 30e-6) -> np.ndarray:
    """A concentric screw ``turns`` deep, pushed ``push`` beyond the free play into the hole."""
    return model.centred_pose(turns, axial_offset=model.axial_free_play + push)


def turning(geo: ThreadGeometry, omega: float = 1.0) -> np.ndarray:
    return np.array([0.0, 0.0, omega * geo.lead_per_radian, 0.0, 0.0, omega])


WRENCH_BATCH = 200  # wrenches per timed call
STEPS = 100  # mj_steps per timed call


def wrench_batch_fn(model: ThreadModel, X, V, batch: int = WRENCH_BATCH):
    """A callable computing ``batch`` wrenches of (X, V) in one C++ call."""
    Xs, Vs = np.repeat(X[None], batch, 0), np.repeat(V[None], batch, 0)
    return lambda: model.wrench_batch(Xs, Vs)


def with_kernel(kernel: str, fn):
    """``fn`` run with the wrench kernel ``kernel`` (screwsim.set_thread_kernel), then the one
    before restored."""

    def run():
        before = screwsim.thread_kernel()
        screwsim.set_thread_kernel(kernel)
        try:
            fn()
        finally:
            screwsim.set_thread_kernel(before)

    return run


def step_fn(m, d):
    """A callable running STEPS mj_steps from the same state each time."""
    mujoco.mj_forward(m, d)
    q0, v0 = d.qpos.copy(), d.qvel.copy()

    def run():
        d.qpos[:], d.qvel[:], d.time = q0, v0, 0.0
        for _ in range(STEPS):
            mujoco.mj_step(m, d)

    return run


def bare_mj_step_fns() -> tuple:
    """Step callables of ``build_scene()``: (without the thread plugin, with it). Without:
    the same spec with the screw's thread plugin removed, i.e. the scene's own physics (arm,
    contacts, the friction plugin), which is what the thread's cost is compared with. With:
    the default scene, whose step already includes one thread wrench (the screw centred in
    its free play, 13 turns engaged, no contact)."""
    scene = screwsim.build_scene()
    m0 = screwsim.build_scene().without_thread()
    return step_fn(m0, mujoco.MjData(m0)), step_fn(scene.model, scene.data)


def section_cost(repeats: int) -> None:
    """Section 1: the four screws' wrench batches timed in one interleaved loop (best of
    ``4 * repeats`` rounds, interleaved_best), so a slow spell of the machine lands on all four
    thread counts alike instead of on one of them (timed one after another, the printed spread
    moved between +-9 % and +-42 % from run to run on a noisy VM)."""
    print("\n== 1. wrench time vs engaged threads (default sections, loaded, turning) ==")
    p, c1, c2 = 1.30e-3, 5.0e-3, 3.8e-3
    threads = (2, 8, 32, 128)
    fns, batch, pieces, sections = {}, {}, {}, {}
    for n in threads:
        geo = ThreadGeometry(pitch=p, major_radius=c1, minor_radius=c2, length=n * p)
        m = ThreadModel(geo)
        X, V = loaded(m, n), turning(geo)
        batch[n] = max(20, 2000 // n)  # ~2000 thread-wrenches per timed call
        fns[n] = wrench_batch_fn(m, X, V, batch[n])
        pieces[n] = m.wrench_details(X, V).pieces
        sections[n] = m.sections
    best = interleaved_best(fns, 4 * repeats)
    print(f"(best of {4 * repeats} interleaved rounds)")
    print(f"{'threads':>8} {'sections':>8} {'us/wrench':>10} {'ns/thread':>10} {'pieces':>7}")
    per_thread = []
    for n in threads:
        t = best[n] / batch[n]
        per_thread.append(t / n)
        print(f"{n:8d} {sections[n]:8d} {t * 1e6:10.2f} {t / n * 1e9:10.1f} {pieces[n]:7d}")
    mean = np.mean(per_thread)
    spread = (max(per_thread) - min(per_thread)) / 2 / mean
    default_sections = ThreadModel(ThreadGeometry.paper()).sections
    print(
        f"cost per thread: mean {mean * 1e9:.1f} ns, spread +-{spread * 100:.0f} % "
        f"(target +-25 %); per thread-section {mean / default_sections * 1e9:.1f} ns"
    )
    print_affine_fit(threads, per_thread, default_sections)


def affine_fit(threads, per_thread) -> tuple[float, float]:
    """(fixed, per_thread) of the cost model t(n) = fixed + n * per_thread, least squares on
    the cost per thread t(n) / n = per_thread + fixed / n (so each count weighs the same)."""
    n = np.asarray(threads, float)
    A = np.column_stack([1.0 / n, np.ones_like(n)])
    (fixed, slope), *_ = np.linalg.lstsq(A, np.asarray(per_thread, float), rcond=None)
    return float(fixed), float(slope)


def print_affine_fit(threads, per_thread, sections: int) -> None:
    """The fit's two parts, and the ratio the +-25 % target needs: with t(n) = F + b n, the
    spread of t(n) / n over 2, 8, 32, 128 threads is 0.246 r / (1 + 0.166 r), r = F / b, so
    +-25 % needs r <= 1.22."""
    fixed, slope = affine_fit(threads, per_thread)
    r = fixed / slope
    print(
        f"fit t(n) = F + b n: F = {fixed * 1e6:.2f} us per wrench ({fixed / sections * 1e9:.0f} ns "
        f"per section), b = {slope * 1e9:.0f} ns per thread; F / b = {r:.2f} (+-25 % needs <= 1.22)"
    )


def against_reference_and_mujoco(repeats: int) -> None:
    print("\n== 2. paper screw fully engaged (15.4 turns): C++ vs NumPy reference vs mj_step ==")
    geo = ThreadGeometry.paper()
    m = ThreadModel(geo)
    X, V = loaded(m, geo.turns), turning(geo)
    step, step_thread = bare_mj_step_fns()
    others = sorted({8, 10, 12, 16, 20} - {m.sections})
    fns = {
        "cpp": wrench_batch_fn(m, X, V),
        "plain": wrench_batch_fn(ThreadModel(geo, refine=1), X, V),
        "step": step,
        "step_thread": step_thread,
        **{n: wrench_batch_fn(ThreadModel(geo, sections=n), X, V) for n in others},
    }
    fast = [k for k in screwsim.thread_kernels() if k != screwsim.thread_kernel()]
    for k in fast:  # the other kernel, same default model
        fns[k] = with_kernel(k, wrench_batch_fn(m, X, V))
    # every timing in one interleaved loop (see interleaved_best)
    best = interleaved_best(fns, 4 * repeats)
    per = {k: t / (STEPS if k in ("step", "step_thread") else WRENCH_BATCH) for k, t in best.items()}
    t_cpp, t_plain, t_step = per["cpp"], per["plain"], per["step"]
    t_single = best_time(lambda: m.wrench(X, V), repeats, 2000)
    kw = {
        "stiffness": m.stiffness,
        "friction": m.friction,
        "slip_velocity": m.slip_velocity,
        "sections": m.sections,
        "refine": m.refine,
    }
    t_ref = best_time(lambda: ref.wrench(geo, m.hole, X, V, **kw), 3, 1)
    print(f"(best of {4 * repeats} interleaved rounds: {WRENCH_BATCH} wrenches or {STEPS} steps each)")
    print(f"C++ wrench (batch, per call)   {t_cpp * 1e6:9.2f} us   ({m.sections} x {m.refine}; plain "
          f"sections, refine=1: {t_plain * 1e6:.2f} us, {t_cpp / t_plain:.2f}x)")
    print(f"C++ wrench (one Python call)   {t_single * 1e6:9.2f} us")
    print(
        f"NumPy reference                {t_ref * 1e6:9.0f} us   -> C++ is {t_ref / t_cpp:.0f}x "
        f"faster (target >= 100x)"
    )
    print(
        f"bare mj_step, no thread plugin {t_step * 1e6:9.2f} us   -> wrench / mj_step = "
        f"{t_cpp / t_step:.2f} (target <= 1)"
    )
    print(
        f"  (the default scene's mj_step, which includes one thread wrench: "
        f"{per['step_thread'] * 1e6:.2f} us)"
    )
    for n in others:
        print(
            f"  with sections={n:<3d}            {per[n] * 1e6:9.2f} us   -> wrench / mj_step = "
            f"{per[n] / t_step:.2f}"
        )
    for k in fast:
        print(
            f"  kernel {k:<10s} (default model) {per[k] * 1e6:7.2f} us   -> wrench / mj_step = "
            f"{per[k] / t_step:.2f} (the kernel in use: {screwsim.thread_kernel()})"
        )


def convergence(
    quick: bool, seed: int = 0, per_class: int | None = None, configs: list | None = None
) -> None:
    """Section 3; ``configs``: the (sections, refine) rows to print (default: the standard set)."""
    print("\n== 3. sections: error against the converged wrench (4096 sections) ==")
    print("error = |w_N - w_inf| / max(|w_inf|, floor), floor 1 N (force) and 1 N x c1 (torque);")
    print("max over poses of each class (axially loaded; lateral contact; tilt contact);")
    print("K = refine (1: plain sections; else contact runs with K times finer steps)")
    geo = ThreadGeometry.paper()
    base = ThreadModel(geo, sections=4096, refine=1)
    play = base.axial_free_play
    rng = np.random.default_rng(seed)
    if per_class is None:
        per_class = 10 if quick else 40
    print(f"{per_class} poses per class, seed {seed}")
    poses = {"axial": [], "lateral": [], "tilt": []}
    while min(len(v) for v in poses.values()) < per_class:
        turns = rng.uniform(8, 15.3)
        kind = min(poses, key=lambda k: len(poses[k]))
        if kind == "axial":
            X = base.centred_pose(
                turns, axial_offset=rng.choice([-1, 1]) * (play + rng.uniform(2e-6, 60e-6))
            )
            X[:2, 3] += rng.normal(size=2) * 30e-6
        elif kind == "lateral":
            X = base.centred_pose(turns, axial_offset=rng.uniform(-play, play))
            d = rng.normal(size=2)
            X[:2, 3] += d / np.linalg.norm(d) * rng.uniform(0.26e-3, 0.32e-3)
        else:
            X = base.centred_pose(turns, axial_offset=rng.uniform(-play, play))
            a = rng.uniform(0, 2 * math.pi)
            c = np.array([0, 0, 0.5 * turns * geo.pitch])
            ang = rng.uniform(0.018, 0.03)
            k = np.array([math.cos(a), math.sin(a), 0.0])
            K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
            R = np.eye(3) + math.sin(ang) * K + (1 - math.cos(ang)) * K @ K
            X[:3, :3] = R @ X[:3, :3]
            X[:3, 3] = c + R @ (X[:3, 3] - c)
        if np.linalg.norm(base.wrench(X)[:3]) > 0.05:
            poses[kind].append((X, turning(geo, rng.uniform(-2, 2))))
    ref_w = {
        k: base.wrench_batch(np.array([x for x, _ in v]), np.array([t for _, t in v]))
        for k, v in poses.items()
    }
    default = ThreadModel(geo)
    if configs:
        rows = list(configs)
    else:
        rows = [(n, 1) for n in (4, 8, 12, 16, 20, 24, 32, 64)]
        rows += [(n, k) for k in sorted({4, default.refine}) for n in (10, 12, 14, 16, 20)]
    print(f"{'N':>5} {'K':>3} "
          + " ".join(f"{k + ' F':>10} {k + ' T':>10}" for k in poses)
          + "   max |dF| mN  max |dT| uN m  us/wrench")
    for n, K in rows:
        m = ThreadModel(geo, sections=n, refine=K)
        cols, abs_f, abs_t = [], 0.0, 0.0
        for k, v in poses.items():
            w = m.wrench_batch(np.array([x for x, _ in v]), np.array([t for _, t in v]))
            r = ref_w[k]
            df = np.linalg.norm(w[:, :3] - r[:, :3], axis=1)
            dt = np.linalg.norm(w[:, 3:] - r[:, 3:], axis=1)
            abs_f, abs_t = max(abs_f, df.max()), max(abs_t, dt.max())
            ef = df / np.maximum(np.linalg.norm(r[:, :3], axis=1), 1.0)
            et = dt / np.maximum(np.linalg.norm(r[:, 3:], axis=1), geo.major_radius)
            cols += [f"{ef.max() * 100:9.3f}%", f"{et.max() * 100:9.3f}%"]
        # cost: mean time per wrench over all the poses (each class refines differently)
        Xs = np.array([x for v in poses.values() for x, _ in v])
        Vs = np.array([t for v in poses.values() for _, t in v])
        us = best_time(lambda: m.wrench_batch(Xs, Vs), 3, 1) / len(Xs) * 1e6
        mark = "  <- default" if (n, K) == (default.sections, default.refine) else ""
        print(f"{n:5d} {K:3d} " + " ".join(cols) + f"   {abs_f * 1e3:11.1f}  {abs_t * 1e6:12.1f}"
              f"  {us:9.2f}" + mark)


def stiffness_report() -> None:
    print("\n== 4. effective axial stiffness of the default k (concentric, not turning) ==")
    geo = ThreadGeometry.paper()
    m = ThreadModel(geo)
    mass = 0.018  # kg, the paper screw (steel shank and cheese head)
    dt = 5e-4
    print(
        f"k = {m.stiffness:.3g} N/m^3, free play +-{m.axial_free_play * 1e6:.1f} um, "
        f"screw mass {mass * 1e3:.0f} g, dt {dt * 1e3:.1f} ms"
    )
    print(
        f"{'turns':>6} {'load N':>7} {'sink um':>8} {'tangent N/m':>12} {'secant N/m':>11} {'w dt':>6}"
    )
    for turns in (10.0, 17e-3 / geo.pitch, geo.turns):
        st = m.axial_stiffness([1.0, 2.0, 5.0, 10.0], turns=turns)
        for load, x, kt, ks in zip(st.load, st.displacement, st.tangent, st.secant):
            print(
                f"{st.engaged_turns:6.2f} {load:7.1f} {(x - st.free_play) * 1e6:8.1f} "
                f"{kt:12.3g} {ks:11.3g} {math.sqrt(kt / mass) * dt:6.2f}"
            )
    print(
        "sink = push beyond the free play; w dt = sqrt(tangent / mass) * dt (explicit "
        "integration is stable only well below 2)"
    )


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--quick", action="store_true", help="fewer repeats and poses")
    ap.add_argument(
        "--seed", type=nonnegative_int, default=0, help="seed of the convergence poses (0)"
    )
    ap.add_argument(
        "--poses", type=positive_int, default=None,
        help="convergence poses per class (default 40, --quick 10)",
    )
    ap.add_argument(
        "--only-convergence", action="store_true",
        help="run section 3 only (with --seed/--poses/--configs)",
    )
    ap.add_argument(
        "--configs", type=section_configs, default=None,
        help="section 3's rows as SECTIONSxREFINE pairs, e.g. 10x8,12x6 (default: a standard set)",
    )
    args = ap.parse_args()
    if args.only_convergence:
        convergence(args.quick, args.seed, args.poses, args.configs)
        return
    repeats = 5 if args.quick else 25
    print(
        f"screwsim {screwsim.__version__}, mujoco {mujoco.__version__}, "
        f"{platform.processor() or platform.machine()}, python {platform.python_version()}, "
        f"thread kernel {screwsim.thread_kernel()} (of {', '.join(screwsim.thread_kernels())})"
    )
    section_cost(repeats)
    against_reference_and_mujoco(repeats)
    convergence(args.quick, args.seed, args.poses, args.configs)
    stiffness_report()


if __name__ == "__main__":
    main()
