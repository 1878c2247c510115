"""Sensor faults: the F/T sensor's noise, bias, drift, quantization, filter, latency and dropped
samples, and joint-encoder noise (issue 8). The maths is in
``cpp/include/screwsim/sim/sensor_model.hpp`` and ``docs/ROBUSTNESS.md``.

Off by default (the paper protocol). A :class:`SensorConfig` is applied to a simulation with
:meth:`screwsim.sim.Simulation.set_sensor_model` (or ``run_trial(..., sensor=config)``); from
then on every controller and monitor sees only the corrupted signals, while the logs keep the
perfect-sensor wrench and tip position beside them (``Fa_true_*``, ``p_true_*``)::

    cfg = SensorConfig(force_noise=0.05, force_bias=(0.0, 0.0, 0.1), latency=0.005)
    result = screwsim.run_trial(seed=3, task="hold", sensor=cfg)

The fields are the quantities the robustness study sweeps, in SI units. Force entries act on
the sensor's force axes, torque entries on its torque axes, in the sensor frame {a}; a scalar
means the same value on each of the three axes. The corruption acts on the sensor's raw
reading, before the gravity compensation: a bias ``b`` of the reading appears as ``-b`` in the
compensated wrench rho_a (``F_ext_A``) that the controllers use, noise and drift (zero-mean)
alike.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from . import _validate as v

__all__ = ["SensorConfig"]


#: The largest magnitude of each fault, where a larger one makes no sense: the F/T sensor's
#: rated range (ATI Mini45 SI-580-20: 580 N, 20 N m; a fault beyond its whole range is no
#: longer a sensor), and for the encoders 0.1 rad and 10 rad/s.
FAULT_LIMITS = {
    "force_noise": 580.0, "torque_noise": 20.0, "force_bias": 580.0, "torque_bias": 20.0,
    "force_drift": 580.0, "torque_drift": 20.0, "force_resolution": 580.0,
    "torque_resolution": 20.0, "joint_noise": 0.1, "joint_velocity_noise": 10.0,
}


def _axes(name: str, value, n: int, *, signed: bool = False) -> tuple[float, ...]:
    """A scalar (the same on every axis) or n values; finite, within +- FAULT_LIMITS[name],
    and >= 0 unless signed."""
    high = FAULT_LIMITS[name]
    low = -high if signed else 0.0
    if isinstance(value, bool):
        raise TypeError(f"{name} must be a number or a sequence of {n} numbers, got bool")
    if np.ndim(value) == 0:
        x = v.real(name, value, low=low, high=high)
        return (x,) * n
    a = v.vector(name, value, n)
    if np.any(a < low) or np.any(a > high):
        raise ValueError(f"{name} must be in [{low}, {high}] on every axis, got {a.tolist()}")
    return tuple(float(x) for x in a)


@dataclass(frozen=True)
class SensorConfig:
    """What is wrong with the robot's sensors; all zero (the default) is a perfect sensor.

    F/T sensor (raw reading in {a}; each a scalar or 3 values for x, y, z):

    Attributes:
        force_noise, torque_noise: standard deviation of the white noise added to every sample
            (N, N m).
        force_bias, torque_bias: constant offset of the reading (N, N m), any sign.
        force_drift, torque_drift: intensity q of a slow drift (N/sqrt(s), N m/sqrt(s)): a
            random walk whose standard deviation after t seconds is q sqrt(t), reset to 0 at
            the start of each trial (a tared sensor).
        drift_time_constant: tau (s) of an Ornstein-Uhlenbeck drift (stationary standard
            deviation q sqrt(tau / 2)); inf (default): a random walk.
        force_resolution, torque_resolution: quantization step of the reading (N, N m);
            0: none.
        filter_cutoff: cut-off f_c (Hz) of the sensor's own first-order low-pass filter; 0:
            none.
        latency: delay of the reading (s); a whole number of control periods (0.005 s = 5
            ticks at 1 kHz), at most 1 s.
        dropout: probability in [0, 1) that a sample is lost, the last one being held.

    Joint encoders (each a scalar or 7 values for j1..j7):

    Attributes:
        joint_noise: standard deviation of white noise on the measured joint angles (rad).
        joint_velocity_noise: standard deviation of white noise on the measured joint
            velocities (rad/s), independent of ``joint_noise``. The controller's whole robot
            model (kinematics, Jacobian, inertia, gravity) is evaluated at the measured state.
    """

    force_noise: object = 0.0
    torque_noise: object = 0.0
    force_bias: object = 0.0
    torque_bias: object = 0.0
    force_drift: object = 0.0
    torque_drift: object = 0.0
    drift_time_constant: float = math.inf
    force_resolution: object = 0.0
    torque_resolution: object = 0.0
    filter_cutoff: float = 0.0
    latency: float = 0.0
    dropout: float = 0.0
    joint_noise: object = 0.0
    joint_velocity_noise: object = 0.0

    def __post_init__(self):
        set_ = object.__setattr__
        for name in (
            "force_noise",
            "torque_noise",
            "force_drift",
            "torque_drift",
            "force_resolution",
            "torque_resolution",
        ):
            set_(self, name, _axes(name, getattr(self, name), 3))
        for name in ("force_bias", "torque_bias"):
            set_(self, name, _axes(name, getattr(self, name), 3, signed=True))
        for name in ("joint_noise", "joint_velocity_noise"):
            set_(self, name, _axes(name, getattr(self, name), 7))
        tau = self.drift_time_constant
        if isinstance(tau, bool) or not isinstance(tau, int | float | np.floating | np.integer):
            raise TypeError(f"drift_time_constant must be a real number, got {type(tau).__name__}")
        if not (float(tau) > 0.0):  # also rejects nan
            raise ValueError(f"drift_time_constant must be > 0 (inf: a random walk), got {tau!r}")
        set_(self, "drift_time_constant", float(tau))
        # above 1e5 Hz the sensor's own filter is no filter at a 1 kHz read-out
        set_(self, "filter_cutoff", v.real("filter_cutoff", self.filter_cutoff, low=0.0,
                                           high=1e5))
        set_(self, "latency", v.real("latency", self.latency, low=0.0, high=1.0))
        set_(self, "dropout", v.real("dropout", self.dropout, low=0.0, high=1.0, high_open=True))

    @property
    def enabled(self) -> bool:
        """True if anything differs from a perfect sensor."""
        return self != SensorConfig()

    def latency_ticks(self, control_period: float) -> int:
        """The latency in control ticks; ValueError unless it is a whole number of them."""
        control_period = v.positive("control_period", control_period)
        ticks = self.latency / control_period
        n = round(ticks)
        if abs(ticks - n) > 1e-6 * max(1.0, ticks):
            raise ValueError(
                f"latency must be a whole number of control periods "
                f"({control_period} s), got {self.latency}"
            )
        return n

    def to_core(self) -> dict:
        """The configuration of the native ``SensorModel`` (its field names, 6- and 7-vectors)."""
        return {
            "noise_std": self.force_noise + self.torque_noise,
            "bias": self.force_bias + self.torque_bias,
            "drift_density": self.force_drift + self.torque_drift,
            "drift_time_constant": self.drift_time_constant,
            "resolution": self.force_resolution + self.torque_resolution,
            "cutoff_hz": self.filter_cutoff,
            "latency": self.latency,
            "dropout": self.dropout,
            "q_noise_std": self.joint_noise,
            "qd_noise_std": self.joint_velocity_noise,
        }

    def replace(self, **changes) -> SensorConfig:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)
