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

Sensor faults (:class:`screwsim.sensor.SensorConfig`, ``sensor=``) are seeded by the trial's
seed too. Determinism contract: same seed and configs, bit-identical signals whatever the
process or the number of workers; :meth:`TrialResult.digest` (the ``digest`` column of
:func:`run_trials`) is a hash of everything but the wall time, to compare runs.
"""

from __future__ import annotations

import collections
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


#: The iiwa14's shoulder (joint 2's axis) in the base frame {w} (m), and the farthest a head
#: may be from it: the arm's 0.82 m from shoulder to flange plus the 0.30 m tool, rounded up.
#: Inside that the tool-down postures reach roughly 0.3-0.6 m in front of the base at heights
#: 0.3-0.5 m (the default workspace's neighbourhood); a head the arm cannot reach in the
#: task's start posture stops the trial with a ValueError naming ``head_center``.
SHOULDER = (0.0, 0.0, 0.36)
REACH = 1.2


@dataclass(frozen=True)
class ProtocolConfig:
    """How a trial is randomized (SI units; SPEC "Trial protocol").

    The robot is told a head-centre estimate as a camera gives it: off by a 3-D error, drawn
    in the head plane (``estimate_error``, ``estimate_error_shape``) and along the screw axis
    (``estimate_error_z``). The default (6 mm disc, +-1 mm) is about 0.75 of the paper head's
    radius, so the force-guided search really runs; up to 20 mm the estimate is often off the
    head, and the robot must find the head by touch first.

    Attributes:
        head_center: centre of the cube the head centre is drawn from, {w} (m).
        cube_size: edge of that cube (m), in [0, 0.2] (0: always at ``head_center``).
        drive_angle: None to draw the slot direction uniformly in [0, 2 pi), else fixed (rad).
        estimate_error: in-plane radius of the estimate's error (m), in [0, 0.02].
        estimate_error_shape: ``"disc"`` (default: uniform over that disc) or ``"circle"`` (an
            error of exactly ``estimate_error``, in a direction drawn per seed: the worst case
            for that bound).
        estimate_error_z: the estimate's height error is uniform in +- this (m), in [0, 5e-3].
        estimate_offset: None to draw the estimate's in-plane error as above, else a fixed
            error (dx, dy) in {w} (m), within 0.02 m, e.g. to put the touchdown at a chosen
            place on the head (the height error is still drawn).
        hole_phase: None to draw the tapped hole's thread phase uniformly in [0, 2 pi) (so the
            premount gap, and with it the substrate's height, says nothing about the slot's
            angle), else fixed (rad; ``SceneConfig.hole_phase``).
    """

    head_center: tuple[float, float, float] = (0.3, 0.0, 0.4)
    cube_size: float = 0.05
    drive_angle: float | None = None
    estimate_error: float = 6.0e-3
    estimate_offset: tuple[float, float] | None = None
    estimate_error_shape: str = "disc"
    estimate_error_z: float = 1.0e-3
    hole_phase: float | None = None

    def __post_init__(self):
        object.__setattr__(self, "head_center",
                           tuple(float(x) for x in v.vector("head_center", self.head_center, 3)))
        v.real("cube_size", self.cube_size, low=0.0, high=0.2)
        far = math.dist(self.head_center, SHOULDER) + self.cube_size * math.sqrt(3) / 2
        if far > REACH:
            raise ValueError(
                f"head_center must keep the cube of heads within {REACH} m of the arm's "
                f"shoulder {SHOULDER} m (its reach with the tool), got {list(self.head_center)} "
                f"with cube_size {self.cube_size}: the farthest head is {far:.3f} m away")
        if self.drive_angle is not None:
            v.real("drive_angle", self.drive_angle, low=-1e3, high=1e3)
        if self.hole_phase is not None:
            v.real("hole_phase", self.hole_phase, low=-1e3, high=1e3)
        v.real("estimate_error", self.estimate_error, low=0.0, high=0.02)
        v.real("estimate_error_z", self.estimate_error_z, low=0.0, high=5e-3)
        if self.estimate_error_shape not in ("disc", "circle"):
            raise ValueError(f"estimate_error_shape must be 'disc' or 'circle', got "
                             f"{self.estimate_error_shape!r}")
        if self.estimate_offset is not None:
            off = v.vector("estimate_offset", self.estimate_offset, 2)
            if np.hypot(*off) > 0.02:
                raise ValueError(f"estimate_offset must be within 0.02 m, got {off.tolist()}")
            object.__setattr__(self, "estimate_offset", tuple(off))


@dataclass(frozen=True)
class TrialSetup:
    """What one seed draws: the scene's truth (``scene``: for the simulator and the scoring)
    and what the robot is told (``head_estimate`` and the error bounds: :meth:`knowledge`)."""

    seed: int
    scene: SceneConfig
    head_estimate: np.ndarray  # (3,) estimated head centre (top face) in {w}, m
    error_bound: float         # the in-plane error bound the robot is told (m)
    height_error: float = 0.0  # the height error bound the robot is told (m)
    sensor: SensorConfig | None = None  # sensor faults (None: perfect sensors), seeded by seed

    def apply_sensor(self, sim) -> None:
        """Give ``sim`` this trial's sensor model (nothing if there is none)."""
        if self.sensor is not None and self.sensor.enabled:
            sim.set_sensor_model(self.sensor, seed=self.seed)

    def knowledge(self):
        """What the robot knows (:class:`~screwsim.skills.Knowledge`): the estimate, its error
        bounds, and the part's nominal drawing (the screw, the tool, the substrate's plane
        placed from the estimate by the nominal head height and premount gap). The one place
        a skill's knowledge is made; nothing in it comes from the simulated truth (the true
        head pose, slot angle, hole phase or actual gap)."""
        from .skills import Knowledge

        cfg = self.scene
        axis = np.array([0.0, 0.0, 1.0])  # the substrate's normal, from the fixture's drawing
        below = cfg.screw.head_height + cfg.premount_gap  # nominal: the gap as requested
        return Knowledge(head_estimate=self.head_estimate, axis=axis, screw=cfg.screw,
                         tool=cfg.tool, substrate=self.head_estimate - below * axis,
                         error_bound=self.error_bound, height_error=self.height_error,
                         substrate_error=self.height_error + cfg.screw.pitch / 2)


def _start_posture(setup: TrialSetup, model, p, R, **kw) -> np.ndarray:
    """:func:`~screwsim.kinematics.solve_ik` for a task's start posture; a head the arm cannot
    reach that way is a ValueError naming ``head_center``."""
    from .kinematics import solve_ik

    try:
        return solve_ik(model, p, R, **kw)
    except ValueError as e:
        head = np.round(setup.scene.head_position, 4).tolist()
        raise ValueError(
            f"head_center: the head drawn for seed {setup.seed} at {head} m is out of the "
            f"arm's reach in the task's start posture ({e}); move protocol.head_center or "
            f"shrink protocol.cube_size") from None


def draw_setup(seed: int, protocol: ProtocolConfig, scene: SceneConfig,
               sensor: SensorConfig | None = None) -> TrialSetup:
    """The random part of a trial, from ``seed`` alone (deterministic): the head's position,
    the slot's angle, the hole's thread phase, and the estimate's 3-D error."""
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    c = np.array(protocol.head_center)
    head = c + rng.uniform(-0.5, 0.5, 3) * protocol.cube_size
    angle = rng.uniform(0.0, 2 * math.pi)
    phase = rng.uniform(0.0, 2 * math.pi)
    u, a, w = rng.uniform(), rng.uniform(0.0, 2 * math.pi), rng.uniform(-1.0, 1.0)
    if protocol.drive_angle is not None:
        angle = protocol.drive_angle
    if protocol.hole_phase is not None:
        phase = protocol.hole_phase
    r = protocol.estimate_error * (math.sqrt(u) if protocol.estimate_error_shape == "disc"
                                   else 1.0)
    dz = protocol.estimate_error_z * w
    if protocol.estimate_offset is None:
        estimate = head + [r * math.cos(a), r * math.sin(a), dz]
        bound = protocol.estimate_error
    else:
        estimate = head + [*protocol.estimate_offset, dz]
        bound = float(np.hypot(*protocol.estimate_offset))
    cfg = scene.replace(head_position=tuple(head), drive_angle=float(angle),
                        hole_phase=float(phase))
    return TrialSetup(seed=seed, scene=cfg, head_estimate=estimate, error_bound=bound,
                      height_error=protocol.estimate_error_z, sensor=sensor)


@dataclass
class PhaseRecord:
    """One phase of a trial: its name, when it ran (simulated s) and why it ended; ``detail``
    says more where there is more to say, e.g. which divergence criterion ended it
    ("contact between geoms 'blade' and 'head_half_p' penetrates 1.1 mm (limit 1 mm)").
    (Not part of :meth:`TrialResult.digest` or the table rows.)"""

    name: str
    t_start: float
    t_end: float
    reason: str
    label: str
    detail: str = ""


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


def _states_from_recorder(scene, rec, every: int | None) -> TrialStates | None:
    """The :class:`TrialStates` of a skill's trial from its recorder's decimated rows: about one
    state every ``every`` control ticks (None: no states)."""
    if every is None:
        return None
    from .sim import PhaseLog

    every = v.integer("record_states", every, low=1)
    step = max(1, round(every / rec.decimation))
    times, qpos, names = [], [], []
    for chunk, i in rec._chunks:
        idx = _log_rows(len(chunk), 1, step)
        lg = PhaseLog(chunk[idx])
        times.append(lg.time)
        qpos.append(_qpos_from_log(scene.model, lg))
        names += [rec.phases[i].name] * len(idx)
    return TrialStates(scene=scene.config, time=np.concatenate(times),
                       qpos=np.concatenate(qpos), phase=tuple(names))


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
            x = self.metrics[k]
            put(float(x) if isinstance(x, float | int | np.floating | np.integer)
                and not isinstance(x, bool | np.bool_) else x)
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


def _check_inject(inject) -> None:
    _inject_option("inject", inject)


# ---- task options: one schema per task, checked before the trial starts ----------------------

#: The longest trial a task option may ask for (simulated s): a fastening takes ~20-60 s; the
#: logs of an hour at 1 kHz (decimated 10x) take ~200 MB.
MAX_TRIAL_TIME = 3600.0


def _inject_option(name, value):
    if value is not None and not callable(value):
        raise TypeError(f"{name} must be None or a callable (a fault-injection hook), got "
                        f"{type(value).__name__}")
    return value


def _params_option(cls_name: str):
    def check(name, value):
        from . import skills

        return v.instance(name, value, getattr(skills, cls_name))
    return check


def _record_every(name, value):
    return v.integer(name, value, low=1, high=1000)


def _record_states(name, value):
    return v.optional_integer(name, value, low=1, high=1_000_000)


def _trial_time(name, value):
    return v.real(name, value, low=0.0, low_open=True, high=MAX_TRIAL_TIME)


#: Per task, its keyword options and their checks: ``check(name, value)`` returns the value
#: (normalized) or raises ValueError / TypeError naming the option and its allowed range. A
#: task registered in TASKS without an entry here has its signature's names checked only.
TASK_OPTIONS: dict[str, dict[str, Callable]] = {
    "hold": {"duration": _trial_time, "inject": _inject_option,
             "record_states": _record_states},
    "mount": {"params": _params_option("MountParams"), "record_every": _record_every,
              "record_states": _record_states},
    "drive": {"iterations": lambda n, x: v.integer(n, x, low=1, high=100),
              "to_seat": v.boolean, "params": _params_option("DriveParams"),
              "record_every": _record_every, "record_states": _record_states,
              "inject": _inject_option},
    "fasten": {"mount_params": _params_option("MountParams"),
               "drive_params": _params_option("DriveParams"), "record_every": _record_every,
               "time_limit": _trial_time, "record_states": _record_states},
}


def task_parameters(task: str) -> tuple[dict, bool]:
    """The keyword options ``task`` takes (name -> ``inspect.Parameter``, from its function's
    signature, the setup argument left out) and whether it takes any other (``**kwargs``)."""
    import inspect

    params = list(inspect.signature(TASKS[task]).parameters.values())[1:]
    named = {p.name: p for p in params if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)}
    return named, any(p.kind == p.VAR_KEYWORD for p in params)


def task_option_names(task: str) -> list[str]:
    """The named keyword options ``task`` takes (:func:`task_parameters`)."""
    return list(task_parameters(task)[0])


def check_task(task) -> str:
    """``task`` if it names a registered task, else a TypeError / ValueError."""
    if not isinstance(task, str):
        raise TypeError(f"task must be a string, one of {sorted(TASKS)}; got "
                        f"{type(task).__name__}")
    if task not in TASKS:
        import difflib

        close = difflib.get_close_matches(task, sorted(TASKS), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ValueError(f"task must be one of {sorted(TASKS)}, got {task!r}{hint}")
    return task


def check_task_options(task: str, options: dict) -> dict:
    """The options of a trial of ``task``, checked against its schema (:data:`TASK_OPTIONS`)
    before anything runs: unknown names are refused with a "did you mean", values out of
    range or of the wrong type raise ValueError / TypeError naming the option."""
    check_task(task)
    names, takes_any = task_parameters(task)
    schema = TASK_OPTIONS.get(task, {})
    out = {}
    for name, value in options.items():
        if name not in names and not takes_any:  # (a **kwargs task checks its own)
            raise v.unknown(f"task {task!r}", name, names)
        out[name] = schema[name](name, value) if name in schema else value
    return out


def check_sensor(sensor, scene: SceneConfig):
    """``sensor`` (a SensorConfig or None) checked against the scene it runs in: its latency
    must be a whole number of the scene's control periods."""
    v.instance("sensor", sensor, SensorConfig)
    if sensor is not None:
        try:
            sensor.latency_ticks(scene.control_period)
        except ValueError:
            raise ValueError(f"sensor.latency must be a whole number of control periods "
                             f"(scene.control_period = {scene.control_period} s), got "
                             f"{sensor.latency}") from None
    return sensor


def _task_hold(setup: TrialSetup, *, duration: float = 0.5, inject=None,
               record_states: int | None = None) -> TrialResult:
    """Hold the tool 20 mm above the estimated head centre and read the F/T sensor.

    ``inject``: None, or a function ``inject(sim, setup)`` called once the simulation is reset,
    before the phase: fault injection for robustness tests (force sources, model changes). It
    must be picklable (a module-level function) for :func:`run_trials` with workers > 1.

    Signals: ``time`` (n,), ``wrench`` (n, 6) rho_a as the controller saw it, ``wrench_true``
    (n, 6) with a perfect sensor, ``tip_position`` (n, 3) true, ``q`` (n, 7) as measured.
    Metrics use the truth.
    """
    from . import _core
    from .kinematics import tool_down
    from .sim import Simulation

    _check_inject(inject)
    t0 = time.perf_counter()
    scene = build_scene(setup.scene)
    sim = Simulation(scene)
    p = setup.head_estimate + [0.0, 0.0, 0.02]
    R = tool_down(tilt=scene.config.tilt)
    sim.reset(_start_posture(setup, scene.model, p, R))
    setup.apply_sensor(sim)
    if inject is not None:
        inject(sim, setup)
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
    F = log.F_ext_A_true
    states = None if record_states is None else \
        states_from_phases(scene, [("hold", res)], record_states, log_every)
    return TrialResult(
        seed=setup.seed, task="hold", success=not res.diverged,
        failure="diverged" if res.diverged else None, sim_time_s=res.t_end,
        wall_time_s=time.perf_counter() - t0,
        phases=[PhaseRecord("hold", res.t_start, res.t_end, res.reason, res.label, res.detail)],
        metrics={"tip_drift_m": float(np.linalg.norm(log.p_WP_true - p, axis=1).max()),
                 "force_norm_max_n": float(np.linalg.norm(F[:, :3], axis=1).max())},
        signals={"time": log.time, "wrench": log.F_ext_A, "wrench_true": F,
                 "tip_position": log.p_WP_true, "q": log.q},
        states=states,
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
    protocol, scene, sensor, task_options = _check_trial(task, protocol, scene, sensor,
                                                         task_options)
    setup = draw_setup(seed, protocol, scene, sensor)
    return TASKS[task](setup, **task_options)


def _check_trial(task, protocol, scene, sensor, options):
    """Everything of a trial but its seed, checked before it runs (defaults filled in)."""
    check_task(task)
    protocol = ProtocolConfig() if protocol is None else \
        v.instance("protocol", protocol, ProtocolConfig, optional=False)
    scene = SceneConfig() if scene is None else \
        v.instance("scene", scene, SceneConfig, optional=False)
    sensor = check_sensor(sensor, scene)
    return protocol, scene, sensor, check_task_options(task, options)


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
    diverges is a row with ``failure="diverged"``; the sweep carries on. Everything is
    checked before the first trial starts (seeds distinct ints >= 0, the task and its options).

    With ``workers > 1`` the trials run in spawned processes, which import the calling script
    again: in a script, call it under ``if __name__ == "__main__":`` (without the guard it
    raises a RuntimeError that says so). The workers die with this process, even killed."""
    import pandas as pd

    if isinstance(seeds, str | bytes) or not isinstance(seeds, Iterable):
        raise TypeError(f"seeds must be an iterable of ints >= 0 (e.g. range(20)), got "
                        f"{type(seeds).__name__}")
    seeds = [v.integer("seed", s, low=0) for s in seeds]
    dup = sorted(s for s, n in collections.Counter(seeds).items() if n > 1)
    if dup:
        raise ValueError(f"seeds must be distinct (a seed is one trial), got repeated {dup[:10]}")
    workers = v.integer("workers", workers, low=1, high=256)
    v.boolean("progress", progress)
    protocol, scene, sensor, task_options = _check_trial(task, protocol, scene, sensor,
                                                         task_options)
    jobs = [(s, task, protocol, scene, sensor, task_options) for s in seeds]
    if workers == 1 or len(jobs) <= 1:
        rows = []
        for i, j in enumerate(jobs):
            rows.append(_run_row(j))
            if progress:
                print(f"\rtrials {i + 1}/{len(jobs)}", end="", flush=True)
    else:
        import concurrent.futures as cf
        from concurrent.futures.process import BrokenProcessPool

        from . import _workers

        _workers.guard_main("run_trials")  # in a worker re-importing an unguarded script
        rows = [None] * len(jobs)
        with _workers.process_pool(workers) as pool:  # its workers die with this process
            try:
                futures = {pool.submit(_run_row, j): i for i, j in enumerate(jobs)}
                for n, f in enumerate(cf.as_completed(futures)):
                    rows[futures[f]] = f.result()
                    if progress:
                        print(f"\rtrials {n + 1}/{len(jobs)}", end="", flush=True)
            except BrokenProcessPool as e:
                raise _workers.explain_broken_pool(e, "run_trials") from e
    if progress:
        print()
    return pd.DataFrame(rows)


# ---- the mounting task ----------------------------------------------------------------------

def _true_screw_pose(signals: dict, i: int):
    """Ground-truth screw frame (R_WS, p_WS) at logged row i."""
    w, x, y, z = signals["screw_quat"][i]
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                  [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                  [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    return R, signals["screw_pos"][i]


def _head_top(scene_cfg: SceneConfig, R_WS: np.ndarray, p_WS: np.ndarray) -> np.ndarray:
    """The centre of the head's top face in {w}, from the screw body's pose (truth)."""
    sc = scene_cfg.screw
    return p_WS + R_WS[:, 2] * (sc.length + sc.head_height)


def _screw_frame_point(scene_cfg: SceneConfig, R_WS: np.ndarray, p_WS: np.ndarray,
                       p: np.ndarray) -> np.ndarray:
    """A point of {w} in the screw's frame, origin moved to the head's top centre (truth)."""
    return R_WS.T @ (np.asarray(p) - _head_top(scene_cfg, R_WS, p_WS))


def _in_slot(scene_cfg: SceneConfig, rel: np.ndarray, margin: float = 0.2e-3) -> bool:
    """Is the point ``rel`` (head-top screw frame, see :func:`_screw_frame_point`) inside the
    slot's cavity: between its walls (to within ``margin``), below the top face, on the head?"""
    sc = scene_cfg.screw
    return bool(abs(rel[1]) <= sc.slot_width / 2 + margin and rel[2] < -0.05e-3
                and math.hypot(rel[0], rel[1]) <= sc.head_radius + margin)


def _score_insertion(scene_cfg: SceneConfig, model, data) -> dict:
    """Ground truth at the end of mounting, read from the simulator: where the blade is in the
    slot, and whether it is *inserted*: both ends of its bottom edge between the slot's walls
    (the blade's whole thickness) and at least half the slot's depth below the top face, the
    tool's axis along the screw's within the slot's clearance,
    atan((slot width - blade thickness) / slot depth). The other
    numbers are reported as errors (the screw itself may roll inside its thread's free play by
    up to ~2 deg, which a 1.6 mm blade in a 2 mm slot does not constrain)."""
    sc, tool = scene_cfg.screw, scene_cfg.tool
    R_WS = data.body("screw").xmat.reshape(3, 3).copy()
    p_WS = data.body("screw").xpos.copy()
    R_tool = data.site("tip").xmat.reshape(3, 3).copy()
    p_tip = data.site("tip").xpos.copy()
    rel = _screw_frame_point(scene_cfg, R_WS, p_WS, p_tip)
    hole_axis = np.array([0.0, 0.0, 1.0])              # the substrate's normal ({h} is -z)
    axis_err = math.degrees(math.acos(np.clip(-R_tool[:, 2] @ hole_axis, -1.0, 1.0)))
    screw_err = math.degrees(math.acos(np.clip(-R_tool[:, 2] @ R_WS[:, 2], -1.0, 1.0)))
    screw_tilt = math.degrees(math.acos(np.clip(R_WS[:, 2] @ hole_axis, -1.0, 1.0)))
    blade = R_WS.T @ R_tool[:, 0]
    yaw_err = math.degrees(math.atan2(abs(blade[1]), abs(blade[0])))  # blade vs slot (s_x)
    half = tool.blade_width / 2 - tool.edge_radius
    ends = [_screw_frame_point(scene_cfg, R_WS, p_WS, p_tip + k * half * R_tool[:, 0])
            for k in (-1.0, 1.0)]
    # the blade's faces (its thickness either side of the edge) between the walls, to within
    # the contacts' penetration
    between = all(abs(e[1]) + tool.blade_thickness / 2 <= sc.slot_width / 2 + 0.05e-3
                  for e in ends)
    deep = all(-e[2] >= sc.slot_depth / 2 for e in ends)
    clearance = math.degrees(math.atan((sc.slot_width - tool.blade_thickness) / sc.slot_depth))
    inserted = between and deep and screw_err <= clearance
    return {"inserted": bool(inserted), "axis_error_deg": axis_err,
            "tool_screw_angle_deg": screw_err, "screw_tilt_deg": screw_tilt,
            "blade_yaw_error_deg": yaw_err,
            "tip_lateral_mm": float(rel[1] * 1e3), "tip_along_mm": float(rel[0] * 1e3),
            "tip_depth_mm": float(-rel[2] * 1e3),
            "blade_end_depth_min_mm": float(min(-e[2] for e in ends) * 1e3)}


def _score_search(scene_cfg: SceneConfig, setup: TrialSetup, signals: dict, out, data) -> dict:
    """Ground truth about the search: was the corner in the slot when the skill decided it had
    found the drive (``drive_found``), and how far from the true head centre at the end (in
    the head plane, read from the simulator's ``data``) the estimate and the skill's localized
    centre were, and its touched head plane."""
    found = False
    if out.found and np.isfinite(out.found_time) and len(signals.get("time", ())):
        i = int(np.clip(np.searchsorted(signals["time"], out.found_time), 0,
                        len(signals["time"]) - 1))
        R_WS, p_WS = _true_screw_pose(signals, i)
        found = _in_slot(scene_cfg, _screw_frame_point(scene_cfg, R_WS, p_WS,
                                                       signals["tip_true"][i]))
    top = _head_top(scene_cfg, data.body("screw").xmat.reshape(3, 3), data.body("screw").xpos)

    def plane_err(p):
        e = np.asarray(p) - top
        return float(np.hypot(e[0], e[1]) * 1e3)
    return {"drive_found": bool(found),
            "centre_error_estimate_mm": plane_err(setup.head_estimate),
            "centre_error_localized_mm": plane_err(out.centre) if np.all(np.isfinite(out.centre))
            else float("nan"),
            "centre_spread_mm": float(out.centre_spread * 1e3),
            "head_top_error_mm": float((out.head_top - top[2]) * 1e3)}


def _task_mount(setup: TrialSetup, *, params=None, record_every: int = 10,
                record_states: int | None = None) -> TrialResult:
    """Mount the screwdriver on the screw (paper II) and score it against ground truth.

    The skill is told the estimate and its error bounds (:meth:`TrialSetup.knowledge`); the
    scoring alone reads the simulator's truth (``drive_found``, ``inserted``, the errors). The
    skill's own belief is kept apart (``belief_found``, ``belief_inserted``): a belief of
    insertion that the truth does not bear out is the failure ``false_insertion``."""
    t0 = time.perf_counter()
    scene, rec, kn, failure, metrics = _mount(setup, params, record_every)
    success = failure is None and metrics["inserted"]
    return TrialResult(seed=setup.seed, task="mount", success=success, failure=failure,
                       sim_time_s=rec.time, wall_time_s=time.perf_counter() - t0,
                       phases=list(rec.phases), metrics=metrics, signals=rec.signals(),
                       states=_states_from_recorder(scene, rec, record_states))


def _mount(setup: TrialSetup, params, record_every: int, time_limit: float = 60.0):
    """The mounting skill on a fresh scene: (scene, recorder, knowledge, failure, metrics)."""
    from . import _core
    from .skills import Mounter, MountParams, Recorder, SkillAbort

    if params is None:
        params = MountParams()
    if not isinstance(params, MountParams):
        raise TypeError(f"params must be a MountParams for task 'mount', got "
                        f"{type(params).__name__}")
    scene = build_scene(setup.scene)
    m, d = scene.model, scene.data
    kn = setup.knowledge()
    runner = _core.Runner(m, d, scene.config.control_period)
    rec = Recorder(runner, decimation=record_every, time_limit=time_limit)
    mounter = Mounter(rec, kn, params)
    # start 15 mm above the estimate, blade tilted, its corner leading towards the robot: the
    # wrist's yaw then sits in the middle of the +-95 deg that rotation 1 may sweep (over the
    # paper's workspace every such posture keeps >= 2.3 % of each joint's range)
    d0 = np.array([-1.0, 0.0, 0.0])
    R0 = mounter.pass_pose(d0, +1)
    q0 = _start_posture(setup, m, kn.head_estimate + 0.015 * kn.axis, R0, offset=kn.corner)
    import mujoco

    mujoco.mj_resetData(m, d)
    d.qpos[:7] = q0
    mujoco.mj_forward(m, d)
    runner.control_point = kn.corner
    _runner_sensor(setup, runner)
    failure = None
    try:
        rec.run(_hold_phase(), control_point=kn.corner)
        rec.tare(30)  # free and still, 15 mm above the head (its first ticks: the reset)
        out = mounter.run()
    except SkillAbort as e:
        failure, out = e.failure, mounter.out
    sig = rec.signals()
    metrics = {"belief_found": bool(out.found), "belief_inserted": bool(out.inserted),
               "search_passes": out.passes, "head_probes": out.probes,
               "rim_points": out.rim_points, "mount_time_s": out.mount_time,
               "found_at": out.found_at, "head_radius_m": scene.config.screw.head_radius,
               "slot_width_m": scene.config.screw.slot_width,
               "head_top_in_s_m": scene.config.screw.length + scene.config.screw.head_height}
    metrics.update(_score_search(scene.config, setup, sig, out, d))
    s = _score_insertion(scene.config, m, d)
    metrics.update(s)
    if out.inserted and not s["inserted"] and failure is None:
        failure = "false_insertion"
    metrics.update(_force_stats(rec))
    metrics.update(_band(metrics, "slide", "normal_force"))
    metrics.update(_sliding_band(rec))
    return scene, rec, kn, failure, metrics


def _runner_sensor(setup: TrialSetup, runner) -> None:
    """Give a skill's runner the trial's sensor model (as :meth:`TrialSetup.apply_sensor` does
    for a Simulation), seeded by the trial's seed."""
    if setup.sensor is not None and setup.sensor.enabled:
        setup.sensor.latency_ticks(runner.control_period)
        runner.set_sensor_model(setup.sensor.to_core(), setup.seed)


def _hold_phase():
    from . import control as C

    return C.Phase(duration=0.05, label="start")


def _steady(rec, names):
    """(phase name, log rows) of the recorded phases named in ``names``, in steady state: from
    0.1 s after each starts to 0.05 s before it ends (an edge, a drop or a wall ends it)."""
    for (chunk, i) in rec._chunks:
        ph = rec.phases[i]
        if ph.name not in names:
            continue
        t = chunk[:, 0]
        yield ph.name, chunk[(t >= ph.t_start + 0.1) & (t <= ph.t_end - 0.05)]


def _force_stats(rec, names=("settle", "slide", "rotation_1", "to_boundary", "centre",
                               "rotation_2", "seat")) -> dict:
    """Mean / min / max of the normal force the controller saw (its filtered F/T signal along
    z of the phase's frame) in the force-servoed phases, after transients (:func:`_steady`)."""
    out = {}
    by_name: dict[str, list] = {}
    for name, rows in _steady(rec, names):
        seen = -rows[:, 48 + 2]  # aux2: filtered force on the tool along z of {f}
        if len(seen):
            by_name.setdefault(name, []).append((seen, _true_normal(rows)))
    for name, parts in by_name.items():
        for suffix, x in (("", np.concatenate([a for a, _ in parts])),
                          ("_true", np.concatenate([b for _, b in parts]))):
            out[f"fn_{name}{suffix}_mean"] = float(x.mean())
            out[f"fn_{name}{suffix}_min"] = float(x.min())
            out[f"fn_{name}{suffix}_max"] = float(x.max())
    return out


def _true_normal(rows: np.ndarray) -> np.ndarray:
    """The true normal force pressing the tool on the screw (N, for scoring only): the
    contacts' force on the tool (MuJoCo's contacts and the friction plugin, log columns
    ``Fc_true_*``) along the screw's true axis (its z, out of the head). Unfiltered: where
    the sensed bands are of the filtered signal the controller saw, this is the physics."""
    from .sim import LOG_COLUMNS

    i, j = LOG_COLUMNS.index("Fc_true_fx"), LOG_COLUMNS.index("screw_qw")
    w, x, y, z = rows[:, j:j + 4].T
    axis = np.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], axis=1)
    return np.einsum("ij,ij->i", rows[:, i:i + 3], axis)


#: The paper's normal-force band while sliding on the head (N): 1 +- 0.03 N (paper II-B.1).
PAPER_SLIDING_BAND = (0.97, 1.03)


def _sliding_band(rec, names=("slide",)) -> dict:
    """``normal_force_in_band_frac``: the share of the sliding time (the steady windows of
    :func:`_steady`, the force the controller saw) inside PAPER_SLIDING_BAND, ``_true`` the
    same of the true contact force (:func:`_true_normal`), and ``sliding_time_s``, the time
    they are a share of; NaN / 0 when the tip never slid."""
    lo, hi = PAPER_SLIDING_BAND
    rows = [r for _, r in _steady(rec, names)]
    if not rows:
        return {"normal_force_in_band_frac": float("nan"),
                "normal_force_in_band_frac_true": float("nan"), "sliding_time_s": 0.0}
    rows = np.concatenate(rows)
    out = {}
    for suffix, x in (("", -rows[:, 48 + 2]), ("_true", _true_normal(rows))):
        out[f"normal_force_in_band_frac{suffix}"] = \
            float(np.mean((x >= lo) & (x <= hi))) if len(x) else float("nan")
    out["sliding_time_s"] = float(len(rows) * rec.decimation * rec.runner.control_period)
    return out


def _tangential_stats(rec, names=("stroke",)) -> dict:
    """The tangential forces the controller saw (filtered F/T signal along x and y of the
    phase's frame) in steady torquing (the same windows as :func:`_force_stats`): the largest
    magnitude and the RMS (N)."""
    parts = [-rows[:, 48:50] for _, rows in _steady(rec, names)]
    return _tangential_summary(np.concatenate(parts) if parts else np.zeros((0, 2)),
                               "tangential_force")


def _tangential_summary(x: np.ndarray, name: str) -> dict:
    """``{name}_max_n`` (largest |f| of the two tangential axes) and ``{name}_rms_n`` of the
    (n, 2) tangential forces ``x`` (N); NaN when there are none."""
    if not len(x):
        return {f"{name}_max_n": float("nan"), f"{name}_rms_n": float("nan")}
    return {f"{name}_max_n": float(np.abs(x).max()),
            f"{name}_rms_n": float(np.sqrt((x ** 2).mean()))}


#: Settling allowed after a stroke's acceleration before its torquing counts as steady (s).
CRUISE_SETTLE_S = 0.2

# The paper's axial band while torquing (N): 5 +- 0.02 N (paper IV-A).
PAPER_AXIAL_BAND = (4.98, 5.02)


def inside_axial_band(table, lo_col: str = "axial_force_cruise_min_n",
                      hi_col: str = "axial_force_cruise_max_n"):
    """Per row of a trial table (pandas), whether its axial force stayed inside
    PAPER_AXIAL_BAND: by default in steady torquing, the ``axial_force_cruise_*`` columns."""
    lo, hi = PAPER_AXIAL_BAND
    return (table[lo_col] >= lo) & (table[hi_col] <= hi)


def _cruise_stats(rec, windows, settle: float = CRUISE_SETTLE_S) -> dict:
    """The forces the controller saw (filtered F/T signal in the phase's frame) in steady
    torquing proper: in each stroke's constant-speed part (``DriveOutcome.cruise_windows``),
    from ``settle`` after its acceleration to the start of its deceleration. Axial band
    ``axial_force_cruise_min_n`` / ``_max_n``; tangential ``tangential_force_cruise_max_n``
    (largest |f| of the two axes) and ``_rms_n`` (N); NaN without such a window."""
    parts = []
    for chunk, i in rec._chunks:
        if rec.phases[i].name != "stroke":
            continue
        t = chunk[:, 0]
        for a, b in windows:
            keep = (t >= a + settle) & (t <= b)
            if keep.any():
                parts.append(chunk[keep])
    nan = float("nan")
    if not parts:
        return {"axial_force_cruise_min_n": nan, "axial_force_cruise_max_n": nan,
                "axial_force_cruise_true_min_n": nan, "axial_force_cruise_true_max_n": nan,
                "tangential_force_cruise_max_n": nan, "tangential_force_cruise_rms_n": nan}
    rows = np.concatenate(parts)
    axial, true = -rows[:, 48 + 2], _true_normal(rows)
    return {"axial_force_cruise_min_n": float(axial.min()),
            "axial_force_cruise_max_n": float(axial.max()),
            "axial_force_cruise_true_min_n": float(true.min()),
            "axial_force_cruise_true_max_n": float(true.max()),
            **_tangential_summary(-rows[:, 48:50], "tangential_force_cruise")}


def _band(stats: dict, phase: str, name: str) -> dict:
    """``{name}_min_n`` / ``{name}_max_n``: the band of one phase's force statistics, as the
    controller saw it, and ``{name}_true_min_n`` / ``_max_n`` of the true contact force
    (:func:`_true_normal`); NaN when the phase never ran long enough to be measured."""
    nan = float("nan")
    return {f"{name}_min_n": stats.get(f"fn_{phase}_min", nan),
            f"{name}_max_n": stats.get(f"fn_{phase}_max", nan),
            f"{name}_true_min_n": stats.get(f"fn_{phase}_true_min", nan),
            f"{name}_true_max_n": stats.get(f"fn_{phase}_true_max", nan)}


TASKS["mount"] = _task_mount


# ---- the driving tasks ----------------------------------------------------------------------

def _inserted_posture(scene, kn, margin: float = 0.15):
    """Set-up for task "drive" (the paper's driving trials start inserted): the tool upright
    on the hole's axis, its blade along the slot on the slot floor, the wrist's yaw chosen
    between the two that fit the slot as the one leaving joint 7 the most room to tighten.
    Uses the scene's truth: it is the trial's initial condition, not the skill's knowledge."""
    from .kinematics import solve_ik, tool_down
    from .skills.base import JOINT7_LIMIT

    m = scene.model
    sc, cfg = scene.config.screw, scene.config
    tip = np.array(cfg.head_position) - (sc.slot_depth - 0.05e-3) * np.array([0.0, 0.0, 1.0])
    best = None
    for yaw in (cfg.drive_angle, cfg.drive_angle + math.pi):
        # tool_down(yaw) has its x (the blade) along world -x turned by yaw
        try:
            q = solve_ik(m, tip, tool_down(yaw=yaw + math.pi, tilt=0.0))
        except ValueError:
            continue
        room = JOINT7_LIMIT - margin - q[6]
        if q[6] > -JOINT7_LIMIT + margin and (best is None or room > best[0]):
            best = (room, q)
    if best is None:
        head = np.round(cfg.head_position, 4).tolist()
        raise ValueError(f"head_center: the head drawn at {head} m is out of the arm's reach "
                         f"inserted in its slot (no posture within the joint limits); move "
                         f"protocol.head_center or shrink protocol.cube_size")
    return best[1]


def _drive_metrics(scene, rec, out, sig) -> dict:
    """The driving outcome, measured by the skill and by ground truth (from the first stroke
    on: before it the screw only drops through its thread's free play). ``turns`` and
    ``advance_m`` are the screw's (truth); ``rundown_*`` the same at the end of the last stroke
    that left the head more than 0.1 mm above its final height (a free screw's advance)."""
    sc = scene.config.screw
    names = [rec.phases[i].name for i in sig["phase"]]
    first = names.index("stroke") if "stroke" in names else 0
    sig = {k: (a[first:] if len(a) == len(names) else a) for k, a in sig.items()}
    names = names[first:]
    R0, p0 = _true_screw_pose(sig, 0)
    # the screw's turn about its axis (tightening positive), unwrapped over the samples
    angs = []
    for i in range(len(sig["time"])):
        R, _ = _true_screw_pose(sig, i)
        Rr = R0.T @ R
        angs.append(math.atan2(Rr[1, 0], Rr[0, 0]))
    turns = -np.unwrap(np.array(angs)) / (2 * math.pi)
    drop = (p0[2] - sig["screw_pos"][:, 2])             # advance into the hole (world z up)

    def per_turn(k):
        return float(drop[k] / turns[k] / sc.pitch) if abs(turns[k]) > 0.05 else float("nan")

    # the run-down ends 0.1 mm before the head meets the substrate: there the thread's
    # axial free play (the screw was pressed onto its upper flanks, it now has to be pulled
    # onto the lower ones) lets the seated screw turn ~0.2 turn without advancing
    # -- and it is read at the ends of strokes, where the blade presses the screw onto the
    # same flanks each time (lifting the blade out may pull it up through the free play)
    ends = [k for k in range(len(names) - 1) if names[k] == "stroke" and names[k + 1] != "stroke"]
    ends += [len(names) - 1] if names[-1] == "stroke" else []
    free = [k for k in ends if drop[k] < drop.max() - 1e-4]
    k_snug = free[-1] if free else len(names) - 1
    it = out.iteration_times
    return {"iterations": out.iterations, "strokes": out.strokes,
            "mean_iteration_time_s": float(np.mean(it)) if it else float("nan"),
            "turns": float(turns[-1]), "advance_m": float(drop[-1]),
            "advance_per_turn_pitch": per_turn(-1),
            "rundown_turns": float(turns[k_snug]), "rundown_advance_m": float(drop[k_snug]),
            "rundown_advance_per_turn_pitch": per_turn(k_snug),
            "belief_seated": bool(out.seated), "snug": bool(out.snug),
            "snug_angle_rad": float(out.snug_angle),
            "final_torque_nm": float(out.final_torque), "tool_turned_rad": out.turned}


def _task_drive(setup: TrialSetup, *, iterations: int = 3, to_seat: bool = False, params=None,
                record_every: int = 10, record_states: int | None = None,
                inject=None) -> TrialResult:
    """Drive the screw from an inserted start (paper IV-A: ``iterations`` strokes, each with
    its ratchet), or run it to seat (``to_seat``). ``inject``: None, or a function
    ``inject(recorder, scene)`` called before the first phase: fault injection for tests
    (e.g. a ``recorder.before_phase`` hook that pulls on the tool during a stroke)."""
    from . import _core
    from . import control as C
    from .skills import Driver, DriveParams, Recorder, SkillAbort

    import mujoco

    _check_inject(inject)
    t0 = time.perf_counter()
    params = DriveParams() if params is None else params
    scene = build_scene(setup.scene)
    m, d = scene.model, scene.data
    kn = setup.knowledge()
    runner = _core.Runner(m, d, scene.config.control_period)
    rec = Recorder(runner, decimation=record_every, time_limit=300.0)
    q0 = _inserted_posture(scene, kn)
    mujoco.mj_resetData(m, d)
    d.qpos[:7] = q0
    mujoco.mj_forward(m, d)
    _runner_sensor(setup, runner)
    drv = Driver(rec, kn, params)
    if inject is not None:
        inject(rec, scene)
    failure = None
    try:
        rec.run(C.Phase(duration=0.05, label="start"), control_point=np.zeros(3))
        # press the blade onto the slot floor, then find the axis with a slow first turn
        drv.press()
        drv.locate_axis()
        out = drv.run(iterations=None if to_seat else iterations, to_seat=to_seat)
    except SkillAbort as e:
        failure, out = e.failure, drv.out
    sig = rec.signals()
    metrics = _drive_metrics(scene, rec, out, sig)
    metrics.update(_clamp_metrics(scene, d))
    stats = _force_stats(rec, names=("stroke", "tighten"))
    metrics.update(stats)
    metrics.update(_band(stats, "stroke", "axial_force"))
    metrics.update(_tangential_stats(rec))
    metrics.update(_cruise_stats(rec, out.cruise_windows))
    if to_seat and out.seated and not metrics["seated"] and failure is None:
        failure = "false_seating"
    success = failure is None and (metrics["seated"] if to_seat
                                   else out.iterations >= iterations)
    return TrialResult(seed=setup.seed, task="fasten" if to_seat else "drive", success=success,
                       failure=failure, sim_time_s=rec.time,
                       wall_time_s=time.perf_counter() - t0, phases=list(rec.phases),
                       metrics=metrics, signals=sig | {"torque_angle": np.array(out.torque_angle)},
                       states=_states_from_recorder(scene, rec, record_states))


def _clamp_metrics(scene, d) -> dict:
    """Ground truth at the end: the head's bearing load and the thread's axial force, both
    from the thread plugin's state. (The bearing load is the sum of the bearing contacts'
    normal forces of the last whole step, as the plugin stored them after it: a phase ends
    after mj_step1, where the contacts are new and their constraint forces not yet solved,
    so reading them with mj_contactForce there can give 0 N for a screw clamped at 250 N.)"""
    import mujoco

    m = scene.model
    inst = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_PLUGIN, "thread")
    st = d.plugin_state[m.plugin_stateadr[inst]:m.plugin_stateadr[inst] + 11]
    load = float(st[9])
    # the head's underside above the substrate's top face, on the screw's axis (truth)
    R_WS = d.body("screw").xmat.reshape(3, 3)
    under = d.body("screw").xpos + R_WS[:, 2] * scene.config.screw.length
    gap = float(under[2] - d.site("hole").xpos[2])
    return {"bearing_load_n": float(load), "clamp_force_n": float(st[2]),
            "thread_contact_radius_m": float(st[7]), "head_gap_mm": gap * 1e3,
            "seated": bool(gap < SEATED_GAP and load > SEATED_LOAD)}


#: Scoring a screw as seated (truth): the head's underside within this of the substrate (m)
#: and bearing on it with at least this load (N).
SEATED_GAP = 0.1e-3
SEATED_LOAD = 10.0


TASKS["drive"] = _task_drive


def _task_fasten(setup: TrialSetup, *, mount_params=None, drive_params=None,
                 record_every: int = 10, time_limit: float = 400.0,
                 record_states: int | None = None) -> TrialResult:
    """The whole job: mount the screwdriver from the estimate (paper II), then drive the
    screw to seat and tighten it to the target torque (paper III, run to seat).

    Metrics are the mounting task's (``drive_found``, ``inserted``, ``mount_time_s``, ...)
    and the driving task's (``seated``, ``final_torque_nm``, ``clamp_force_n``, ...), plus
    ``driving_time_s`` (from the end of mounting to the end of tightening)."""
    from . import control as C
    from .skills import Driver, DriveParams, SkillAbort
    from .skills.base import JOINT7_LIMIT

    t0 = time.perf_counter()
    scene, rec, kn, failure, metrics = _mount(setup, mount_params, record_every,
                                              time_limit=time_limit)
    drv = Driver(rec, kn, DriveParams() if drive_params is None else drive_params)
    t_mounted = rec.time
    if failure is None and not metrics["inserted"]:
        failure = "not_inserted"
    if failure is None:
        p = drv.p
        try:
            drv.press()
            # the slot's yaw the search found may leave the wrist little room to tighten:
            # ratchet back by pi first (the skill reads its own joint angle, not the slot)
            q7_max = JOINT7_LIMIT - p.joint_margin
            if q7_max - drv.q7() < p.locate_angle + 1.0 and drv.q7() - math.pi > -q7_max:
                drv.ratchet(math.pi)
            drv.locate_axis()
            drv.run(to_seat=True)
        except SkillAbort as e:
            failure = e.failure
    out = drv.out
    sig = rec.signals()
    if out.strokes:
        metrics.update(_drive_metrics(scene, rec, out, sig))
        metrics.update(_clamp_metrics(scene, scene.data))
        stats = _force_stats(rec, names=("stroke", "tighten"))
        metrics.update(stats)
        metrics.update(_band(stats, "stroke", "axial_force"))
        metrics.update(_tangential_stats(rec))
        metrics.update(_cruise_stats(rec, out.cruise_windows))
    metrics["belief_seated"] = bool(out.seated)
    if "seated" not in metrics:
        metrics["seated"] = _clamp_metrics(scene, scene.data)["seated"]
    if out.seated and not metrics["seated"] and failure is None:
        failure = "false_seating"
    metrics["driving_time_s"] = rec.time - t_mounted
    success = failure is None and metrics["inserted"] and metrics["seated"]
    return TrialResult(seed=setup.seed, task="fasten", success=success, failure=failure,
                       sim_time_s=rec.time, wall_time_s=time.perf_counter() - t0,
                       phases=list(rec.phases), metrics=metrics,
                       signals=sig | {"torque_angle": np.array(out.torque_angle)},
                       states=_states_from_recorder(scene, rec, record_states))


TASKS["fasten"] = _task_fasten
