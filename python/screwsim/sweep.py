"""Parameter sweeps: a grid or random design over any config key, times seeds, on local
processes or a Dask cluster, each finished trial appended to a Parquet dataset.

    spec = load_sweep("friction.toml")
    report = run_sweep(spec)                 # resumes: trials already in spec.out are skipped
    table = load_results(spec.out)           # one row per trial

A sweep file (TOML)::

    [trial]                          # the base TrialConfig: keys of screwsim.config
    task = "hold"
    options.duration = 0.2

    [sweep]
    seeds = 10                       # 10 -> 0..9; or [3, 7]; or {start = 100, count = 10}
    out = "friction_results"         # the dataset (a folder), relative to this file
    workers = 2                      # local processes (default: the number of cores)
    # scheduler = "tcp://HOST:8786"  # a Dask distributed scheduler instead

    [sweep.grid]                     # every combination of these values
    scene.thread_friction = [0.1, 0.15, 0.2]

    [[sweep.zip]]                    # values that vary together (one point per index)
    scene.screw.size = ["M8", "M10"]
    scene.tool.blade_thickness = [1.6e-3, 2.0e-3]

    [sweep.random]                   # `samples` random points (crossed with the grid)
    samples = 20
    seed = 0
    protocol.estimate_error = {uniform = [0.0, 2e-3]}   # also loguniform, choice, integers

The trials are the product grid x zips x random samples x seeds. Each has a key, a hash of
its full config and seed (:func:`screwsim.config.trial_key`): same key, same row.

Dataset layout (``out/``): Parquet files of rows, each written whole by the one process that
drives the sweep (write to ``.tmp-*``, fsync, rename: a killed sweep leaves whole files only,
and readers skip dot files). Every batch of trials that finish together is one file; when a
sweep completes, its files are compacted into one. :func:`load_results` reads them all and
drops repeated keys (left only if a kill hits a compaction between its write and its
deletes). A file that cannot be read (truncated, empty, not Parquet: a disk fault or a hand
edit; the writer never leaves one) is moved to ``out/quarantine/`` by the writers, which hold
the dataset's lock (:func:`run_sweep`, :func:`compact`), so its trials run again; the readers
(:func:`finished_keys`, :func:`load_results`) skip it and change nothing. Either way a
:class:`CorruptResultWarning` names it, and :attr:`SweepReport.quarantined` lists the files a
sweep moved. Columns: ``trial_id``, ``config_id`` (hash of the config without the seed),
``seed``, the config's :meth:`~screwsim.config.TrialConfig.to_dict` keys, ``setup.*`` (what
the seed drew), the outcome (:meth:`TrialResult.row`: success, failure, sim_time_s,
wall_time_s, the task's metrics) and ``screwsim_version``. The key does not include the code
version: after changing the code, sweep into a new folder.
"""

from __future__ import annotations

import contextlib
import dataclasses
import itertools
import math
import os
import sys
import time
import uuid
import warnings
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import _workers
from .config import ConfigError, TrialConfig, read_toml, run_config, trial_key
from .trial import draw_setup

__all__ = ["CorruptResultWarning", "SweepReport", "SweepSpec", "Trial", "load_results",
           "load_sweep", "run_sweep"]

DISTRIBUTIONS = ("uniform", "loguniform", "choice", "integers")
_SWEEP_KEYS = ("seeds", "out", "workers", "scheduler", "grid", "zip", "random")


@dataclass(frozen=True)
class Trial:
    """One trial of a sweep: its key, config and seed."""

    key: str
    config: TrialConfig
    seed: int


@dataclass(frozen=True)
class SweepSpec:
    """A sweep: a base config, the axes, the seeds and where the rows go.

    Attributes:
        base: the config every point starts from.
        grid: dotted key -> values; every combination is a point.
        zips: groups of dotted keys -> equally long value lists, varied together.
        random: dotted key -> distribution ``{"uniform": [lo, hi]}``, ``{"loguniform": [lo,
            hi]}``, ``{"choice": [...]}`` or ``{"integers": [lo, hi]}`` (inclusive).
        samples: how many random points (0 without ``random``).
        random_seed: seed of the random design (the points, not the trials).
        seeds: the trial seeds, crossed with every point (at least one).
        out: the Parquet dataset folder.
        workers: local processes (when ``scheduler`` is None).
        scheduler: a Dask scheduler address (``tcp://HOST:PORT``) or None.
    """

    base: TrialConfig = field(default_factory=TrialConfig)
    grid: Mapping[str, tuple] = field(default_factory=dict)
    zips: tuple[Mapping[str, tuple], ...] = ()
    random: Mapping[str, Mapping] = field(default_factory=dict)
    samples: int = 0
    random_seed: int = 0
    seeds: tuple[int, ...] = (0,)
    out: Path = Path("sweep_results")
    workers: int = field(default_factory=lambda: os.cpu_count() or 1)
    scheduler: str | None = None

    def __post_init__(self):
        object.__setattr__(self, "out", Path(self.out))
        if not isinstance(self.base, TrialConfig):
            raise ConfigError("trial must be a TrialConfig", key="trial")
        _check_int("sweep.workers", self.workers, 1, 1024)
        _check_int("sweep.random.samples", self.samples, 0, 10_000_000)
        if self.scheduler is not None and not isinstance(self.scheduler, str):
            raise ConfigError(f"sweep.scheduler must be a string such as 'tcp://HOST:8786', "
                              f"got {type(self.scheduler).__name__}", key="sweep.scheduler")
        if self.random and not self.samples:
            raise ConfigError("sweep.random.samples must be >= 1 when random axes are given",
                              key="sweep.random.samples")
        for key, values in self.grid.items():
            _check_values(f"sweep.grid.{key}", values)
        for i, group in enumerate(self.zips):
            lengths = {k: _check_values(f"sweep.zip[{i}].{k}", v) for k, v in group.items()}
            if len(set(lengths.values())) > 1:
                raise ConfigError(f"sweep.zip[{i}]: the lists must be equally long, got "
                                  f"{lengths}", key=f"sweep.zip[{i}]")
        for key, dist in self.random.items():
            _check_distribution(f"sweep.random.{key}", dist)
        axes = [*self.grid, *(k for g in self.zips for k in g), *self.random]
        repeated = sorted({k for k in axes if axes.count(k) > 1})
        if repeated:
            raise ConfigError(f"sweep: {repeated[0]} is swept twice", key=repeated[0])
        seeds = tuple(self.seeds)
        if not seeds:
            raise ConfigError("sweep.seeds must not be empty: give a count >= 1, a list of "
                              "seeds, or {start = S, count = N}", key="sweep.seeds")
        for s in seeds:
            _check_int("sweep.seeds", s, 0, None)
        if len(set(seeds)) != len(seeds):
            raise ConfigError("sweep.seeds must not repeat a seed", key="sweep.seeds")
        object.__setattr__(self, "seeds", seeds)
        # validate every point now, before anything runs
        self.points()

    def points(self) -> list[tuple[dict, TrialConfig]]:
        """The design: (changes, config) per point, in a fixed order."""
        grid_keys = list(self.grid)
        blocks: list[list[dict]] = [[dict(zip(grid_keys, combo))
                                     for combo in itertools.product(*self.grid.values())]]
        for group in self.zips:
            n = len(next(iter(group.values())))
            blocks.append([{k: v[i] for k, v in group.items()} for i in range(n)])
        if self.random:
            blocks.append(self._random_points())
        out = []
        for parts in itertools.product(*blocks):
            changes = {k: v for part in parts for k, v in part.items()}
            try:
                cfg = self.base.with_changes(changes)
            except ConfigError as e:
                where = ", ".join(f"{k} = {v!r}" for k, v in changes.items())
                raise ConfigError(f"{e} (sweep point {where})", key=e.key) from None
            out.append((changes, cfg))
        return out

    def _random_points(self) -> list[dict]:
        rng = np.random.default_rng(np.random.SeedSequence(self.random_seed))
        pts = []
        for _ in range(self.samples):
            p = {}
            for key in sorted(self.random):
                (kind, arg), = self.random[key].items()
                if kind == "uniform":
                    p[key] = float(rng.uniform(arg[0], arg[1]))
                elif kind == "loguniform":
                    p[key] = float(math.exp(rng.uniform(math.log(arg[0]), math.log(arg[1]))))
                elif kind == "integers":
                    p[key] = int(rng.integers(arg[0], arg[1], endpoint=True))
                else:
                    p[key] = arg[int(rng.integers(len(arg)))]
            pts.append(p)
        return pts

    def trials(self) -> list[Trial]:
        """Every trial: each point with each seed."""
        return [Trial(trial_key(cfg, s), cfg, s) for _, cfg in self.points() for s in self.seeds]

    def replace(self, **changes) -> SweepSpec:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)


def _check_int(key, value, low, high):
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(f"{key} must be an integer, got {type(value).__name__}", key=key)
    if value < low or (high is not None and value > high):
        raise ConfigError(f"{key} must be an integer in [{low}, {high or 'inf'}], got {value}",
                          key=key)


def _check_values(key, values) -> int:
    if not isinstance(values, list | tuple) or not values:
        raise ConfigError(f"{key} must be a non-empty list of values", key=key)
    return len(values)


def _check_distribution(key, dist):
    if not (isinstance(dist, Mapping) and len(dist) == 1 and next(iter(dist)) in DISTRIBUTIONS):
        raise ConfigError(f"{key} must be one of {{uniform = [lo, hi]}}, {{loguniform = "
                          f"[lo, hi]}}, {{choice = [...]}}, {{integers = [lo, hi]}}", key=key)
    (kind, arg), = dist.items()
    if not isinstance(arg, list | tuple) or not arg:
        raise ConfigError(f"{key}.{kind} must be a non-empty list", key=key)
    if kind == "choice":
        return
    ok = len(arg) == 2 and all(isinstance(a, int | float) and not isinstance(a, bool)
                               and math.isfinite(a) for a in arg) and arg[0] <= arg[1]
    if kind == "loguniform":
        ok = ok and arg[0] > 0
    if kind == "integers":
        ok = ok and all(isinstance(a, int) for a in arg)
    if not ok:
        raise ConfigError(f"{key}.{kind} must be [lo, hi] with lo <= hi"
                          + (", both > 0" if kind == "loguniform" else "")
                          + (", integers" if kind == "integers" else ""), key=key)


def _flatten_axes(table: Mapping, where: str, *, leaves_are_distributions: bool = False) -> dict:
    """Flatten a table of axes; under ``random`` a one-key table naming a distribution is a
    value, not a sub-table."""
    out = {}
    for k, v in table.items():
        # under random, {name = [args]} is a distribution (an unknown name is reported later)
        leaf = leaves_are_distributions and isinstance(v, Mapping) and len(v) == 1 and (
            next(iter(v)) in DISTRIBUTIONS or isinstance(next(iter(v.values())), list))
        if isinstance(v, Mapping) and not leaf:
            for kk, vv in _flatten_axes(v, where, leaves_are_distributions=
                                        leaves_are_distributions).items():
                out[f"{k}.{kk}"] = vv
        else:
            out[k] = v
    return out


def load_sweep(path: str | Path, **overrides) -> SweepSpec:
    """Read a sweep file (format: this module's docstring). ``overrides``: fields of
    :class:`SweepSpec` to set instead of the file's (e.g. ``scheduler=``, ``out=``).

    Raises:
        ConfigError: the file is unreadable or malformed, or a key or value is bad (the
            message names it).
    """
    path = Path(path)
    data = read_toml(path)
    unknown = set(data) - {"trial", "sweep"}
    if unknown:
        k = min(unknown)
        raise ConfigError(f"unknown key {k} at the top level of a sweep file; valid: trial, "
                          f"sweep", key=k)
    trial = data.get("trial", {})
    sweep = data.get("sweep", {})
    for name, tab in (("trial", trial), ("sweep", sweep)):
        if not isinstance(tab, Mapping):
            raise ConfigError(f"{name} must be a table", key=name)
    bad = set(sweep) - set(_SWEEP_KEYS)
    if bad:
        k = min(bad)
        raise ConfigError(f"unknown key sweep.{k}; valid keys of sweep: "
                          f"{', '.join(_SWEEP_KEYS)}", key=f"sweep.{k}")
    base = TrialConfig.from_dict(trial)
    kwargs: dict = {"base": base}
    seeds = sweep.get("seeds", 1)
    if isinstance(seeds, Mapping):
        extra = set(seeds) - {"start", "count"}
        if extra or "count" not in seeds:
            raise ConfigError("sweep.seeds must be a count, a list, or {start = S, count = N}",
                              key="sweep.seeds")
        _check_int("sweep.seeds.start", seeds.get("start", 0), 0, None)
        _check_int("sweep.seeds.count", seeds["count"], 1, None)
        kwargs["seeds"] = tuple(range(seeds.get("start", 0), seeds.get("start", 0)
                                      + seeds["count"]))
    elif isinstance(seeds, list):
        kwargs["seeds"] = tuple(seeds)
    else:
        _check_int("sweep.seeds", seeds, 1, None)
        kwargs["seeds"] = tuple(range(seeds))
    out = sweep.get("out", f"{path.stem}_results")
    if not isinstance(out, str):
        raise ConfigError(f"sweep.out must be a string, got {type(out).__name__}",
                          key="sweep.out")
    kwargs["out"] = path.parent / out
    if "workers" in sweep:
        kwargs["workers"] = sweep["workers"]
    if "scheduler" in sweep:
        kwargs["scheduler"] = sweep["scheduler"]
    grid = sweep.get("grid", {})
    if not isinstance(grid, Mapping):
        raise ConfigError("sweep.grid must be a table of key = [values]", key="sweep.grid")
    kwargs["grid"] = {k: tuple(_as_list(f"sweep.grid.{k}", v))
                      for k, v in _flatten_axes(grid, "grid").items()}
    zips = sweep.get("zip", [])
    if isinstance(zips, Mapping):
        zips = [zips]
    if not isinstance(zips, list) or not all(isinstance(z, Mapping) for z in zips):
        raise ConfigError("sweep.zip must be tables ([[sweep.zip]])", key="sweep.zip")
    kwargs["zips"] = tuple({k: tuple(_as_list(f"sweep.zip[{i}].{k}", v))
                            for k, v in _flatten_axes(z, "zip").items()}
                           for i, z in enumerate(zips))
    rnd = dict(sweep.get("random", {}))
    if rnd:
        kwargs["samples"] = rnd.pop("samples", 0)
        kwargs["random_seed"] = rnd.pop("seed", 0)
        _check_int("sweep.random.seed", kwargs["random_seed"], 0, None)
        kwargs["random"] = _flatten_axes(rnd, "random", leaves_are_distributions=True)
    kwargs.update({k: v for k, v in overrides.items() if v is not None})
    return SweepSpec(**kwargs)


def _as_list(key, v):
    if not isinstance(v, list):
        raise ConfigError(f"{key} must be a list of values, got {type(v).__name__}", key=key)
    return v


# -- one trial -> one row ---------------------------------------------------------------------
def trial_row(config: TrialConfig, seed: int) -> dict:
    """Run one trial and return its row (the dataset's columns, in a fixed order)."""
    from . import __version__

    key = trial_key(config, seed)
    setup = draw_setup(seed, config.protocol, config.scene)
    result = run_config(config, seed=seed)
    outcome = {k: v for k, v in result.row().items() if k not in ("seed", "task")}
    head = np.asarray(setup.scene.head_position)
    row = {"trial_id": key, "config_id": config.key(), "seed": int(seed), **config.to_dict(),
           "setup.head_position.x": float(head[0]), "setup.head_position.y": float(head[1]),
           "setup.head_position.z": float(head[2]),
           "setup.drive_angle": float(setup.scene.drive_angle),
           "setup.estimate_error": float(np.linalg.norm(setup.head_estimate - head)),
           **outcome, "screwsim_version": __version__}
    return row


def _run_trial_task(trial: Trial) -> dict:
    return trial_row(trial.config, trial.seed)


# -- the dataset ------------------------------------------------------------------------------
def _data_files(path: Path) -> list[Path]:
    return sorted(p for p in path.glob("*.parquet") if not p.name.startswith((".", "_")))


def _to_table(rows: list[dict]):
    """Rows -> a pyarrow Table, each column's type fixed by its values (a column whose values
    are all None is stored as a string column of nulls unless the config says float)."""
    import pyarrow as pa

    names: list[str] = []
    for r in rows:
        for k in r:
            if k not in names:
                names.append(k)
    cols = {}
    for n in names:
        # a missing value is None; pandas (a compaction reads the files back) writes NaN
        vals = [None if _is_nan(v) else v for v in (r.get(n) for r in rows)]
        present = [v for v in vals if v is not None]
        if present and all(isinstance(v, bool | np.bool_) for v in present):
            typ = pa.bool_()
        elif present and all(isinstance(v, int | np.integer) and not isinstance(v, bool)
                             for v in present):
            typ = pa.int64()
        elif present and all(isinstance(v, int | float | np.number) and not isinstance(v, bool)
                             for v in present):
            typ = pa.float64()
            vals = [None if v is None else float(v) for v in vals]
        elif not present and (n.startswith(("protocol.", "scene.", "options.", "setup."))):
            typ = pa.float64()  # optional numeric config fields (None = default)
        else:
            typ = pa.string()
            vals = [None if v is None else str(v) for v in vals]
        cols[n] = pa.array(vals, type=typ)
    return pa.table(cols)


def _is_nan(v) -> bool:
    return isinstance(v, float | np.floating) and math.isnan(v)


def _fsync_dir(path: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _write_atomic(path: Path, rows: list[dict], prefix: str = "trials") -> Path:
    """Write rows as one new Parquet file, all or nothing (tmp file, fsync, rename)."""
    import pyarrow.parquet as pq

    name = f"{prefix}-{time.time_ns():020d}-{uuid.uuid4().hex[:8]}.parquet"
    tmp = path / f".tmp-{name}"
    pq.write_table(_to_table(rows), tmp)
    with open(tmp, "rb") as f:
        os.fsync(f.fileno())
    final = path / name
    os.replace(tmp, final)
    _fsync_dir(path)
    return final


class CorruptResultWarning(UserWarning):
    """A file of a sweep's dataset could not be read: skipped, or moved to ``quarantine/``."""


QUARANTINE = "quarantine"  # the dataset's sub-folder for the files that could not be read


def _read_tables(path: Path, columns: list[str] | None = None):
    """Read every data file of the dataset at ``path``: ([(file, table)], [(file, why)]), the
    second list for the files that are not readable Parquet tables with a ``trial_id``
    column. A file missing or forbidden is an error (OSError), not a bad file: a compaction
    may have just deleted it, and moving it would not help."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    tables, bad = [], []
    for f in _data_files(path) if path.is_dir() else []:
        try:
            table = pq.read_table(f, columns=columns)
            if "trial_id" not in table.column_names:
                raise ValueError("no trial_id column")
        except (FileNotFoundError, PermissionError):
            raise
        except (pa.ArrowException, OSError, ValueError) as e:
            why = (str(e).strip().splitlines() or [type(e).__name__])[0]
            # pyarrow's message repeats the path the warning starts with
            bad.append((f, why.removeprefix(f"Could not open Parquet input source '{f}': ")))
            continue
        tables.append((f, table))
    return tables, bad


def _skip(bad) -> None:
    for f, why in bad:
        warnings.warn(f"{f}: not a readable result file ({why}); skipped (a sweep on this "
                      f"dataset moves it to {QUARANTINE}/ and runs its trials again)",
                      CorruptResultWarning, stacklevel=3)


def _quarantine(bad) -> list[Path]:
    """Move the bad files to their dataset's ``quarantine/`` (the caller holds the lock)."""
    moved = []
    for f, why in bad:
        folder = f.parent / QUARANTINE
        folder.mkdir(exist_ok=True)
        dest = folder / f.name
        n = 1
        while dest.exists():  # a name quarantined before (a file copied back in by hand)
            dest, n = folder / f"{f.name}.{n}", n + 1
        os.replace(f, dest)
        _fsync_dir(f.parent)
        warnings.warn(f"{f}: not a readable result file ({why}); moved to {dest}, its trials "
                      f"run again", CorruptResultWarning, stacklevel=3)
        moved.append(dest)
    return moved


def finished_keys(path: str | Path) -> set[str]:
    """The keys of the trials stored in the dataset at ``path`` (empty if there is none).

    A file that cannot be read is skipped with a :class:`CorruptResultWarning` (its trials
    are not finished); the dataset is not changed."""
    tables, bad = _read_tables(Path(path), ["trial_id"])
    _skip(bad)
    return {k for _, t in tables for k in t.column("trial_id").to_pylist()}


def load_results(path: str | Path):
    """The dataset at ``path`` as a ``pandas.DataFrame``, one row per trial (repeated keys
    dropped), sorted by ``config_id`` then ``seed``.

    A file that cannot be read is skipped with a :class:`CorruptResultWarning`; the dataset
    is not changed (a sweep on it moves the file to ``quarantine/`` and reruns its trials)."""
    tables, bad = _read_tables(Path(path))
    _skip(bad)
    return _frame(tables)


def _frame(tables):
    import pandas as pd

    frames = [t.to_pandas() for _, t in tables]
    frames = [f for f in frames if len(f)]
    if not frames:
        return pd.DataFrame()
    df = pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0]
    df = df.drop_duplicates("trial_id", keep="first")
    return df.sort_values(["config_id", "seed"], kind="stable").reset_index(drop=True)


def compact(path: str | Path) -> Path | None:
    """Merge the dataset's files into one (written atomically before the old ones go).

    A writer: call it only while no sweep writes to the dataset (:func:`run_sweep` calls it
    under the dataset's lock). A file that cannot be read is moved to ``quarantine/`` with a
    :class:`CorruptResultWarning`, never deleted."""
    path = Path(path)
    tables, bad = _read_tables(path)
    _quarantine(bad)
    if len(tables) <= 1:
        return tables[0][0] if tables else None
    merged = _write_atomic(path, _frame(tables).to_dict("records"), prefix="compacted")
    for f, _ in tables:
        f.unlink()
    _fsync_dir(path)
    return merged


@contextlib.contextmanager
def _lock(path: Path) -> Iterator[None]:
    """One sweep at a time per dataset (an flock: the OS releases it if the process dies)."""
    import fcntl

    fd = os.open(path / ".lock", os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise RuntimeError(f"another sweep is writing to {path} (its lock is held)") from None
        yield
    finally:
        os.close(fd)


# -- running ----------------------------------------------------------------------------------
@dataclass
class SweepReport:
    """What :func:`run_sweep` did.

    Attributes:
        out: the dataset folder.
        total: trials in the sweep.
        skipped: already in the dataset at the start (resumed).
        ran: run and stored now.
        errors: (trial key, seed, message) of the trials whose task raised (not stored: a
            later run retries them).
        quarantined: the dataset's files that could not be read, as moved to
            ``out/quarantine/`` (their trials were not skipped: they ran again).
        wall_time_s: wall time of this run.
    """

    out: Path
    total: int
    skipped: int
    ran: int = 0
    errors: list[tuple[str, int, str]] = field(default_factory=list)
    quarantined: list[Path] = field(default_factory=list)
    wall_time_s: float = 0.0

    @property
    def complete(self) -> bool:
        return self.skipped + self.ran == self.total


def run_sweep(spec: SweepSpec, *, progress: bool | None = None, client=None) -> SweepReport:
    """Run the trials of ``spec`` that its dataset does not hold yet; append each finished
    batch to it; compact it when the sweep is complete.

    A file of the dataset that cannot be read is moved to ``out/quarantine/`` (listed in
    :attr:`SweepReport.quarantined`, with a :class:`CorruptResultWarning`) and its trials run
    again. With local worker processes (``spec.workers`` > 1), call it from a script under
    ``if __name__ == "__main__":``: each worker imports the script again.

    Args:
        spec: the sweep.
        progress: show a tqdm bar (None: when stderr is a terminal).
        client: a ``distributed.Client`` to use (default: ``spec.scheduler``'s, or local
            processes).

    Raises:
        RuntimeError: another sweep holds the dataset's lock; a worker process died (the
            message says the likely cause); or, in a worker importing a script, the script
            calls this at its top level without the ``__main__`` guard.
    """
    t0 = time.perf_counter()
    local_workers = client is None and spec.scheduler is None and spec.workers > 1
    if local_workers:
        _workers.guard_main("run_sweep")  # before the lock: a worker would find it held
    out = spec.out
    out.mkdir(parents=True, exist_ok=True)
    with _lock(out):
        for stale in out.glob(".tmp-*"):
            stale.unlink()  # a write a kill interrupted: the file was never renamed
        # every file read whole, not only trial_id: one kept here load_results can read too
        tables, bad = _read_tables(out)
        quarantined = _quarantine(bad)
        done = {k for _, t in tables for k in t.column("trial_id").to_pylist()}
        del tables
        trials = spec.trials()
        todo = [t for t in trials if t.key not in done]
        report = SweepReport(out=out, total=len(trials), skipped=len(trials) - len(todo),
                             quarantined=quarantined)
        bar = _bar(len(trials), report.skipped, progress)
        try:
            if todo:
                if local_workers:
                    batches = _run_local(todo, spec.workers)
                elif client is not None or spec.scheduler is not None:
                    batches = _run_dask(todo, client, spec.scheduler)
                else:
                    batches = _run_inline(todo)
                for rows, errors in batches:
                    if rows:
                        _write_atomic(out, rows)
                        report.ran += len(rows)
                    report.errors += errors
                    bar.update(len(rows) + len(errors))
        finally:
            bar.close()
        if report.complete:
            compact(out)
    report.wall_time_s = time.perf_counter() - t0
    return report


def _bar(total, initial, progress):
    disable = (not sys.stderr.isatty()) if progress is None else not progress
    if disable:  # tqdm.auto warns in a notebook without ipywidgets even when disabled
        from tqdm.std import tqdm
    else:
        from tqdm.auto import tqdm
    return tqdm(total=total, initial=initial, unit="trial", desc="sweep", disable=disable,
                dynamic_ncols=True)


def _error(trial: Trial, e: BaseException) -> tuple[str, int, str]:
    return (trial.key, trial.seed, f"{type(e).__name__}: {e}")


def _run_inline(todo):
    for t in todo:
        try:
            yield [_run_trial_task(t)], []
        except Exception as e:  # noqa: BLE001  (a task that raises: report it, keep sweeping)
            yield [], [_error(t, e)]


def _run_local(todo, workers):
    """Local processes (spawned: each imports screwsim afresh; they die with this one), a
    bounded queue in flight. A worker that dies ends the sweep with an error that says why
    it likely did; the rows finished before are stored (a rerun resumes)."""
    import concurrent.futures as cf
    from concurrent.futures.process import BrokenProcessPool

    pending = iter(todo)
    with _workers.process_pool(workers) as pool:
        running = {}
        broken = None
        try:
            for t in itertools.islice(pending, 2 * workers):
                running[pool.submit(_run_trial_task, t)] = t
            while running and broken is None:
                finished, _ = cf.wait(running, return_when=cf.FIRST_COMPLETED)
                rows, errors = [], []
                for f in finished:
                    t = running.pop(f)
                    try:
                        rows.append(f.result())
                    except BrokenProcessPool as e:  # every trial in flight is lost
                        broken = e
                    except Exception as e:  # noqa: BLE001  (reported, the sweep goes on)
                        errors.append(_error(t, e))
                    nxt = next(pending, None) if broken is None else None
                    if nxt is not None:
                        running[pool.submit(_run_trial_task, nxt)] = nxt
                yield rows, errors
        except BrokenProcessPool as e:  # from submit: the pool broke between two waits
            broken = e
        finally:
            for f in running:
                f.cancel()
        if broken is not None:
            raise _workers.explain_broken_pool(broken, "run_sweep") from broken


def _run_dask(todo, client, scheduler):
    """On a Dask distributed cluster: one task per trial, rows written as they arrive."""
    from distributed import Client, as_completed

    own = client is None
    if own:
        client = Client(scheduler, timeout="30s")
    try:
        futures = {client.submit(_run_trial_task, t, key=f"screwsim-trial-{t.key}",
                                 pure=False): t for t in todo}
        for batch in as_completed(futures).batches():
            rows, errors = [], []
            for f in batch:
                try:
                    rows.append(f.result())
                except Exception as e:  # noqa: BLE001  (reported, the sweep goes on)
                    errors.append(_error(futures[f], e))
            yield rows, errors
    finally:
        if own:
            client.close()
