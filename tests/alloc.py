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

from numba import njit, typeof, types
from numba.core.runtime import _nrt_python, rtsys

_nrt_python.memsys_enable_stats()

_LOOPS: dict[Any, Any] = {}


def _loop(kernel: Callable[..., Any], nargs: int) -> Any:
    """A compiled loop calling ``kernel`` with ``nargs`` explicit arguments, passed to it
    as a first-class function (a pointer to the kernel's compiled code).

    Through a pointer the loop is compiled against the kernel's signature, not
    its code: a loop that called the kernel by name linked and optimised the
    whole kernel again, uncached, in every test run (tens of seconds for a
    real-time step). The kernel is the same machine code either way, compiled
    (and cached) as its own function.
    """
    names = ", ".join(f"a{i}" for i in range(nargs))
    key = nargs
    if key not in _LOOPS:
        src = f"def repeat(k, kernel, {names}):\n    for _ in range(k):\n        kernel({names})\n"
        scope: dict[str, Any] = {}
        exec(src, scope)  # a fixed template, no outside input
        _LOOPS[key] = scope["repeat"]
    return _LOOPS[key]


def _compiled(kernel: Any, args: tuple[Any, ...]) -> tuple[Any, Any]:
    """(the loop compiled for this kernel's signature, the kernel as a first-class value)."""
    argtypes = tuple(typeof(a) for a in args)
    found = [s for s in kernel.nopython_signatures if tuple(s.args) == argtypes]
    if not found:  # a kernel closed to new signatures has its own already
        kernel.compile(argtypes)
        found = [s for s in kernel.nopython_signatures if tuple(s.args) == argtypes]
    sig = found[0]
    fn = types.FunctionType(sig)
    key = (_loop(kernel, len(args)), sig)
    if key not in _COMPILED:
        loop = njit(key[0])
        loop.compile((types.int64, fn, *argtypes))
        loop.disable_compile()
        _COMPILED[key] = loop
    return _COMPILED[key], kernel


_COMPILED: dict[Any, Any] = {}


def allocations_per_call(kernel: Callable[..., Any], *args: Any) -> float:
    """Heap allocations per call of numba ``kernel`` on ``args`` (0 for an allocation-free one)."""
    loop, fn = _compiled(kernel, args)
    loop(1, fn, *args)  # warm
    a0 = rtsys.get_allocation_stats().alloc
    loop(1, fn, *args)
    a1 = rtsys.get_allocation_stats().alloc
    loop(11, fn, *args)
    a2 = rtsys.get_allocation_stats().alloc
    return ((a2 - a1) - (a1 - a0)) / 10.0
