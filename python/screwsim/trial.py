"""Trials: one randomized, seeded run of a task in a fresh scene, and many of them in parallel.

    result = screwsim.run_trial(seed=3, task="hold")
    table = screwsim.run_trials(range(20), task="hold", workers=2)

The trial protocol (SPEC "Trial protocol", paper IV-B): the screw head centre is uniform in a
cube (default 0.05 m, centred at (0.3, 0, 0.4) m in the robot base frame), the drive direction
uniform in [0, 2 pi), and the skill is given a head-centre estimate with an error uniform in a
disc (default radius 1 mm) in the head plane. Everything random comes from one
``numpy.random.Generator`` seeded by ``seed``: same seed and config, same trial.

Tasks: ``"hold"`` (hold the tool above the estimated head and read the F/T sensor; a smoke
test of the whole stack). The skills add ``"mount"``, ``"drive"`` and ``"fasten"``.

Sensor faults (:class:`screwsim.sensor.SensorConfig`, ``sensor=``) are seeded by the trial's
seed too. Determinism contract: same seed and configs, bit-identical signals whatever the
process or the number of workers; :meth:`TrialResult.digest` (the ``digest`` column of
:func:`run_trials`) is a hash of everything but the wall time, to compare runs.
"""

from __future__ import annotations

import hashlib
import math
import struct
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

import numpy as np

from . import _validate as v
from .scene import SceneConfig, build_scene
from .sensor import SensorConfig

TASKS: dict[str, Callable] = {}


@dataclass(frozen=True)
class ProtocolConfig:
    """How a trial is randomized (SI units).

    Attributes:
        head_center: centre of the cube the head centre is drawn from, {w} (m).
        cube_size: edge of that cube (m), >= 0 (0: always at ``head_center``).
        drive_angle: None to draw the slot direction uniformly in [0, 2 pi), else fixed (rad).
        estimate_error: radius of the disc, in the head plane, from which the error of the
            head-centre estimate is drawn uniformly (m), >= 0.
    """

    head_center: tuple[float, float, float] = (0.3, 0.0, 0.4)
    cube_size: float = 0.05
    drive_angle: float | None = None
    estimate_error: float = 1.0e-3

    def __post_init__(self):
        object.__setattr__(self, "head_center",
                           tuple(v.vector("head_center", self.head_center, 3)))
        v.real("cube_size", self.cube_size, low=0.0, high=0.2)
        if self.drive_angle is not None:
            v.real("drive_angle", self.drive_angle)
        v.real("estimate_error", self.estimate_error, low=0.0, high=0.01)


@dataclass(frozen=True)
class TrialSetup:
    """What one seed draws: the scene's truth and what the skill is told."""

    seed: int
    scene: SceneConfig
    head_estimate: np.ndarray  # (3,) estimated head centre (top face) in {w}, m
    sensor: SensorConfig | None = None  # sensor faults (None: perfect sensors), seeded by seed

    def apply_sensor(self, sim) -> None:
        """Give ``sim`` this trial's sensor model (nothing if there is none)."""
        if self.sensor is not None and self.sensor.enabled:
            sim.set_sensor_model(self.sensor, seed=self.seed)


def draw_setup(seed: int, protocol: ProtocolConfig, scene: SceneConfig,
               sensor: SensorConfig | None = None) -> TrialSetup:
    """The random part of a trial, from ``seed`` alone (deterministic)."""
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    c = np.array(protocol.head_center)
    head = c + rng.uniform(-0.5, 0.5, 3) * protocol.cube_size
    angle = rng.uniform(0.0, 2 * math.pi) if protocol.drive_angle is None \
        else protocol.drive_angle
    r = protocol.estimate_error * math.sqrt(rng.uniform())
    a = rng.uniform(0.0, 2 * math.pi)
    estimate = head + [r * math.cos(a), r * math.sin(a), 0.0]
    cfg = scene.replace(head_position=tuple(head), drive_angle=float(angle))
    return TrialSetup(seed=seed, scene=cfg, head_estimate=estimate, sensor=sensor)


@dataclass
class PhaseRecord:
    """One phase of a trial: its name, when it ran (simulated s) and why it ended."""

    name: str
    t_start: float
    t_end: float
    reason: str
    label: str


@dataclass
class TrialResult:
    """Outcome of one trial.

    Scalar fields become the columns of :func:`run_trials`' table (:meth:`row`). ``signals``
    holds decimated time series (arrays with a common first dimension, see each task), and
    ``phases`` the phase log. ``failure`` is None on success, else a label such as
    ``"slip_off"``, ``"joint_limit"``, ``"search_exhausted"``, ``"cam_out"``, ``"jam"``,
    ``"timeout"`` or ``"diverged"``.
    """

    seed: int
    task: str
    success: bool
    failure: str | None
    sim_time_s: float
    wall_time_s: float
    phases: list[PhaseRecord] = field(default_factory=list)
    metrics: dict[str, float] = field(default_factory=dict)
    signals: dict[str, np.ndarray] = field(default_factory=dict)

    def row(self) -> dict:
        """The scalar fields and metrics, for one row of a table, and the :meth:`digest`."""
        out = {"seed": self.seed, "task": self.task, "success": self.success,
               "failure": self.failure, "sim_time_s": self.sim_time_s,
               "wall_time_s": self.wall_time_s}
        out.update(self.metrics)
        out["digest"] = self.digest()
        return out

    def digest(self) -> str:
        """A hash (32 hex digits) of everything in the result but the wall time: the seed,
        task, outcome, phases, metrics and the bytes of every signal. Equal digests mean
        bit-identical results."""
        h = hashlib.sha256()

        def put(x) -> None:
            if isinstance(x, float):
                h.update(b"f" + struct.pack("<d", x))
            else:
                b = repr(x).encode()
                h.update(b"r" + struct.pack("<q", len(b)) + b)

        for x in (self.seed, self.task, self.success, self.failure, float(self.sim_time_s)):
            put(x)
        for p in self.phases:
            for x in (p.name, float(p.t_start), float(p.t_end), p.reason, p.label):
                put(x)
        for k in sorted(self.metrics):
            put(k)
            put(float(self.metrics[k]))
        h.update(signals_digest(self.signals).encode())
        return h.hexdigest()[:32]


def signals_digest(signals: dict[str, np.ndarray]) -> str:
    """A hash (64 hex digits) of named arrays: names, dtypes, shapes and bytes, in name order."""
    h = hashlib.sha256()
    for k in sorted(signals):
        a = np.ascontiguousarray(signals[k])
        meta = f"{k}|{a.dtype.str}|{a.shape}".encode()
        h.update(struct.pack("<q", len(meta)) + meta)
        h.update(a.tobytes())
    return h.hexdigest()


def _task_hold(setup: TrialSetup, *, duration: float = 0.5, inject=None) -> TrialResult:
    """Hold the tool 20 mm above the estimated head centre and read the F/T sensor.

    ``inject``: None, or a function ``inject(sim, setup)`` called once the simulation is reset,
    before the phase: fault injection for robustness tests (force sources, model changes). It
    must be picklable (a module-level function) for :func:`run_trials` with workers > 1.

    Signals: ``time`` (n,), ``wrench`` (n, 6) rho_a as the controller saw it, ``wrench_true``
    (n, 6) with a perfect sensor, ``tip_position`` (n, 3) true, ``q`` (n, 7) as measured.
    Metrics use the truth.
    """
    from . import _core
    from .kinematics import solve_ik, tool_down
    from .sim import Simulation

    t0 = time.perf_counter()
    scene = build_scene(setup.scene)
    sim = Simulation(scene)
    p = setup.head_estimate + [0.0, 0.0, 0.02]
    R = tool_down(tilt=scene.config.tilt)
    sim.reset(solve_ik(scene.model, p, R))
    setup.apply_sensor(sim)
    if inject is not None:
        inject(sim, setup)
    res = sim.run(_core.PoseHoldController(p_ref=p, R_ref=R), duration=duration, log_every=10)
    log = res.log
    F = log.F_ext_A_true
    return TrialResult(
        seed=setup.seed, task="hold", success=not res.diverged,
        failure="diverged" if res.diverged else None, sim_time_s=res.t_end,
        wall_time_s=time.perf_counter() - t0,
        phases=[PhaseRecord("hold", res.t_start, res.t_end, res.reason, res.label)],
        metrics={"tip_drift_m": float(np.linalg.norm(log.p_WP_true - p, axis=1).max()),
                 "force_norm_max_n": float(np.linalg.norm(F[:, :3], axis=1).max())},
        signals={"time": log.time, "wrench": log.F_ext_A, "wrench_true": F,
                 "tip_position": log.p_WP_true, "q": log.q},
    )


TASKS["hold"] = _task_hold


def run_trial(*, seed: int, task: str = "hold", protocol: ProtocolConfig | None = None,
              scene: SceneConfig | None = None, sensor: SensorConfig | None = None,
              **task_options) -> TrialResult:
    """Run one seeded trial of ``task`` and return its :class:`TrialResult`.

    Args:
        seed: the trial's seed (an int >= 0): same seed and config, identical result.
        task: one of ``screwsim.trial.TASKS``.
        protocol: how the trial is randomized (:class:`ProtocolConfig`).
        scene: the scene's fixed parameters (:class:`~screwsim.SceneConfig`); the protocol
            overrides its head position and drive angle.
        sensor: sensor faults (:class:`~screwsim.sensor.SensorConfig`), seeded by ``seed``;
            None (default): perfect sensors, the paper protocol.
        **task_options: passed to the task.
    """
    seed = v.integer("seed", seed, low=0)
    if task not in TASKS:
        raise ValueError(f"task must be one of {sorted(TASKS)}, got {task!r}")
    protocol = ProtocolConfig() if protocol is None else protocol
    scene = SceneConfig() if scene is None else scene
    if not isinstance(protocol, ProtocolConfig):
        raise TypeError(f"protocol must be a ProtocolConfig, got {type(protocol).__name__}")
    if not isinstance(scene, SceneConfig):
        raise TypeError(f"scene must be a SceneConfig, got {type(scene).__name__}")
    if sensor is not None and not isinstance(sensor, SensorConfig):
        raise TypeError(f"sensor must be a SensorConfig or None, got {type(sensor).__name__}")
    setup = draw_setup(seed, protocol, scene, sensor)
    return TASKS[task](setup, **task_options)


def _run_row(args) -> dict:
    seed, task, protocol, scene, sensor, options = args
    return run_trial(seed=seed, task=task, protocol=protocol, scene=scene, sensor=sensor,
                     **options).row()


def run_trials(seeds: Iterable[int], *, task: str = "hold", workers: int = 1,
               protocol: ProtocolConfig | None = None, scene: SceneConfig | None = None,
               sensor: SensorConfig | None = None, progress: bool = False, **task_options):
    """Run one trial per seed, on ``workers`` local processes; a ``pandas.DataFrame`` with one
    row per trial (:meth:`TrialResult.row`, with its ``digest``), in the order of ``seeds``.
    Deterministic per seed whatever the number of workers. ``protocol``, ``scene``, ``sensor``
    and ``task_options`` as for :func:`run_trial` (picklable, for workers > 1). A trial that
    diverges is a row with ``failure="diverged"``; the sweep carries on."""
    import pandas as pd

    seeds = [v.integer("seed", s, low=0) for s in seeds]
    workers = v.integer("workers", workers, low=1, high=256)
    jobs = [(s, task, protocol, scene, sensor, task_options) for s in seeds]
    if workers == 1 or len(jobs) <= 1:
        rows = []
        for i, j in enumerate(jobs):
            rows.append(_run_row(j))
            if progress:
                print(f"\rtrials {i + 1}/{len(jobs)}", end="", flush=True)
    else:
        import concurrent.futures as cf
        import multiprocessing as mp

        ctx = mp.get_context("spawn")
        rows = [None] * len(jobs)
        with cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
            futures = {pool.submit(_run_row, j): i for i, j in enumerate(jobs)}
            for n, f in enumerate(cf.as_completed(futures)):
                rows[futures[f]] = f.result()
                if progress:
                    print(f"\rtrials {n + 1}/{len(jobs)}", end="", flush=True)
    if progress:
        print()
    return pd.DataFrame(rows)
