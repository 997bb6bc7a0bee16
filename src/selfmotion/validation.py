"""Small input checks shared by every module, so each message is written once."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from selfmotion.errors import SelfmotionError

FloatArray = NDArray[np.float64]


def as_vector(value: ArrayLike, size: int, name: str) -> FloatArray:
    """Return ``value`` as a finite float vector of length ``size`` or raise."""
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise SelfmotionError(f"{name} must be a vector of {size} numbers: {exc}") from None
    if arr.shape != (size,):
        raise SelfmotionError(f"{name} must have {size} entries, got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise SelfmotionError(f"{name} contains NaN or infinite entries: {arr.tolist()}")
    return arr


def check_positive(value: float, name: str) -> float:
    """Return ``value`` as a float if it is finite and > 0, else raise."""
    v = float(value)
    if not np.isfinite(v) or v <= 0.0:
        raise SelfmotionError(f"{name} must be a positive finite number, got {value!r}")
    return v
