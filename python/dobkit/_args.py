"""Argument checks of the Python layer: wrong types are TypeError, wrong values dobkit errors.

Python's own conversions give the wrong kind of error for a library: ``float("")`` is a
ValueError (which ``except DobkitError`` does not catch and which reads like bad data, not a
bad call), a missing attribute an AttributeError. These helpers name the argument instead.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np
import numpy.typing as npt

from dobkit.exceptions import InvalidValueError


def real(value: Any, name: str, *, finite: bool = True) -> float:
    """``value`` as a float.

    TypeError for non-numbers (str, bool, None, objects), InvalidValueError for NaN/inf when
    ``finite``.
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Real, np.number)):
        raise TypeError(f"{name}: expected a real number, got {type(value).__name__} {value!r}")
    x = float(value)
    if finite and not math.isfinite(x):
        raise InvalidValueError(f"{name} must be finite, got {x}")
    return x


def integer(value: Any, name: str) -> int:
    """``value`` as an int (Python or numpy integer, not bool): TypeError otherwise."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Integral, np.integer)):
        raise TypeError(f"{name}: expected an int, got {type(value).__name__} {value!r}")
    return int(value)


def real_array(value: Any, name: str) -> npt.NDArray[np.float64]:
    """``value`` as a float64 array: TypeError for strings and other non-numbers."""
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged sequences
        raise TypeError(f"{name}: cannot be read as an array of reals ({exc})") from None
    if arr.dtype.kind not in "fiu" or arr.dtype == np.bool_:
        raise TypeError(f"{name}: expected real numbers, got an array of {arr.dtype}")
    return arr.astype(float, copy=False)


def require(obj: Any, cls: type | tuple[type, ...], name: str) -> Any:
    """``obj`` when it is an instance of ``cls``; a TypeError naming ``name`` otherwise."""
    if not isinstance(obj, cls):
        want = cls.__name__ if isinstance(cls, type) else " or ".join(c.__name__ for c in cls)
        raise TypeError(f"{name}: expected {want}, got {type(obj).__name__}")
    return obj
