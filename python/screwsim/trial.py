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

Recorded states (for videos and the viewer, :mod:`screwsim.video`): every task accepts the
option ``record_states`` (an int N >= 1 of control ticks, or None, the default: off). With it,
the task logs its phases every ``gcd(N, its usual log period)`` ticks, keeps its ``signals`` as
without recording (identical arrays) and sets ``TrialResult.states`` to a :class:`TrialStates`:
the full ``qpos`` every N ticks of each phase, its time and the phase's name, built with
:func:`states_from_phases`. Recording never changes the physics.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

import numpy as np

from . import _validate as v
from .scene import SceneConfig, build_scene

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


def draw_setup(seed: int, protocol: ProtocolConfig, scene: SceneConfig) -> TrialSetup:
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
    return TrialSetup(seed=seed, scene=cfg, head_estimate=estimate)


@dataclass
class PhaseRecord:
    """One phase of a trial: its name, when it ran (simulated s) and why it ended."""

    name: str
    t_start: float
    t_end: float
    reason: str
    label: str


@dataclass(frozen=True)
class TrialStates:
    """States recorded during a trial, to replay it (video, viewer).

    Attributes:
        scene: the trial's scene (the seed's head position and drive angle included), to
            rebuild the model the states belong to.
        time: (n,) simulated time of each state (s), non-decreasing.
        qpos: (n, nq) the model's qpos at those times (arm joints, then the screw's free
            joint: position in {w}, quaternion w x y z).
        phase: (n,) name of the phase each state belongs to.
    """

    scene: SceneConfig
    time: np.ndarray
    qpos: np.ndarray
    phase: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.time)


def _qpos_from_log(model, log) -> np.ndarray:
    """(rows, nq) qpos from a phase log's arm joints and ground-truth screw pose."""
    qpos = np.zeros((len(log), model.nq))
    for i in range(7):
        qpos[:, model.joint(f"j{i + 1}").qposadr[0]] = log.q[:, i]
    a = model.joint("screw_free").qposadr[0]
    qpos[:, a:a + 3] = log.screw_position
    qpos[:, a + 3:a + 7] = log.screw_quat
    return qpos


def _log_rows(rows: int, logged_every: int, keep_every: int) -> np.ndarray:
    """Indices of the rows of a log taken every ``logged_every`` ticks that fall on multiples
    of ``keep_every`` ticks, and the last row (the state the phase ended in)."""
    step = keep_every // logged_every
    idx = np.arange(0, rows, step)
    if rows and idx[-1] != rows - 1:
        idx = np.append(idx, rows - 1)
    return idx


def states_from_phases(scene, phases, every: int, logged_every: int) -> TrialStates:
    """The :class:`TrialStates` of a trial from its phases' logs.

    Args:
        scene: the trial's :class:`~screwsim.Scene`.
        phases: (name, :class:`~screwsim.sim.PhaseResult`) pairs in the order they ran.
        every: keep one state every this many control ticks (a multiple of ``logged_every``).
        logged_every: the ``log_every`` the phases ran with.
    """
    times, qpos, names = [], [], []
    for name, res in phases:
        idx = _log_rows(len(res.log), logged_every, every)
        times.append(res.log.time[idx])
        qpos.append(_qpos_from_log(scene.model, res.log)[idx])
        names += [name] * len(idx)
    return TrialStates(scene=scene.config, time=np.concatenate(times),
                       qpos=np.concatenate(qpos), phase=tuple(names))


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
    states: TrialStates | None = None  # with the task option record_states (see the module)

    def row(self) -> dict:
        """The scalar fields and metrics, for one row of a table."""
        out = {"seed": self.seed, "task": self.task, "success": self.success,
               "failure": self.failure, "sim_time_s": self.sim_time_s,
               "wall_time_s": self.wall_time_s}
        out.update(self.metrics)
        return out


def _task_hold(setup: TrialSetup, *, duration: float = 0.5,
               record_states: int | None = None) -> TrialResult:
    """Hold the tool 20 mm above the estimated head centre and read the F/T sensor."""
    from . import _core
    from .kinematics import solve_ik, tool_down
    from .sim import Simulation

    t0 = time.perf_counter()
    scene = build_scene(setup.scene)
    sim = Simulation(scene)
    p = setup.head_estimate + [0.0, 0.0, 0.02]
    R = tool_down(tilt=scene.config.tilt)
    sim.reset(solve_ik(scene.model, p, R))
    signal_every = 10
    log_every = signal_every
    if record_states is not None:
        record_states = v.integer("record_states", record_states, low=1)
        log_every = math.gcd(signal_every, record_states)
    res = sim.run(_core.PoseHoldController(p_ref=p, R_ref=R), duration=duration,
                  log_every=log_every)
    log = res.log
    if log_every != signal_every:  # the signals as logged every 10 ticks
        log = type(log)(log.data[_log_rows(len(log), log_every, signal_every)])
    F = log.F_ext_A
    states = None if record_states is None else \
        states_from_phases(scene, [("hold", res)], record_states, log_every)
    return TrialResult(
        seed=setup.seed, task="hold", success=not res.diverged,
        failure="diverged" if res.diverged else None, sim_time_s=res.t_end,
        wall_time_s=time.perf_counter() - t0,
        phases=[PhaseRecord("hold", res.t_start, res.t_end, res.reason, res.label)],
        metrics={"tip_drift_m": float(np.linalg.norm(log.p_WP - p, axis=1).max()),
                 "force_norm_max_n": float(np.linalg.norm(F[:, :3], axis=1).max())},
        signals={"time": log.time, "wrench": F, "tip_position": log.p_WP, "q": log.q},
        states=states,
    )


TASKS["hold"] = _task_hold


def run_trial(*, seed: int, task: str = "hold", protocol: ProtocolConfig | None = None,
              scene: SceneConfig | None = None, **task_options) -> TrialResult:
    """Run one seeded trial of ``task`` and return its :class:`TrialResult`.

    Args:
        seed: the trial's seed (an int >= 0): same seed and config, identical result.
        task: one of ``screwsim.trial.TASKS``.
        protocol: how the trial is randomized (:class:`ProtocolConfig`).
        scene: the scene's fixed parameters (:class:`~screwsim.SceneConfig`); the protocol
            overrides its head position and drive angle.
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
    setup = draw_setup(seed, protocol, scene)
    return TASKS[task](setup, **task_options)


def _run_row(args) -> dict:
    seed, task, protocol, scene, options = args
    return run_trial(seed=seed, task=task, protocol=protocol, scene=scene, **options).row()


def run_trials(seeds: Iterable[int], *, task: str = "hold", workers: int = 1,
               protocol: ProtocolConfig | None = None, scene: SceneConfig | None = None,
               progress: bool = False, **task_options):
    """Run one trial per seed, on ``workers`` local processes; a ``pandas.DataFrame`` with one
    row per trial (:meth:`TrialResult.row`), in the order of ``seeds``. Deterministic per seed
    whatever the number of workers."""
    import pandas as pd

    seeds = [v.integer("seed", s, low=0) for s in seeds]
    workers = v.integer("workers", workers, low=1, high=256)
    jobs = [(s, task, protocol, scene, task_options) for s in seeds]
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
