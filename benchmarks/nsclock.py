"""The monotonic clock read inside numba, shared by the benchmarks that time stages in-kernel.

``now(ts)`` is clock_gettime(CLOCK_MONOTONIC) in ns (ts: an int64 array of 2,
the timespec); ``clock_cost(ts, k)`` the least of k back-to-back pairs, the
overhead to subtract from a timed call.
"""

from __future__ import annotations

import ctypes

import numpy as np
from numba import njit

_libc = ctypes.CDLL(None)
_clock_gettime = _libc.clock_gettime
_clock_gettime.argtypes = [ctypes.c_int, ctypes.c_void_p]
_clock_gettime.restype = ctypes.c_int
CLOCK_MONOTONIC = 1


@njit
def now(ts: np.ndarray) -> int:
    """Monotonic time in ns (ts: int64 scratch of 2)."""
    _clock_gettime(CLOCK_MONOTONIC, ts.ctypes)
    return ts[0] * 1_000_000_000 + ts[1]


@njit
def clock_cost(ts: np.ndarray, k: int) -> float:
    """The least ns between two back-to-back :func:`now` calls over k tries."""
    best = 1 << 40
    for _ in range(k):
        a = now(ts)
        b = now(ts)
        best = min(best, b - a)
    return float(best)
