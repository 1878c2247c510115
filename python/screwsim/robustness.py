"""The robustness study: success rate of a task (``"fasten"`` by default) against sensor faults,
pose error and friction, one factor at a time and all the target faults together.

    study = RobustnessStudy(trials=20)               # the design (validated)
    report = study.run(out="robustness_results")     # a sweep per factor; resumable
    table = study.table(out)                         # one row per point: rate, Wilson 95 % CI
    fig = plot_robustness(table)                     # the curves

or ``screwsim robustness --trials 100``. Every trial is one row of a Parquet dataset written by
:mod:`screwsim.sweep` (killed and started again, the study goes on where it stopped; the
points a study shares, such as the perfect-sensor baseline, run once). The factors and their
values are those of the robustness issue; the base is the default protocol (the camera-grade
estimate: a 6 mm disc in the head plane and +-1 mm in height); the targets: >= 95 % success
with F/T noise sigma = 0.05 N, bias 0.1 N and latency 5 ms, each alone and all three together,
and with the estimate exactly 7 mm off.

Along the estimate-error factor the in-plane error is *exactly* the factor's value, in a
direction drawn per seed (``protocol.estimate_error_shape = "circle"``): a disc of that radius
would test mostly smaller errors. A bias is the same on the three force axes (a norm of
sqrt(3) x the value). The skill zeroes the F/T sensor on the free tool before contact, as one
does with a real sensor; drift after that is not in the study (see :class:`SensorConfig`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .config import ConfigError, TrialConfig
from .sweep import SweepReport, SweepSpec, load_results, run_sweep

__all__ = ["FACTORS", "TARGETS", "TARGET_RATE", "TARGET_TRIALS", "TOGETHER", "Factor",
           "RobustnessStudy", "plot_robustness", "report", "wilson"]


@dataclass(frozen=True)
class Factor:
    """One axis of the study: a config key, its values, and how to show them."""

    name: str
    key: str
    values: tuple
    label: str
    unit: str = ""
    scale: float = 1.0   # displayed value = value x scale
    extra: tuple = ()    # (key, value) pairs set with every value of the factor

    def show(self, value) -> str:
        x = value * self.scale
        text = f"{x:g}"
        return f"{text} {self.unit}".strip()


FACTORS: dict[str, Factor] = {f.name: f for f in (
    Factor("noise", "sensor.force_noise", (0.0, 0.01, 0.03, 0.05, 0.1), "F/T force noise sigma",
           "N"),
    Factor("bias", "sensor.force_bias", (0.0, 0.1, 0.3), "F/T force bias (each axis)", "N"),
    Factor("latency", "sensor.latency", (0.0, 0.002, 0.005, 0.010), "F/T latency", "ms", 1e3),
    Factor("estimate_error", "protocol.estimate_error", (3e-3, 6e-3, 7e-3, 9e-3, 12e-3),
           "head-centre estimate error (exact, in the plane)", "mm", 1e3,
           extra=(("protocol.estimate_error_shape", "circle"),)),
    Factor("friction", "scene.thread_friction", (0.1, 0.2, 0.3, 0.4), "thread friction mu"),
)}

# the issues' target points: each alone, and the sensor faults all together
TARGETS: dict[str, float] = {"noise": 0.05, "bias": 0.1, "latency": 0.005,
                             "estimate_error": 7e-3}
TOGETHER: tuple[str, ...] = ("noise", "bias", "latency")
TARGET_RATE = 0.95
TARGET_TRIALS = 100  # the least trials per point for a target to count as met


def wilson(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (default 95 %); (nan, nan) for n = 0."""
    if n == 0:
        return (math.nan, math.nan)
    p = successes / n
    d = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / d
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, centre - half), min(1.0, centre + half))


def _base_config(task: str) -> TrialConfig:
    # the default protocol: the camera-grade estimate (6 mm disc, +-1 mm in height)
    return TrialConfig.from_dict({"task": task})


@dataclass(frozen=True)
class RobustnessStudy:
    """The design of a robustness study.

    Attributes:
        trials: seeds per point (``first_seed`` .. ``first_seed + trials - 1``; the same seeds
            at every point, so points are compared on the same screws).
        factors: names in :data:`FACTORS` to vary one at a time (others at the base).
        together: also run the point with the :data:`TOGETHER` target faults at once.
        targets_only: only the target points (each alone, all together) and the base.
        task: the task whose success is counted.
        first_seed: the first seed.
        workers: local processes.
        base: the config every point starts from (default: the task's defaults, the
            camera-grade estimate).
    """

    trials: int = 100
    factors: tuple[str, ...] = tuple(FACTORS)
    together: bool = True
    targets_only: bool = False
    task: str = "fasten"
    first_seed: int = 0
    workers: int = 2
    base: TrialConfig | None = field(default=None, compare=False)

    def __post_init__(self):
        if isinstance(self.trials, bool) or not isinstance(self.trials, int) or self.trials < 1:
            raise ValueError(f"trials must be an integer >= 1, got {self.trials!r}")
        if isinstance(self.first_seed, bool) or not isinstance(self.first_seed, int) \
                or self.first_seed < 0:
            raise ValueError(f"first_seed must be an integer >= 0, got {self.first_seed!r}")
        if isinstance(self.workers, bool) or not isinstance(self.workers, int) \
                or self.workers < 1:
            raise ValueError(f"workers must be an integer >= 1, got {self.workers!r}")
        factors = (self.factors,) if isinstance(self.factors, str) else tuple(self.factors)
        unknown = [f for f in factors if f not in FACTORS]
        if unknown:
            raise ValueError(f"factors: unknown {unknown[0]!r}; valid: {', '.join(FACTORS)}")
        object.__setattr__(self, "factors", factors)
        if self.base is None:
            object.__setattr__(self, "base", _base_config(self.task))
        elif not isinstance(self.base, TrialConfig):
            raise TypeError(f"base must be a TrialConfig, got {type(self.base).__name__}")
        self.points()  # every config valid before anything runs

    # -- the design --------------------------------------------------------------------------
    def points(self) -> list[tuple[str, object, TrialConfig]]:
        """(factor name, value, config) per point, in order; the all-together point is
        ``("all", None, config)``."""
        out = []
        for name in self.factors:
            f = FACTORS[name]
            values = (TARGETS[name],) if self.targets_only and name in TARGETS else f.values
            if self.targets_only and name not in TARGETS:
                continue
            for val in values:
                out.append((name, val, self._config({f.key: val, **dict(f.extra)})))
        if self.targets_only:
            out.insert(0, ("base", None, self.base))
        if self.together:
            out.append(("all", None, self._config(
                {FACTORS[n].key: TARGETS[n] for n in TOGETHER})))
        return out

    def _config(self, changes: Mapping) -> TrialConfig:
        try:
            return self.base.with_changes(changes)
        except ConfigError as e:
            raise ConfigError(f"robustness point {dict(changes)}: {e}", key=e.key) from None

    @property
    def seeds(self) -> tuple[int, ...]:
        return tuple(range(self.first_seed, self.first_seed + self.trials))

    def sweeps(self, out: str | Path) -> list[SweepSpec]:
        """The study as sweeps into one dataset ``out``: one per distinct point (points that
        are the same config, such as zero noise and zero bias, run once)."""
        specs = []
        seen = set()
        for name, _val, cfg in self.points():
            if cfg.key() in seen:
                continue
            seen.add(cfg.key())
            specs.append(SweepSpec(base=cfg, seeds=self.seeds, out=Path(out),
                                   workers=self.workers))
        return specs

    # -- running -----------------------------------------------------------------------------
    def run(self, out: str | Path = "robustness_results", *, progress: bool | None = None,
            client=None) -> list[SweepReport]:
        """Run every trial that the dataset ``out`` does not hold yet (a point at a time)."""
        reports = []
        for spec in self.sweeps(out):
            reports.append(run_sweep(spec, progress=progress, client=client))
        return reports

    def table(self, out: str | Path):
        """One row per point from the dataset ``out`` (all seeds it holds for that point;
        rows are matched by the exact config, so a dataset made from another base shows
        n = 0):
        factor, value, shown value, n, successes, rate, Wilson 95 % CI, the failures
        (label: count), median mount time, whether it is a target point and meets 95 %
        (with at least 100 trials)."""
        import pandas as pd

        df = load_results(out)
        rows = []
        for name, val, cfg in self.points():
            sub = df[df["config_id"] == cfg.key()] if len(df) else df
            n = len(sub)
            k = int(sub["success"].sum()) if n else 0
            lo, hi = wilson(k, n)
            fails = sub.loc[~sub["success"].astype(bool), "failure"].value_counts() if n else {}
            target = name == "all" or (name in TARGETS and val == TARGETS[name])
            shown = ("all targets together" if name == "all" else
                     "base" if name == "base" else FACTORS[name].show(val))
            rows.append({
                "factor": name, "value": val, "shown": shown, "n": n, "successes": k,
                "rate": k / n if n else math.nan, "ci_low": lo, "ci_high": hi,
                "failures": ", ".join(f"{lab} {c}" for lab, c in dict(fails).items()),
                "mount_time_s": float(sub["mount_time_s"].median())
                if n and "mount_time_s" in sub else math.nan,
                "target": target,
                "meets_target": bool(target and n >= TARGET_TRIALS and k / n >= TARGET_RATE),
            })
        return pd.DataFrame(rows)


def report(table) -> str:
    """The study's table as text (one line per point)."""
    lines = [f"{'factor':<16}{'value':<22}{'n':>5}{'success':>10}{'95 % CI':>17}  failures"]
    for r in table.itertuples():
        rate = "-" if r.n == 0 else f"{100 * r.rate:5.1f} %"
        ci = "-" if r.n == 0 else f"[{100 * r.ci_low:4.1f}, {100 * r.ci_high:5.1f}] %"
        mark = ""
        if r.target and r.n < TARGET_TRIALS:
            mark = f"  target point (a test needs >= {TARGET_TRIALS} trials)"
        elif r.target:
            mark = "  target met" if r.meets_target else "  TARGET MISSED (>= 95 %)"
        lines.append(f"{r.factor:<16}{r.shown:<22}{r.n:>5}{rate:>10}{ci:>17}  "
                     f"{r.failures or '-'}{mark}")
    return "\n".join(lines)


def plot_robustness(table, *, title: str | None = None):
    """Success rate with its Wilson 95 % interval against each factor (one panel per
    factor; the all-targets point and the 95 % target drawn on each). Returns the figure."""
    import matplotlib.pyplot as plt

    names = [n for n in dict.fromkeys(table["factor"]) if n in FACTORS]
    together = table[table["factor"] == "all"]
    ncol = min(3, max(1, len(names)))
    nrow = max(1, math.ceil(len(names) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.2 * nrow), squeeze=False)
    for ax in axes.flat[len(names):]:
        ax.set_visible(False)
    for ax, name in zip(axes.flat, names):
        f = FACTORS[name]
        t = table[(table["factor"] == name) & (table["n"] > 0)]
        x = np.asarray(t["value"], float) * f.scale
        y = 100 * np.asarray(t["rate"], float)
        err = np.vstack([y - 100 * t["ci_low"], 100 * t["ci_high"] - y])
        ax.errorbar(x, y, yerr=err, marker="o", capsize=3, label="success (95 % CI)")
        if name in TARGETS:
            ax.axvline(TARGETS[name] * f.scale, color="0.6", ls=":", label="target point")
        if len(together) and together["n"].iloc[0] > 0:
            r = together.iloc[0]
            ax.axhline(100 * r.rate, color="C3", lw=1, ls="--",
                       label=f"all targets together ({100 * r.rate:.0f} %)")
        ax.axhline(100 * TARGET_RATE, color="C2", lw=1, label="95 % target")
        ax.set_xlabel(f"{f.label}" + (f" ({f.unit})" if f.unit else ""))
        ax.set_ylabel("success (%)")
        ax.set_ylim(min(50.0, float(np.nanmin(y - err[0])) - 5 if len(y) else 50.0), 102)
        ax.grid(alpha=0.3)
    if names:
        axes.flat[0].legend(fontsize=7, loc="lower left")
    n = int(table["n"].max()) if len(table) else 0
    fig.suptitle(title or f"robustness: success rate per point (up to {n} trials each)")
    fig.tight_layout()
    return fig

