"""screwsim: a KUKA iiwa 14 fastening a screw with a manual slotted screwdriver in MuJoCo.

The public API; the native core (``screwsim._core``) is private.
"""

from __future__ import annotations

from . import control, kinematics  # control loads the core through ._native too
from ._native import core as _core  # noqa: F401  (loads mujoco first, checks versions)
from .config import TrialConfig, load_config, run_config
from .scene import Scene, SceneConfig, ToolSpec, build_scene
from .screws import ScrewSpec
from .sensor import SensorConfig
from .thread import (
    ThreadGeometry,
    ThreadModel,
    ThreadSection,
    ThreadWrench,
    set_thread_kernel,
    thread_kernel,
    thread_kernels,
)
from .trial import ProtocolConfig, TrialResult, run_trial, run_trials
from .skills import DriveParams, MountParams  # noqa: E402  (after the core is loaded)
from . import plots  # noqa: E402

__version__ = _core.__version__

__all__ = [
    "DriveParams",
    "MountParams",
    "ProtocolConfig",
    "Scene",
    "SceneConfig",
    "ScrewSpec",
    "SensorConfig",
    "ThreadGeometry",
    "ThreadModel",
    "ThreadSection",
    "ThreadWrench",
    "ToolSpec",
    "TrialConfig",
    "TrialResult",
    "build_scene",
    "control",
    "kinematics",
    "load_config",
    "plots",
    "run_config",
    "run_trial",
    "run_trials",
    "set_thread_kernel",
    "thread_kernel",
    "thread_kernels",
    "__version__",
]
