"""The ``screwsim`` command line.

    screwsim trial --seed 3 --task hold [--plot t.png] [--video t.mp4]   one trial, summarized
    screwsim paper [--trials 20] [--workers 2]     the paper's protocol: paper's figures vs ours
    screwsim sweep CONFIG.toml [--scheduler tcp://HOST:PORT]     a sweep into a Parquet dataset
    screwsim bench [--quick]                       speed, each beside a bare mj_step
    screwsim view --seed 3 [--task hold]           replay a trial in MuJoCo's viewer
    screwsim hold [--seconds 2] [--plot hold.png]  hold the tool above the screw, print the F/T

``trial``, ``paper`` and ``view`` take the configuration as ``--config FILE.toml`` (keys of
:mod:`screwsim.config`) and/or ``--set KEY=VALUE`` (repeatable, applied after the file).

Exit codes: 0 success, 1 the run failed (a trial failed or raised, a task is missing, no
display), 2 bad usage or input (unknown option or key, malformed TOML, wrong type, value out
of range); 130 interrupted.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import threading
import time
from pathlib import Path

import numpy as np

# -- the metrics `screwsim paper` reads from the mount, drive and fasten tasks' rows ------------
# (a missing column prints "n/a"):
#   mount: drive_found, inserted, mount_time_s (simulated s), normal_force_min_n/_max_n (N,
#          the signal the controller sees, sliding on the head), fn_<phase>_mean/_min/_max
#   drive: mean_iteration_time_s, iterations, axial_force_cruise_min_n/_max_n and
#          tangential_force_cruise_max_n/_rms_n (steady torquing: the strokes' constant-speed
#          parts), axial_force_min_n/_max_n, tangential_force_max_n/_rms_n (whole strokes)
#   fasten: seated, final_torque_nm, clamp_force_n
PAPER_TASKS = ("mount", "drive", "fasten")


class UsageError(Exception):
    """Bad input from the user (exit code 2)."""


# -- helpers ----------------------------------------------------------------------------------
def _config_from_args(args):
    from .config import TrialConfig, load_config, parse_assignment

    cfg = load_config(args.config) if getattr(args, "config", None) else TrialConfig()
    changes = dict(parse_assignment(s) for s in getattr(args, "set", None) or [])
    if getattr(args, "task", None) is not None:
        changes["task"] = args.task
    return cfg.with_changes(changes) if changes else cfg


def _fmt(x) -> str:
    if isinstance(x, bool | np.bool_):
        return "yes" if x else "no"
    if isinstance(x, int | np.integer):
        return str(int(x))
    if isinstance(x, float | np.floating):
        if not math.isfinite(x):
            return str(x)
        return f"{x:.4g}" if x == 0 or 1e-3 <= abs(x) < 1e5 else f"{x:.3e}"
    return str(x)


def _table(rows: list[list[str]], header: list[str] | None = None, indent: str = "  ") -> str:
    allrows = ([header] if header else []) + rows
    widths = [max(len(r[i]) for r in allrows) for i in range(len(allrows[0]))]
    lines = []
    for j, r in enumerate(allrows):
        lines.append(indent + "  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
        if header and j == 0:
            lines.append(indent + "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def plot_trial(result, *, title: str | None = None):
    """A figure of a trial: :func:`screwsim.plots.plot_drive` for the driving tasks,
    :func:`screwsim.plots.plot_mount` for mounting; else its signals against time, one panel
    per signal, phases marked.

    Every entry of ``result.signals`` other than ``"time"`` with a first dimension equal to
    ``signals["time"]`` is drawn (columns as lines); phase starts are vertical lines.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from . import plots

    if result.task in ("drive", "fasten") and "torque_angle" in result.signals:
        return plots.plot_drive(result, title=title)
    if result.task == "mount":
        return plots.plot_mount(result, title=title)
    sig = result.signals
    t = np.asarray(sig.get("time", []))
    names = [k for k, a in sig.items()
             if k != "time" and np.ndim(a) in (1, 2) and len(a) == len(t) and len(t)]
    fig, axes = plt.subplots(max(len(names), 1), 1, sharex=True,
                             figsize=(8, 1.0 + 1.8 * max(len(names), 1)), squeeze=False)
    for ax, name in zip(axes[:, 0], names):
        a = np.asarray(sig[name])
        a = a[:, None] if a.ndim == 1 else a
        for j in range(a.shape[1]):
            ax.plot(t, a[:, j], lw=1, label=f"{name}[{j}]" if a.shape[1] > 1 else name)
        ax.set_ylabel(name, fontsize=8)
        if a.shape[1] <= 8:
            ax.legend(fontsize=6, loc="upper right", ncol=min(a.shape[1], 4))
        for ph in result.phases:
            ax.axvline(ph.t_start, color="0.6", lw=0.6, ls="--")
    for ph in result.phases:
        axes[0, 0].annotate(ph.name, (ph.t_start, 1.0), xycoords=("data", "axes fraction"),
                            fontsize=7, va="bottom")
    axes[-1, 0].set_xlabel("simulated time (s)")
    fig.suptitle(title or f"{result.task}, seed {result.seed}", fontsize=10)
    fig.tight_layout()
    return fig


def _records_states(task: str) -> bool:
    """Whether a task follows the record_states convention (screwsim.trial's docstring)."""
    import inspect

    from .trial import TASKS

    params = inspect.signature(TASKS[task]).parameters
    return "record_states" in params or any(p.kind == p.VAR_KEYWORD for p in params.values())


def _print_result(cfg, result) -> None:
    from .config import trial_key
    from .trial import draw_setup

    setup = draw_setup(result.seed, cfg.protocol, cfg.scene)
    head = np.asarray(setup.scene.head_position)
    err = np.linalg.norm(setup.head_estimate - head)
    status = "success" if result.success else f"FAILED: {result.failure}"
    speed = result.sim_time_s / result.wall_time_s if result.wall_time_s > 0 else float("inf")
    print(f"screwsim trial: task {result.task}, seed {result.seed}   "
          f"(trial {trial_key(cfg, result.seed)}, config {cfg.key()})")
    print(f"  screw       {cfg.scene.screw.name}, pitch {cfg.scene.screw.pitch * 1e3:g} mm; "
          f"thread k {cfg.scene.thread_stiffness:.3g} N/m^3, mu {cfg.scene.thread_friction:g}")
    print(f"  drawn       head at {np.array2string(head, precision=4)} m, drive angle "
          f"{setup.scene.drive_angle:.4f} rad, estimate off by {err * 1e3:.3f} mm")
    if cfg.sensor.enabled:
        faults = {k: val for k, val in cfg.to_dict().items()
                  if k.startswith("sensor.") and val not in (0.0, float("inf"))}
        print("  sensor      " + ", ".join(f"{k[7:]} {val:g}" for k, val in faults.items()))
    rows = [[p.name, f"{p.t_start:.3f}", f"{p.t_end:.3f}", p.reason, p.label]
            for p in result.phases]
    if len(rows) > 24:  # a long trial: one row per kind of phase
        kinds: dict = {}
        for p in result.phases:
            k = kinds.setdefault(p.name, [0, 0.0, p.t_start])
            k[0] += 1
            k[1] += p.t_end - p.t_start
        print(f"  phases      {len(rows)}, by kind")
        print(_table([[n, str(c), f"{d:.3f}", f"{t0:.3f}"] for n, (c, d, t0) in kinds.items()],
                     ["name", "count", "total s", "first at s"], indent="    "))
    elif rows:
        print("  phases")
        print(_table(rows, ["name", "start s", "end s", "ended by", "label"], indent="    "))
    print(f"  outcome     {status}")
    why = [p for p in result.phases if p.detail and p.reason == "diverged"]
    if not result.success and why:
        print(f"  why         {why[-1].detail} (phase {why[-1].name}, t = {why[-1].t_end:.3f} s)")
    if result.metrics:
        print("  metrics")
        print(_table([[k, _fmt(v)] for k, v in result.metrics.items()], indent="    "))
    print(f"  time        {result.sim_time_s:.3f} s simulated in {result.wall_time_s:.3f} s "
          f"wall: {speed:.1f}x real time")


# -- commands ---------------------------------------------------------------------------------
def _cmd_trial(args) -> int:
    from .config import run_config

    cfg = _config_from_args(args)
    record = None
    if args.video:
        if not _records_states(cfg.task):
            print(f"screwsim trial: error: task {cfg.task!r} takes no record_states option, "
                  "so it cannot be rendered (see screwsim.trial)", file=sys.stderr)
            return 1
        record = max(1, round(1.0 / (args.fps * cfg.scene.control_period)))
    result = run_config(cfg, seed=args.seed, record_states=record)
    _print_result(cfg, result)
    if args.plot:
        fig = plot_trial(result)
        fig.savefig(args.plot, dpi=110)
        print(f"  plot        {args.plot}")
    if args.video:
        from .video import write_video

        if result.states is None:
            print(f"screwsim trial: error: task {cfg.task!r} did not record states "
                  "(record_states is not supported by it)", file=sys.stderr)
            return 1
        info = write_video(result.states, args.video, camera=args.camera,
                           title=f"{result.task}, seed {result.seed}",
                           progress=sys.stderr.isatty())
        print(f"  video       {info.path} ({info.frames} frames, {info.fps:.1f} fps, "
              f"{info.width}x{info.height}, camera {args.camera})")
    return 0 if result.success else 1


def _cmd_paper(args) -> int:
    from .trial import TASKS

    missing = [t for t in PAPER_TASKS if t not in TASKS]
    if missing:
        print("screwsim paper: cannot run the paper's protocol: the task(s) "
              f"{', '.join(repr(t) for t in missing)} are not registered in "
              f"screwsim.trial.TASKS (available: {', '.join(sorted(TASKS))}). The mounting and "
              "driving skills register them; nothing was run.", file=sys.stderr)
        return 1
    from .config import run_configs

    cfg = _config_from_args(args)
    seeds = range(args.first_seed, args.first_seed + args.trials)
    t0 = time.perf_counter()
    frames = {}
    print(f"screwsim paper: seeds {seeds.start}-{seeds.stop - 1}; the estimate off by up to "
          f"{cfg.protocol.estimate_error * 1e3:g} mm ({cfg.protocol.estimate_error_shape}) in the "
          f"head plane, +-{cfg.protocol.estimate_error_z * 1e3:g} mm in height", flush=True)
    for task in PAPER_TASKS:
        print(f"running {args.trials} {task} trials on {args.workers} worker(s) ...", flush=True)
        frames[task] = run_configs(cfg.with_changes({"task": task}), seeds,
                                   workers=args.workers, progress=sys.stderr.isatty())
    wall = time.perf_counter() - t0
    print(paper_report(frames["mount"], frames["drive"], wall=wall, workers=args.workers,
                       fasten=frames["fasten"]))
    return 0


def _col(df, name):
    return df[name] if name in df.columns else None


def _count(df, name) -> str | None:
    c = _col(df, name)
    return None if c is None else f"{int(c.astype(bool).sum())}/{len(df)}"


def _median_range(df, name, unit="s") -> str | None:
    c = _col(df, name)
    if c is None or c.dropna().empty:
        return None
    c = c.dropna()
    return f"median {c.median():.3g} {unit} ({c.min():.3g}-{c.max():.3g})"


def _band(df, lo, hi, unit="N") -> str | None:
    a, b = _col(df, lo), _col(df, hi)
    if a is None or b is None:
        return None
    return f"[{a.min():.4g}, {b.max():.4g}] {unit} over all trials"


def _phase_means(df, phases) -> str | None:
    cols = [f"fn_{p}_mean" for p in phases if f"fn_{p}_mean" in df.columns]
    lo = [f"fn_{p}_min" for p in phases if f"fn_{p}_min" in df.columns]
    hi = [f"fn_{p}_max" for p in phases if f"fn_{p}_max" in df.columns]
    if not cols:
        return None
    means = df[cols].stack()
    return (f"phase means {means.min():.3f}-{means.max():.3f} N; extremes "
            f"[{df[lo].min().min():.3g}, {df[hi].max().max():.3g}] N")


def _slide_band(m) -> str | None:
    if _col(m, "normal_force_min_n") is None:
        return None
    if m["normal_force_min_n"].notna().sum() == 0:
        return f"not exercised: no trial slid on the head (found at touchdown in {len(m)})"
    n = int(m["normal_force_min_n"].notna().sum())
    return _band(m, "normal_force_min_n", "normal_force_max_n") + f" ({n} trials slid)"


def _slide_share(m, col="normal_force_in_band_frac") -> str | None:
    """The share of the sliding time inside 1 +- 0.03 N, pooled over the trials (weighted by
    each trial's sliding time), and the worst trial's."""
    if _col(m, col) is None:
        return None
    ok = m["sliding_time_s"] > 0
    if not ok.any():
        return "not exercised: no trial slid on the head"
    w, f = m.loc[ok, "sliding_time_s"], m.loc[ok, col]
    return (f"{(w * f).sum() / w.sum() * 100:.1f} % of {w.sum():.0f} s of sliding "
            f"({int(ok.sum())} trials; worst trial {f.min() * 100:.0f} %)")


def _passes(m) -> str | None:
    if _col(m, "search_passes") is None:
        return None
    p = m["search_passes"]
    out = (f"median {p.median():.0f}, max {p.max():.0f}; the search ran (>= 1 pass) in "
           f"{int((p >= 1).sum())}/{len(m)}")
    if _col(m, "head_probes") is not None and (m["head_probes"] > 0).any():
        out += f"; touch probes off the head in {int((m['head_probes'] > 0).sum())}"
    return out


def _localized(m) -> str | None:
    a, b = _col(m, "centre_error_estimate_mm"), _col(m, "centre_error_localized_mm")
    if a is None or b is None:
        return None
    return (f"median {a.median():.2f} mm in the estimate -> {b.median():.2f} mm localized "
            f"(worst {b.max():.2f} mm)")


def _torquing_band(d, lo_col="axial_force_min_n", hi_col="axial_force_max_n") -> str | None:
    if _col(d, lo_col) is None:
        return None
    from .trial import inside_axial_band

    lo, hi = d[lo_col], d[hi_col]
    inside = int(inside_axial_band(d, lo_col, hi_col).sum())
    return (f"median [{lo.median():.3f}, {hi.median():.3f}] N; extremes "
            f"[{lo.min():.3g}, {hi.max():.3g}] N; {inside}/{len(d)} trials inside")


def _tangential(d, max_col="tangential_force_max_n", rms_col="tangential_force_rms_n"):
    if _col(d, max_col) is None:
        return None
    inside = int((d[max_col] <= 0.03).sum())
    return (f"median max |f| {d[max_col].median():.3f} N (worst {d[max_col].max():.3g}), RMS "
            f"{d[rms_col].median():.3f} N; {inside}/{len(d)} trials inside")


def _seated(f) -> str | None:
    if f is None or _col(f, "seated") is None:
        return None
    ok = f["seated"].astype(bool)
    out = f"seated {int(ok.sum())}/{len(f)}"
    if ok.any() and _col(f, "final_torque_nm") is not None:
        out += f" at {f.loc[ok, 'final_torque_nm'].median():.3f} N m"
    if _col(f, "clamp_force_n") is not None and ok.any():
        out += f", clamp {f.loc[ok, 'clamp_force_n'].median():.0f} N"
    return out


def _speed(*dfs) -> str:
    dfs = [x for x in dfs if x is not None]
    sim = sum(x["sim_time_s"].sum() for x in dfs)
    wall = sum(x["wall_time_s"].sum() for x in dfs)
    return f"{sim / wall:.1f}x real time"


# rows of SPEC's "targets" table: (metric, paper, our target, how to read ours from the rows
# of the mount, drive and fasten tasks (m, d, f; f may be None), the columns it needs)
PAPER_ROWS = [
    ("drive found (random trials)", "20/20", "20/20",
     lambda m, d, f: _count(m, "drive_found"), "mount: drive_found"),
    ("tip inserted", "15/20 (5 joint-limit failures)", "20/20, >= 98 % over 200",
     lambda m, d, f: _count(m, "inserted"), "mount: inserted"),
    ("mounting time (simulated)", "50-110 s", "median <= 10 s",
     lambda m, d, f: _median_range(m, "mount_time_s"), "mount: mount_time_s"),
    ("one torquing iteration (simulated)", "~15 s", "<= 5 s",
     lambda m, d, f: _median_range(d, "mean_iteration_time_s"),
     "drive: mean_iteration_time_s"),
    ("iterations completed", "3 of 3 in 20/20", "3 of 3 in 20/20",
     lambda m, d, f: None if _col(d, "iterations") is None else
     f"3 of 3 in {int((d['iterations'] >= 3).sum())}/{len(d)}", "drive: iterations"),
    ("run to seat (mount + drive)", "-", "20/20 seated at the target torque",
     lambda m, d, f: _seated(f), "fasten: seated"),
    ("search passes per trial", "up to 4", "the search runs in >= half",
     lambda m, d, f: _passes(m), "mount: search_passes"),
    ("head-centre error", "-", "reported",
     lambda m, d, f: _localized(m), "mount: centre_error_*_mm"),
    ("normal force sliding on the head", "1 +/- 0.03 N", ">= 95 % of the sliding time",
     lambda m, d, f: _slide_share(m), "mount: normal_force_in_band_frac"),
    ("  the same, true contact force", "-", "reported (physics, unfiltered)",
     lambda m, d, f: _slide_share(m, "normal_force_in_band_frac_true"),
     "mount: normal_force_in_band_frac_true"),
    ("normal force sliding on the head, extremes", "-", "reported",
     lambda m, d, f: _slide_band(m), "mount: normal_force_min_n, normal_force_max_n"),
    ("normal force sliding along the slot", "1 +/- 0.03 N", "same band, measured",
     lambda m, d, f: _phase_means(m, ("to_boundary", "centre")),
     "mount: fn_to_boundary_*, fn_centre_*"),
    ("axial force, steady torquing", "5 +/- 0.02 N", "same band, measured",
     lambda m, d, f: _torquing_band(d, "axial_force_cruise_min_n", "axial_force_cruise_max_n"),
     "drive: axial_force_cruise_min_n, axial_force_cruise_max_n"),
    ("  the same, true contact force", "-", "reported (physics, unfiltered)",
     lambda m, d, f: _torquing_band(d, "axial_force_cruise_true_min_n",
                                    "axial_force_cruise_true_max_n"),
     "drive: axial_force_cruise_true_min_n, axial_force_cruise_true_max_n"),
    ("tangential forces, steady torquing", "+/- 0.03 N", "same band, measured",
     lambda m, d, f: _tangential(d, "tangential_force_cruise_max_n",
                                 "tangential_force_cruise_rms_n"),
     "drive: tangential_force_cruise_max_n"),
    ("axial force, whole strokes", "-", "reported",
     lambda m, d, f: _torquing_band(d), "drive: axial_force_min_n, axial_force_max_n"),
    ("tangential forces, whole strokes", "-", "reported",
     lambda m, d, f: _tangential(d), "drive: tangential_force_max_n"),
    ("whole-trial speed (per core)", "-", ">= 50x real time",
     lambda m, d, f: _speed(m, d, f), "sim_time_s, wall_time_s"),
]


def paper_report(mount, drive, *, wall: float, workers: int, fasten=None) -> str:
    """The paper-vs-ours table from the mount, drive (and fasten) tasks' rows (DataFrames)."""
    rows = []
    for name, paper, target, ours, cols in PAPER_ROWS:
        try:
            val = ours(mount, drive, fasten)
        except (KeyError, ValueError, ZeroDivisionError):
            val = None
        rows.append([name, paper, target, val if val is not None else f"n/a (no {cols})"])
    runs = [f"{len(mount)} mounting", f"{len(drive)} driving"]
    runs += [f"{len(fasten)} fastening"] if fasten is not None else []
    out = [(f"screwsim paper: {' + '.join(runs)} trials, "
            f"{wall:.1f} s wall on {workers} worker(s)"), "",
           _table(rows, ["metric", "paper", "our target", "ours"])]
    fails = [f"{t}: " + ", ".join(f"{k} {n}" for k, n in df["failure"].value_counts().items())
             for t, df in (("mount", mount), ("drive", drive), ("fasten", fasten))
             if df is not None and "failure" in df and df["failure"].notna().any()]
    if fails:
        out += ["", "  failures  " + "; ".join(fails)]
    return "\n".join(out)


def _cmd_sweep(args) -> int:
    import warnings

    from .sweep import CorruptResultWarning, load_sweep, run_sweep

    spec = load_sweep(args.config, scheduler=args.scheduler, workers=args.workers,
                      out=args.out)
    trials = spec.trials()
    npts = len(trials) // max(len(spec.seeds), 1)
    where = f"Dask scheduler {spec.scheduler}" if spec.scheduler else \
        f"{spec.workers} local process(es)"
    print(f"screwsim sweep: {npts} point(s) x {len(spec.seeds)} seed(s) = {len(trials)} "
          f"trials of task {spec.base.task!r} -> {spec.out}", flush=True)
    if args.dry_run:
        for changes, cfg in spec.points():
            print("  " + (", ".join(f"{k} = {v!r}" for k, v in changes.items()) or "(base)")
                  + f"   [config {cfg.key()}]")
        return 0
    print(f"  running on {where}", flush=True)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", CorruptResultWarning)  # printed below, one line each
            report = run_sweep(spec, progress=None if not args.no_progress else False)
    except RuntimeError as e:  # the dataset's lock is held, or a worker died (the message says why)
        print(f"screwsim sweep: error: {e}", file=sys.stderr)
        return 1
    for q in report.quarantined:
        print(f"screwsim sweep: warning: {q.name} could not be read; moved to {q.parent}/, "
              "its trials ran again", file=sys.stderr)
    print(f"  ran {report.ran}, skipped {report.skipped} already done, "
          f"{len(report.errors)} raised; {report.wall_time_s:.1f} s wall")
    for key, seed, msg in report.errors[:5]:
        print(f"  error: trial {key} (seed {seed}): {msg}", file=sys.stderr)
    if len(report.errors) > 5:
        print(f"  ... and {len(report.errors) - 5} more", file=sys.stderr)
    if report.complete:
        print(f"  complete: {report.total} rows in {report.out} "
              "(screwsim.sweep.load_results reads them)")
    return 0 if report.complete else 1


def _cmd_robustness(args) -> int:
    from .robustness import FACTORS, RobustnessStudy, plot_robustness, report

    factors = tuple(FACTORS) if not args.factors else tuple(
        f.strip() for f in args.factors.split(",") if f.strip())
    base = None
    if args.config or args.set or args.task:
        from .config import parse_assignment

        from .config import TrialConfig, load_config

        start = load_config(args.config) if args.config else TrialConfig(task="fasten")
        changes = dict(parse_assignment(t) for t in args.set or [])
        if args.task is not None:
            changes["task"] = args.task
        changes.setdefault("protocol.estimate_error_shape", "circle")
        base = start.with_changes(changes)
    try:
        study = RobustnessStudy(trials=args.trials, factors=factors, together=not args.no_all,
                                targets_only=args.targets,
                                task=base.task if base is not None else "fasten",
                                first_seed=args.first_seed, workers=args.workers, base=base)
    except ValueError as e:
        raise UsageError(str(e)) from None
    pts = study.points()
    errors = []
    print(f"screwsim robustness: {len(pts)} point(s) x {study.trials} seed(s) of task "
          f"{study.task!r} on {study.workers} process(es) -> {args.out}", flush=True)
    if not args.report_only:
        try:
            reports = study.run(args.out, progress=None if not args.no_progress else False)
        except RuntimeError as e:  # another run holds the dataset's lock
            print(f"screwsim robustness: error: {e}", file=sys.stderr)
            return 1
        ran = sum(r.ran for r in reports)
        errors = [e for r in reports for e in r.errors]
        print(f"  ran {ran} trials ({sum(r.skipped for r in reports)} already done, "
              f"{len(errors)} raised) in {sum(r.wall_time_s for r in reports):.0f} s wall")
        for key, seed, msg in errors[:5]:
            print(f"  error: trial {key} (seed {seed}): {msg}", file=sys.stderr)
    table = study.table(args.out)
    print(report(table))
    if args.plot:
        import matplotlib.pyplot as plt

        fig = plot_robustness(table)
        fig.savefig(args.plot, dpi=120)
        plt.close(fig)
        print(f"  plot: {args.plot}")
    if args.csv:
        table.to_csv(args.csv, index=False)
        print(f"  table: {args.csv}")
    if not args.report_only and errors:
        print(f"  {len(errors)} trial(s) raised (not stored; a rerun retries them)",
              file=sys.stderr)
        return 1
    return 0 if (table["n"] > 0).all() else 1


def _cmd_view(args) -> int:
    from .config import run_config
    from .video import _headless

    if _headless():
        print("screwsim view: error: no display (DISPLAY is not set). Run it under "
              "xvfb-run, or render a video instead: screwsim trial --video out.mp4",
              file=sys.stderr)
        return 1
    cfg = _config_from_args(args)
    if not _records_states(cfg.task):
        print(f"screwsim view: error: task {cfg.task!r} takes no record_states option",
              file=sys.stderr)
        return 1
    period = 1.0 / 60.0
    record = max(1, round(period / cfg.scene.control_period))
    result = run_config(cfg, seed=args.seed, record_states=record)
    if result.states is None:
        print(f"screwsim view: error: task {cfg.task!r} did not record states",
              file=sys.stderr)
        return 1
    print(f"screwsim view: {result.task}, seed {result.seed}: "
          f"{'success' if result.success else 'FAILED: ' + str(result.failure)}; "
          f"replaying {len(result.states)} states at {args.speed:g}x "
          "(close the window to stop)", flush=True)
    shown = replay(result.states, speed=args.speed, loop=args.loop, max_frames=args.frames)
    print(f"  shown {shown} frames")
    return 0


def replay(states, *, speed: float = 1.0, loop: bool = False, max_frames: int | None = None
           ) -> int:
    """Replay recorded states in ``mujoco.viewer`` (passive), in simulated real time / speed.
    Returns the number of frames shown."""
    import mujoco
    import mujoco.viewer

    from .scene import build_scene

    scene = build_scene(states.scene)
    m, d = scene.model, scene.data
    font, grid = mujoco.mjtFontScale.mjFONTSCALE_150, mujoco.mjtGridPos.mjGRID_TOPLEFT
    shown = 0
    before = set(threading.enumerate())
    viewer = mujoco.viewer.launch_passive(m, d, show_left_ui=False, show_right_ui=False)
    ui_threads = set(threading.enumerate()) - before  # the viewer's render thread
    try:
        with viewer.lock():
            viewer.cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
            viewer.cam.fixedcamid = m.camera("closeup").id
        while viewer.is_running():
            t_wall0, t_sim0 = time.perf_counter(), float(states.time[0])
            for t, q, phase in zip(states.time, states.qpos, states.phase):
                if not viewer.is_running() or (max_frames is not None and shown >= max_frames):
                    break
                with viewer.lock():
                    d.qpos[:] = q
                    d.time = t
                    mujoco.mj_forward(m, d)
                viewer.set_texts((font, grid, phase, f"t = {t:.3f} s"))
                viewer.sync()
                shown += 1
                lag = (t - t_sim0) / speed - (time.perf_counter() - t_wall0)
                if lag > 0:
                    time.sleep(lag)
            if not loop or (max_frames is not None and shown >= max_frames):
                break
    finally:
        viewer.close()
        # join the render thread: it still tears down its window after is_running() turns
        # False, and GLFW's atexit terminate must not run under it (a segfault at exit)
        for t in ui_threads:
            t.join(timeout=10.0)
    return shown


# -- bench ------------------------------------------------------------------------------------
def _cpu() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _best_time(fn, repeats: int) -> float:
    """Best of ``repeats`` after a warm-up (a shared VM's noise only ever adds time)."""
    fn()
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return float(np.min(times))


def bench(*, quick: bool = False) -> dict:
    """The measurements of ``screwsim bench`` (seconds per item), all on one core in this
    process, each beside a bare ``mj_step`` of the same scene measured in the same run."""
    import mujoco

    from . import _core
    from . import control as C
    from .config import TrialConfig, run_config
    from .kinematics import arm_indices, solve_ik, tool_down
    from .scene import build_scene
    from .sim import Simulation
    from .thread import ThreadGeometry, ThreadModel
    from .trial import TASKS

    repeats = 3 if quick else 5
    n_steps = 2_000 if quick else 20_000
    out: dict = {"repeats": repeats}

    t_build = time.perf_counter()
    scene = build_scene()
    sim = Simulation(scene)
    cfg = scene.config
    p = np.array(cfg.head_position) + [0.0, 0.0, 0.02]
    R = tool_down(tilt=cfg.tilt)
    q = solve_ik(scene.model, p, R)
    out["setup_s"] = time.perf_counter() - t_build
    m, d = scene.model, scene.data
    _, arm_dofs = arm_indices(m)

    def hold_still():
        # the held posture, its gravity torques held constant: the arm stays where the trial's
        # arm is (a bare step with no torque would let it fall onto its joint limits)
        sim.reset(q)
        d.ctrl[:7] = d.qfrc_bias[arm_dofs]

    def bare():
        hold_still()
        _core.step_bare(m, d, n_steps)

    out["mj_step_s"] = _best_time(bare, repeats) / n_steps
    # the same scene without the thread plugin: the scene's own physics, which the thread's
    # cost is compared with (the default scene's step already includes one thread wrench)
    m0 = build_scene().without_thread()
    d0 = mujoco.MjData(m0)

    def bare_no_thread():
        mujoco.mj_resetData(m0, d0)
        d0.qpos[:7] = q
        mujoco.mj_forward(m0, d0)
        d0.ctrl[:7] = d0.qfrc_bias[arm_dofs]
        _core.step_bare(m0, d0, n_steps)

    out["mj_step_no_thread_s"] = _best_time(bare_no_thread, repeats) / n_steps
    out["timestep_s"] = m.opt.timestep
    out["substeps"] = cfg.substeps

    # whole trial: fasten when it exists, else the hold task as a stand-in
    task = "fasten" if "fasten" in TASKS else "hold"
    options = {} if task == "fasten" else {"options.duration": 0.5 if quick else 2.0}
    tcfg = TrialConfig().with_changes({"task": task, **options})
    res = []

    def trial():
        res.append(run_config(tcfg, seed=0))

    wall = _best_time(trial, repeats)
    out["trial_task"] = task
    out["trial_sim_s"] = res[-1].sim_time_s
    out["trial_wall_s"] = wall

    # thread wrench: the scene's screw in its hole, loaded 40 um past the free play, turning
    screw = ThreadGeometry.from_spec(cfg.screw)
    depth = cfg.hole_depth if cfg.hole_depth is not None else cfg.screw.length + 5e-3
    model = ThreadModel(screw, screw.tapped_hole(scale=cfg.hole_scale, depth=depth),
                        stiffness=cfg.thread_stiffness, friction=cfg.thread_friction,
                        sections=cfg.thread_sections, refine=cfg.thread_refine)
    turns = min(cfg.screw.length, depth) / cfg.screw.pitch * 0.85
    X = model.centred_pose(turns, axial_offset=model.axial_free_play + 40e-6)
    V = np.array([0.0, 0.0, screw.lead_per_radian, 0.0, 0.0, 1.0])
    nw = 500 if quick else 5000
    Xs, Vs = np.repeat(X[None], nw, axis=0), np.repeat(V[None], nw, axis=0)
    out["thread_wrench_s"] = _best_time(lambda: model.wrench_batch(Xs, Vs), repeats) / nw
    out["thread_turns"] = turns

    # control tick: adapter read + the hybrid law of the torquing phase (all four modes)
    sim.reset(q)
    frame = C.TaskFrame.from_site(m, d, "hole")
    phase = C.Phase(frame=frame, modes=("admittance", "admittance", "force", "impedance",
                                        "admittance", "position"),
                    force=(0, 0, 5, 0, 0, 0), screw_pitch=cfg.screw.pitch,
                    motion=C.Motion.rotation(axis=(0, 0, 1), angle=1.0, speed=0.5))
    if hasattr(_core, "bench_control_tick"):
        n_tick = 5_000 if quick else 20_000
        ctl = phase.controller()
        runs = [_core.bench_control_tick(model=m, data=d, controller=ctl, n=n_tick)
                for _ in range(repeats)]
        out["tick_s"] = min(r["tick_ns"] for r in runs) * 1e-9
        out["tick_mj_step_s"] = min(r["mj_step_ns"] for r in runs) * 1e-9

    # runner overhead: a pose-hold phase in the C++ runner vs the same physics steps bare
    ticks = n_steps // cfg.substeps

    def runner():
        sim.reset(q)
        sim.run(_core.PoseHoldController(p_ref=p, R_ref=R), duration=ticks * cfg.control_period,
                log_every=10)

    def bare_ticks():
        hold_still()
        _core.step_bare(m, d, ticks * cfg.substeps)

    t_run, t_bare = _best_time(runner, repeats), _best_time(bare_ticks, repeats)
    out["runner_tick_s"] = t_run / ticks
    out["bare_tick_s"] = t_bare / ticks
    out["mujoco"] = mujoco.__version__
    return out


def bench_report(r: dict) -> str:
    """The table of :func:`bench`'s measurements."""
    us = 1e6
    step = r["mj_step_s"]
    dt = r["timestep_s"]
    bare_rtf = dt / step
    steps = r["trial_sim_s"] / dt
    trial_rtf = r["trial_sim_s"] / r["trial_wall_s"]
    if r["trial_task"] == "hold":
        what = (f"whole trial: 'hold', {r['trial_sim_s']:g} s (stand-in: 'fasten' does "
                "not exist yet)")
    else:
        what = f"whole trial: '{r['trial_task']}', {r['trial_sim_s']:.1f} s simulated"
    rows = [
        [what, f"{trial_rtf:.1f}x real time", f"{bare_rtf:.1f}x real time",
         f"{trial_rtf / bare_rtf:.2f}"],
        ["  the same, per physics step", f"{r['trial_wall_s'] / steps * us:.2f} us",
         f"{step * us:.2f} us", f"{r['trial_wall_s'] / steps / step:.2f}"],
        [f"thread wrench ({r['thread_turns']:.1f} turns engaged, loaded, turning)",
         f"{r['thread_wrench_s'] * us:.2f} us", f"{step * us:.2f} us",
         f"{r['thread_wrench_s'] / step:.2f}"],
    ]
    if "mj_step_no_thread_s" in r:
        s0 = r["mj_step_no_thread_s"]
        rows.append(["  the same wrench beside mj_step without the thread plugin",
                     f"{r['thread_wrench_s'] * us:.2f} us", f"{s0 * us:.2f} us",
                     f"{r['thread_wrench_s'] / s0:.2f}"])
    if "tick_s" in r:
        rows.append(["control tick (adapter read + 4-mode hybrid law)",
                     f"{r['tick_s'] * us:.2f} us", f"{r['tick_mj_step_s'] * us:.2f} us",
                     f"{r['tick_s'] / r['tick_mj_step_s']:.2f}"])
    over = r["runner_tick_s"] - r["bare_tick_s"]
    rows += [
        [f"runner overhead per tick (pose hold vs {r['substeps']} bare steps)",
         f"{over * us:.2f} us", f"{step * us:.2f} us", f"{over / step:.2f}"],
        ["scene build + IK (once per trial)", f"{r['setup_s'] * 1e3:.1f} ms", "", ""],
    ]
    head = (f"screwsim bench: {_cpu()}, {os.cpu_count()} core(s); mujoco {r['mujoco']}; "
            f"one process on one core, best of {r['repeats']}\n"
            f"  scene: the default (paper screw premounted, thread plugin on), timestep "
            f"{dt * 1e3:g} ms, {r['substeps']} physics steps per control tick; a bare mj_step "
            "includes the thread plugin's wrench (one row compares without it); arm held at "
            "the trial's posture\n")
    return head + _table(rows, ["quantity", "value", "bare mj_step", "ratio"])


def _cmd_validate(args) -> int:
    from screwsim import validate

    out = Path(args.out) if args.out else None
    return validate.main(quick=args.quick, out=out)


def _cmd_bench(args) -> int:
    print("screwsim bench: measuring (about 10 s) ...", file=sys.stderr, flush=True)
    print(bench_report(bench(quick=args.quick)))
    return 0


# -- hold (the first command, kept as it was) ---------------------------------------------------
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


# -- parser -----------------------------------------------------------------------------------
def _positive_float(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(x) and x > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return x


def _int_at_least(low: int):
    def parse(text: str) -> int:
        try:
            x = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if x < low:
            raise argparse.ArgumentTypeError(f"must be >= {low}, got {x}")
        return x
    return parse


def _add_config_args(p, *, task: bool = True) -> None:
    if task:
        p.add_argument("--task", help="task name (default: the config's, else 'hold')")
    p.add_argument("--config", metavar="FILE.toml", help="a TrialConfig in TOML (dotted keys "
                   "such as scene.thread_friction, protocol.estimate_error, scene.screw.size)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="change one config key, e.g. --set scene.screw.size=M8 (repeatable)")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``screwsim`` (for docs and tests)."""
    parser = argparse.ArgumentParser(
        prog="screwsim", description="A KUKA iiwa fastening a screw with a manual slotted "
        "screwdriver, in MuJoCo.", epilog="Exit codes: 0 success, 1 the run failed, "
        "2 bad usage or input. 'screwsim COMMAND --help' for each command.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("trial", help="run one trial and print a one-screen summary",
                       description="Run one seeded trial and print a summary: what the seed "
                       "drew, the phases, the outcome and metrics, the speed. Exit 1 if the "
                       "trial failed.")
    p.add_argument("--seed", type=_int_at_least(0), required=True, help="the trial's seed")
    _add_config_args(p)
    p.add_argument("--plot", metavar="PNG", help="save the trial's signals against time")
    p.add_argument("--video", metavar="MP4", help="render an MP4 (off-screen)")
    p.add_argument("--camera", default="closeup", choices=("closeup", "overview"),
                   help="video camera (default: closeup, the screw head)")
    p.add_argument("--fps", type=_positive_float, default=30.0,
                   help="video frames per simulated second (default 30)")
    p.set_defaults(func=_cmd_trial)

    p = sub.add_parser("paper", help="the paper's mounting + driving protocol (and fastening), paper vs ours",
                       description="Run the paper's random trials of the 'mount' and 'drive' "
                       "tasks (IV-B), and as many of 'fasten' (mount, then run to seat), and "
                       "print our results beside the paper's figures and our targets (SPEC). "
                       "Exit 1 if the tasks do not exist.")
    p.add_argument("--trials", type=_int_at_least(1), default=20,
                   help="trials per task (default 20)")
    p.add_argument("--first-seed", type=_int_at_least(0), default=100000,
                   help="the first seed (default 100000: held-out seeds, which no tuning has "
                   "seen; 0-999 are for development)")
    p.add_argument("--workers", type=_int_at_least(1), default=2,
                   help="local processes (default 2)")
    _add_config_args(p, task=False)
    p.set_defaults(func=_cmd_paper)

    p = sub.add_parser("sweep", help="run a sweep file into a Parquet dataset (resumable)",
                       description="Run the trials of a sweep file (grid/zip/random axes "
                       "over config keys, times seeds; format: screwsim.sweep) that its "
                       "dataset does not hold yet. Killed and started again, it goes on "
                       "where it stopped.")
    p.add_argument("config", metavar="CONFIG.toml", help="the sweep file")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="run on this Dask distributed scheduler (overrides the file)")
    p.add_argument("--workers", type=_int_at_least(1),
                   help="local processes (overrides the file; default: the cores)")
    p.add_argument("--out", metavar="DIR", help="the dataset folder (overrides the file)")
    p.add_argument("--dry-run", action="store_true", help="print the points and stop")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser("robustness", help="success rate against sensor faults, pose error and "
                       "friction (curves with 95 %% CIs)",
                       description="The robustness study: the task's success rate against F/T "
                       "noise, bias, latency, head-centre estimate error and thread friction, "
                       "one factor at a time, and with all target faults together; Wilson 95 %% "
                       "intervals; the targets (>= 95 %%) marked. Each trial is a row of a "
                       "Parquet dataset: killed and started again, it goes on where it stopped. "
                       "Exit 1 if a point has no trials.")
    p.add_argument("--trials", type=_int_at_least(1), default=100,
                   help="seeds per point (default 100)")
    p.add_argument("--workers", type=_int_at_least(1), default=2,
                   help="local processes (default 2)")
    p.add_argument("--factors", metavar="A,B", help="factors to vary (default all: noise, bias, "
                   "latency, estimate_error, friction)")
    p.add_argument("--targets", action="store_true",
                   help="only the target points (each alone, all together) and the base")
    p.add_argument("--no-all", action="store_true", help="without the all-together point")
    p.add_argument("--first-seed", type=_int_at_least(0), default=100000,
                   help="first seed (default 100000: held-out seeds; 0-999 for development)")
    p.add_argument("--out", metavar="DIR", default="robustness_results",
                   help="the dataset folder (default robustness_results)")
    p.add_argument("--plot", metavar="PNG", help="save the curves")
    p.add_argument("--csv", metavar="CSV", help="save the table")
    p.add_argument("--report-only", action="store_true",
                   help="run nothing: the table of what the dataset holds")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    _add_config_args(p)
    p.set_defaults(func=_cmd_robustness)

    p = sub.add_parser("bench", help="speed table, each beside a bare mj_step",
                       description="Real-time factor of a whole trial, thread wrench, control "
                       "tick and runner overhead, each beside one bare mj_step of the same "
                       "scene measured in the same run.")
    p.add_argument("--quick", action="store_true", help="fewer repetitions (noisier)")
    p.set_defaults(func=_cmd_bench)

    p = sub.add_parser("validate", help="the screw physics against classical screw mechanics",
                       description="One row per claim: quantity, independent reference, model "
                       "value, error, pass (ISO 16047 torque-tension across mu and sizes, "
                       "mu = 0, speed and timestep independence, self-locking, advance per "
                       "revolution, joint stiffness vs VDI 2230). Exit status 1 if a row fails.")
    p.add_argument("--quick", action="store_true", help="fewer sizes, mu and speeds")
    p.add_argument("--out", default="benchmarks/results/validate.json",
                   help="JSON file for the rows ('' for none)")
    p.set_defaults(func=_cmd_validate)

    p = sub.add_parser("view", help="replay a trial in MuJoCo's viewer (needs a display)",
                       description="Run a trial recording its states and replay them in "
                       "mujoco.viewer from the close-up camera. Exit 1 without a display.")
    p.add_argument("--seed", type=_int_at_least(0), required=True, help="the trial's seed")
    _add_config_args(p)
    p.add_argument("--speed", type=_positive_float, default=1.0,
                   help="playback speed (default 1: simulated real time)")
    p.add_argument("--loop", action="store_true", help="replay until the window is closed")
    p.add_argument("--frames", type=_int_at_least(1), help="stop after this many frames")
    p.set_defaults(func=_cmd_view)

    h = sub.add_parser("hold", help="hold the tool above the screw head and print the F/T "
                       "sensor", description="Hold the tool above the screw head and print "
                       "the F/T sensor.")
    h.add_argument("--seconds", type=_positive_float, default=2.0,
                   help="simulated seconds (default 2)")
    h.add_argument("--plot", metavar="PNG", help="save a plot of the sensor signals")
    h.set_defaults(func=_hold)
    return parser


def main(argv: list[str] | None = None) -> int:
    from .config import ConfigError

    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ConfigError, UsageError) as e:
        print(f"screwsim {args.command}: error: {e}", file=sys.stderr)
        return 2
    except (ValueError, TypeError) as e:  # bad input the API refused (it names the parameter)
        if os.environ.get("SCREWSIM_TRACEBACK"):
            raise
        msg = " ".join(str(e).split())
        print(f"screwsim {args.command}: error: {msg} (SCREWSIM_TRACEBACK=1 shows where)",
              file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"screwsim {args.command}: interrupted", file=sys.stderr)
        return 130
    except OSError as e:  # e.g. an output path that cannot be written
        print(f"screwsim {args.command}: error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
