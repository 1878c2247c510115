"""Running phases on a scene: the Python face of the C++ runner.

A *phase* is one controller run at 1 kHz until a monitor triggers or its duration is
spent. :class:`Simulation` owns the scene's ``MjModel``/``MjData`` and a C++
``Runner``; :meth:`Simulation.run` releases the GIL for the whole phase.

For debugging, :meth:`Simulation.begin` + :meth:`Simulation.tick` step the same phase one
control tick at a time from Python (same code path, same result), and
:func:`python_tick` is the same tick written with MuJoCo's Python bindings.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from . import _validate as v
from ._native import core as _core
from .scene import Scene

LOG_COLUMNS: tuple[str, ...] = tuple(_core.LOG_COLUMNS)
_COL = {name: i for i, name in enumerate(LOG_COLUMNS)}


@dataclass(frozen=True)
class PhaseLog:
    """Signals of one phase, one row per logged tick (layout: ``runner.hpp``).

    ``data`` has shape ``(rows, len(LOG_COLUMNS))``; the properties slice it by name.
    """

    data: np.ndarray

    def column(self, name: str) -> np.ndarray:
        """One column by name (see ``LOG_COLUMNS``)."""
        if name not in _COL:
            raise ValueError(f"name must be one of {list(LOG_COLUMNS)}, got {name!r}")
        return self.data[:, _COL[name]]

    def _block(self, first: str, n: int) -> np.ndarray:
        i = _COL[first]
        return self.data[:, i:i + n]

    def __len__(self) -> int:
        return self.data.shape[0]

    @property
    def time(self) -> np.ndarray:
        """(rows,) simulated time, s."""
        return self.data[:, 0]

    @property
    def q(self) -> np.ndarray:
        """(rows, 7) joint angles, rad."""
        return self._block("q1", 7)

    @property
    def qd(self) -> np.ndarray:
        """(rows, 7) joint velocities, rad/s."""
        return self._block("qd1", 7)

    @property
    def tau(self) -> np.ndarray:
        """(rows, 7) commanded joint torques, N m."""
        return self._block("tau1", 7)

    @property
    def p_WP(self) -> np.ndarray:
        """(rows, 3) control point position in {w}, m."""
        return self._block("p_x", 3)

    @property
    def quat_WP(self) -> np.ndarray:
        """(rows, 4) control point orientation (w, x, y, z)."""
        return self._block("quat_w", 4)

    @property
    def F_ext_A(self) -> np.ndarray:
        """(rows, 6) gravity-compensated external wrench on the tool in {a} (rho_a)."""
        return self._block("Fa_fx", 6)

    @property
    def F_ext_P_W(self) -> np.ndarray:
        """(rows, 6) the same wrench in {w}, torque about the control point."""
        return self._block("Fw_fx", 6)

    @property
    def F_ext_A_true(self) -> np.ndarray:
        """(rows, 6) rho_a with perfect sensors, in the true {a} (truth; equals ``F_ext_A``
        without a sensor model)."""
        return self._block("Fa_true_fx", 6)

    @property
    def p_WP_true(self) -> np.ndarray:
        """(rows, 3) control point with perfect encoders (truth), m."""
        return self._block("p_true_x", 3)

    @property
    def F_contact_W_true(self) -> np.ndarray:
        """(rows, 3) the contacts' force on the tool in {w} (N): MuJoCo's contact forces of the
        last step plus the friction plugin's (truth, for scoring only; zero without the
        friction plugin)."""
        return self._block("Fc_true_fx", 3)

    @property
    def screw_position(self) -> np.ndarray:
        """(rows, 3) ground-truth screw frame origin in {w} (scoring only), m."""
        return self._block("screw_x", 3)

    @property
    def screw_quat(self) -> np.ndarray:
        """(rows, 4) ground-truth screw orientation (w, x, y, z)."""
        return self._block("screw_qw", 4)

    @property
    def aux(self) -> np.ndarray:
        """(rows, 8) controller-specific values."""
        return self._block("aux0", 8)


@dataclass(frozen=True)
class PhaseResult:
    """Outcome of one phase: why it ended (``reason``: "monitor", "duration" or "diverged";
    ``label``: the monitor's label), when, and its log."""

    reason: str
    label: str
    detail: str
    ticks: int
    t_start: float
    t_end: float
    log: PhaseLog

    @classmethod
    def _from(cls, outcome, log: np.ndarray) -> PhaseResult:
        return cls(reason=outcome.reason, label=outcome.label, detail=outcome.detail,
                   ticks=outcome.ticks, t_start=outcome.t_start, t_end=outcome.t_end,
                   log=PhaseLog(log))

    @property
    def diverged(self) -> bool:
        return self.reason == "diverged"


class Simulation:
    """A scene with its C++ runner.

    Args:
        scene: from :func:`screwsim.build_scene`.
    """

    def __init__(self, scene: Scene):
        if not isinstance(scene, Scene):
            raise TypeError(f"scene must be a screwsim.Scene, got {type(scene).__name__}")
        self.scene = scene
        self.model = scene.model
        self.data = scene.data
        self.runner = _core.Runner(self.model, self.data, scene.config.control_period)
        self._qadr = np.array([self.model.joint(f"j{i}").qposadr[0] for i in range(1, 8)])
        self._dadr = np.array([self.model.joint(f"j{i}").dofadr[0] for i in range(1, 8)])

    @property
    def q(self) -> np.ndarray:
        """(7,) current joint angles, rad (a copy)."""
        return self.data.qpos[self._qadr].copy()

    def reset(self, q: np.ndarray | Sequence[float] | None = None) -> None:
        """Reset the simulation (time 0, screw at its initial pose) with the arm at rest at
        joint angles ``q`` (7,) (default: the model's reference configuration)."""
        mujoco.mj_resetData(self.model, self.data)
        if q is not None:
            self.data.qpos[self._qadr] = v.vector("q", q, 7)
        mujoco.mj_forward(self.model, self.data)

    @property
    def control_point(self) -> np.ndarray:
        """Control point {p} as an offset from the tip site in {t} (m), shape (3,)."""
        return self.runner.control_point

    @control_point.setter
    def control_point(self, p) -> None:
        self.runner.control_point = p

    def set_sensor_model(self, config, *, seed: int) -> None:
        """Corrupt what controllers and monitors see with the sensor faults of ``config`` (a
        :class:`screwsim.sensor.SensorConfig`; None: perfect sensors again), seeded by ``seed``
        (an int >= 0, e.g. the trial's seed: same seed, bit-identical signals)."""
        from .sensor import SensorConfig

        if config is None:
            self.runner.clear_sensor_model()
            return
        if not isinstance(config, SensorConfig):
            raise TypeError(f"config must be a SensorConfig or None, got {type(config).__name__}")
        config.latency_ticks(self.runner.control_period)  # the friendly message first
        self.runner.set_sensor_model(config.to_core(), v.integer("seed", seed, low=0))

    def state(self):
        """The RobotState a controller would see now, read from the current derived quantities
        of ``data`` (valid after :meth:`reset` or a phase). With a sensor model, the corrupted
        sample of the current time (reading again at the same time gives the same sample)."""
        return self.runner.adapter.read(self.model, self.data)

    def run(self, controller, *, monitors: Sequence = (), duration: float,
            log_every: int = 1) -> PhaseResult:
        """Run one phase in C++ (GIL released) and return its :class:`PhaseResult`."""
        out = self.runner.run(controller=controller, monitors=list(monitors),
                              duration=duration, log_every=log_every)
        return PhaseResult._from(out, self.runner.log)

    def begin(self, controller, *, monitors: Sequence = (), duration: float,
              log_every: int = 1) -> None:
        """Start a phase to be stepped with :meth:`tick` (debugging)."""
        self.runner.begin(controller=controller, monitors=list(monitors), duration=duration,
                          log_every=log_every)

    def tick(self) -> bool:
        """One control tick of the phase started by :meth:`begin`; False once it has ended."""
        return self.runner.tick()

    def result(self) -> PhaseResult:
        """Result of the phase stepped with :meth:`tick`."""
        return PhaseResult._from(self.runner.outcome, self.runner.log)


def python_tick(sim: Simulation, controller, adapter=None) -> np.ndarray:
    """One control tick written with MuJoCo's Python bindings (reference for the C++ loop):
    ``substeps`` x (``mj_step1``, ``mj_step2``), reading the state and computing the torques
    after the first ``mj_step1``, held for the whole tick. Returns the torques (7,)."""
    m, d = sim.model, sim.data
    adapter = sim.runner.adapter if adapter is None else adapter
    tau = None
    for k in range(sim.runner.substeps):
        mujoco.mj_step1(m, d)
        if k == 0:
            state = adapter.read(m, d)
            tau = controller.compute(state, sim.runner.control_period)
            d.ctrl[:7] = tau
        mujoco.mj_step2(m, d)
    return tau
