"""Small input checks shared by the library modules (fast paths: they run every 2 ms cycle)."""
from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from .errors import ControllerError


def vector(name: str, value: Any, size: int, *, positive: bool = False,
           nonnegative: bool = False) -> npt.NDArray[np.float64]:
    """Return `value` as a float (size,) array, or raise ControllerError naming `name`."""
    try:
        array = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise ControllerError(f"{name}: expected {size} numbers, got {value!r}") from exc
    if array.shape != (size,):
        raise ControllerError(f"{name}: expected {size} numbers, got {array.size}")
    if not np.all(np.isfinite(array)):
        raise ControllerError(f"{name}: every element must be finite, got {array.tolist()}")
    if positive and not np.all(array > 0.0):
        raise ControllerError(f"{name}: every element must be > 0, got {array.tolist()}")
    if nonnegative and not np.all(array >= 0.0):
        raise ControllerError(f"{name}: every element must be >= 0, got {array.tolist()}")
    return array


def scalar(name: str, value: Any, *, minimum: float | None = None, maximum: float | None = None) -> float:
    """Return `value` as a finite float within [minimum, maximum], or raise ControllerError."""
    try:
        number = float(value)
    except (TypeError, ValueError) as exc:
        raise ControllerError(f"{name}: expected a number, got {value!r}") from exc
    if not math.isfinite(number):
        raise ControllerError(f"{name}: must be finite, got {number}")
    if minimum is not None and number < minimum:
        raise ControllerError(f"{name}: must be >= {minimum}, got {number}")
    if maximum is not None and number > maximum:
        raise ControllerError(f"{name}: must be <= {maximum}, got {number}")
    return number


def state(name: str, value: Any, size: int) -> npt.NDArray[np.float64]:
    """Per-cycle check of a measured vector: float (size,) and finite (no copy when possible)."""
    if type(value) is not np.ndarray or value.dtype != np.float64:
        try:
            value = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ControllerError(f"{name}: expected {size} numbers, got {value!r}") from exc
    if value.shape != (size,):
        raise ControllerError(f"{name}: expected shape ({size},), got {value.shape}")
    # a Python sum of the elements is finite iff every element is (NaN and +-Inf propagate);
    # several times cheaper than np.isfinite(...).all() on 6 elements
    if not math.isfinite(sum(value.tolist())):
        raise ControllerError(f"{name}: non-finite value in {value.tolist()}")
    result: npt.NDArray[np.float64] = value
    return result

