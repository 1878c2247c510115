"""Plain NumPy reference implementations (clarity over speed), used as test oracles and
benchmark baselines. Not part of the physics loop."""

from . import thread_numpy

__all__ = ["thread_numpy"]
