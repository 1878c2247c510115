"""Small argument checks shared by the public API.

Every check raises ``ValueError`` (bad value) or ``TypeError`` (bad type) whose
message starts with the parameter's name and states the allowed range, e.g.
``"timestep must be a finite number in (0, 0.001], got -1.0"``.
"""

from __future__ import annotations

import math
from numbers import Real

import numpy as np


def real(name: str, value, *, low=None, high=None, low_open=False, high_open=False,
         where: str | None = None) -> float:
    """Return ``value`` as a float after checking it is a finite real in the range.

    ``low``/``high`` are inclusive bounds unless ``low_open``/``high_open``; ``where`` (e.g.
    ``"[0, screw.length=0.02]"``) names a range that another parameter sets.
    """
    if isinstance(value, bool) or not isinstance(value, Real | np.floating | np.integer):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__}")
    v = float(value)
    lo = "(" if low_open else "["
    hi = ")" if high_open else "]"
    rng = where or f"{lo}{'-inf' if low is None else low}, {'inf' if high is None else high}{hi}"
    ok = math.isfinite(v)
    if ok and low is not None:
        ok = v > low if low_open else v >= low
    if ok and high is not None:
        ok = v < high if high_open else v <= high
    if not ok:
        raise ValueError(f"{name} must be a finite number in {rng}, got {value!r}")
    return v


def positive(name: str, value) -> float:
    """A finite real > 0."""
    return real(name, value, low=0.0, low_open=True)


def integer(name: str, value, *, low=None, high=None) -> int:
    """An int (not bool) within inclusive bounds."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise TypeError(f"{name} must be an integer, got {type(value).__name__}")
    v = int(value)
    if (low is not None and v < low) or (high is not None and v > high):
        raise ValueError(
            f"{name} must be an integer in [{'-inf' if low is None else low}, "
            f"{'inf' if high is None else high}], got {v}"
        )
    return v


def vector(name: str, value, size: int) -> np.ndarray:
    """A finite float array of shape ``(size,)``."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a sequence of {size} numbers") from None
    if a.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {a.tolist()}")
    return a


def boolean(name: str, value) -> bool:
    """A bool (or NumPy bool): not a truthy string or number."""
    if not isinstance(value, bool | np.bool_):
        raise TypeError(f"{name} must be True or False, got {type(value).__name__} {value!r}")
    return bool(value)


def instance(name: str, value, cls: type, *, optional: bool = True):
    """``value`` if it is a ``cls`` (or None when ``optional``), else a TypeError."""
    if value is None and optional:
        return None
    if not isinstance(value, cls):
        allowed = f"a {cls.__name__}" + (" or None" if optional else "")
        raise TypeError(f"{name} must be {allowed}, got {type(value).__name__}")
    return value


def optional_integer(name: str, value, *, low=None, high=None) -> int | None:
    """None, or an int within inclusive bounds."""
    return None if value is None else integer(name, value, low=low, high=high)


def unknown(what: str, key: str, valid) -> TypeError:
    """The error for an unknown keyword ``key`` among ``valid``, with a "did you mean"."""
    import difflib

    valid = sorted(valid)
    close = difflib.get_close_matches(str(key), valid, n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    return TypeError(f"{what} has no option {key!r}{hint} (valid: {', '.join(valid) or 'none'})")
