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


def _loop(kernel: Callable[..., Any], nargs: int) -> Any:
    """A compiled loop calling ``kernel`` with ``nargs`` explicit arguments.

    The call is spelled out (not ``kernel(*args)``) so that kernels declared
    ``inline="always"`` can be inlined into it, which numba refuses for a
    star-args call.
    """
    key = (kernel, nargs)
    if key not in _LOOPS:
        names = ", ".join(f"a{i}" for i in range(nargs))
        src = f"def repeat(k, {names}):\n    for _ in range(k):\n        kernel({names})\n"
        scope: dict[str, Any] = {"kernel": kernel}
        exec(src, scope)  # a fixed template, no outside input
        _LOOPS[key] = njit(scope["repeat"])
    return _LOOPS[key]


def allocations_per_call(kernel: Callable[..., Any], *args: Any) -> float:
    """Heap allocations per call of numba ``kernel`` on ``args`` (0 for an allocation-free one)."""
    loop = _loop(kernel, len(args))
    loop(1, *args)  # compile
    a0 = rtsys.get_allocation_stats().alloc
    loop(1, *args)
    a1 = rtsys.get_allocation_stats().alloc
    loop(11, *args)
    a2 = rtsys.get_allocation_stats().alloc
    return ((a2 - a1) - (a1 - a0)) / 10.0
