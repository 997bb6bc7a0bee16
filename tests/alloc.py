"""Count numba runtime (NRT) heap allocations made inside compiled code.

numba wraps every array argument in a runtime object at the Python call
boundary, so a call from Python always shows a few allocations whatever the
kernel does. ``allocations_per_call`` therefore calls the kernel ``k`` times
from inside a compiled loop and returns how many more allocations k = 11
calls make than k = 1 call, divided by 10: zero for a kernel that allocates
nothing.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from numba import njit
from numba.core.runtime import _nrt_python, rtsys

_nrt_python.memsys_enable_stats()

_LOOPS: dict[Any, Any] = {}


def _loop(kernel: Callable[..., Any]) -> Any:
    if kernel not in _LOOPS:

        @njit
        def repeat(k: int, args: Any) -> None:
            for _ in range(k):
                kernel(*args)

        _LOOPS[kernel] = repeat
    return _LOOPS[kernel]


def allocations_per_call(kernel: Callable[..., Any], *args: Any) -> float:
    """Heap allocations per call of numba ``kernel`` on ``args`` (0 for an allocation-free one)."""
    loop = _loop(kernel)
    loop(1, args)  # compile
    a0 = rtsys.get_allocation_stats().alloc
    loop(1, args)
    a1 = rtsys.get_allocation_stats().alloc
    loop(11, args)
    a2 = rtsys.get_allocation_stats().alloc
    return ((a2 - a1) - (a1 - a0)) / 10.0
