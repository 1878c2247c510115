"""Loads the native core after mujoco, and checks both use the same libmujoco.

``import mujoco`` first loads ``libmujoco.so.X.Y.Z`` from the mujoco package; the extension
needs the library with the same soname, so the dynamic linker reuses that copy (never a
second one, which would have separate global state: plugins, callbacks, warnings).
"""

from __future__ import annotations

import mujoco

from . import _core

if _core.MJ_VERSION_HEADER != _core.mj_version() or _core.mj_version() != mujoco.mj_version():
    raise ImportError(
        "screwsim was built against MuJoCo headers "
        f"{_core.MJ_VERSION_HEADER} but libmujoco {_core.mj_version()} is loaded "
        f"(mujoco Python package {mujoco.__version__}). Reinstall screwsim with the mujoco "
        "version it pins: pip install --force-reinstall --no-deps screwsim"
    )

core = _core
