"""The specialisation key of a compiled run, and the stages chosen by it at compile time.

numba compiles a function once per argument types; a string literal argument
is a type of its own. The compiled step and loop take a *spec* string as their
first argument, made literal with ``numba.literally``, and every stage that
depends on the configuration is an ``overload`` that reads the literal and
returns the implementation for it. So a run compiles only what it uses: its
method's kernel, and the distance kernels only when a distance block or the
contact rule is present. Each spec is compiled once and cached on disk.

spec = ``"<module>:<kernel>@<source hash>|d<0/1>|c<0/1>|m<0/1>|j<0/1>|t<0/1>|r<0/1>"``:
the method's kernel (methods.kernel contract) named by module and name, with a
hash of its source and of its module's import closure (core.jit.closure_digest)
so that an edited kernel, or an edited file the kernel takes code from, is
compiled afresh rather than found in a stale cache entry; ``d1`` when the
subtasks have a distance block (obstacles, self-collision), ``c1`` when the
safety monitor checks contacts, ``m1`` when they have a manipulability block
(63), ``j1`` when a chain of the run has a prismatic joint, ``t1`` for a pose
task (control.variants), ``r1`` when the method's kernel takes the step's
torque map tau = A qd_ref + b in the head of its scratch (a torque-keeping
method, methods.kernel; control.torque_map forms it). A flag that is left
out of a spec string reads as on for m, j, t (the general code) and off for
d, c, r (no kernel before the r flag takes a map).

The kernel part may instead be ``*`` (:data:`GENERIC`): the compiled loop takes
the kernel as a first-class function argument of type :data:`KERNEL` and is
compiled once for every method (a run is thousands of steps, so the
~0.1 ms it takes to pass a function from Python is nothing), while the
real-time step, called from Python at every step, names its kernel in the
spec. Either way a kernel is compiled only when a run uses it, once, as a
function of its own that every path shares.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import inspect
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import types
from numba.extending import overload

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.jit import closure_digest

__all__ = [
    "GENERIC",
    "KERNEL",
    "KERNEL_SIGNATURE",
    "Spec",
    "kernel_key",
    "literal_spec",
    "make_spec",
    "parse_spec",
    "resolve_stage",
    "with_kernel",
]

_V = types.float64[::1]
_M = types.float64[:, ::1]
KERNEL_SIGNATURE = types.int64(_V, _V, _V, _V, _V, _M, _M, _V, _M, _V, types.float64, _V, _V, _V)
"""The methods.kernel contract as a numba signature: (p, mem, ws, q, qd, jac, axes, beta,
grad, v, dt, qd_ref, w, e_n) -> status, every array C-contiguous float64."""
KERNEL = types.FunctionType(KERNEL_SIGNATURE)
"""A kernel passed as a first-class function (the compiled loop's argument)."""
GENERIC = "*"


@dataclass(frozen=True)
class Spec:
    """A parsed spec string (module docstring)."""

    module: str
    name: str
    distance: bool
    contact: bool
    manipulability: bool = True
    prismatic: bool = True
    pose: bool = True
    torque_map: bool = False

    @property
    def generic(self) -> bool:
        """The kernel is an argument (:data:`KERNEL`), not named by the spec."""
        return self.module == GENERIC

    def kernel(self) -> Any:
        """The method's kernel the spec names."""
        return getattr(importlib.import_module(self.module), self.name)


@functools.cache
def kernel_key(kernel: Any) -> str:
    """``module:name@hash`` of an ``njit`` kernel defined at a module's top level."""
    py = getattr(kernel, "py_func", None)
    if py is None:
        raise SelfmotionError(f"{kernel!r} is not a numba njit function: it cannot be compiled in")
    module, name = py.__module__, py.__name__
    try:
        found = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError):
        found = None
    if found is not kernel:
        raise SelfmotionError(
            f"kernel {module}.{name} must be defined at the top level of an importable module "
            "to be compiled into the step (a cached compiled run finds it again by name)"
        )
    try:
        source = inspect.getsource(py)
    except (OSError, TypeError):
        source = name
    try:
        # the step compiles the kernel into itself: what the kernel's module imports
        # is part of the step's code too (core.jit)
        source += closure_digest(inspect.getfile(py))
    except (OSError, TypeError):
        pass
    digest = hashlib.sha256(source.encode()).hexdigest()[:12]
    return f"{module}:{name}@{digest}"


def make_spec(
    kernel: Any,
    distance: bool,
    contact: bool,
    manipulability: bool = True,
    prismatic: bool = True,
    pose: bool = True,
    torque_map: bool = False,
) -> str:
    """The spec string of a run (module docstring); ``kernel`` None for :data:`GENERIC`."""
    head = GENERIC if kernel is None else kernel_key(kernel)
    flags = zip("dcmjtr", (distance, contact, manipulability, prismatic, pose, torque_map),
                strict=True)  # fmt: skip
    return head + "".join(f"|{c}{int(bool(on))}" for c, on in flags)


def with_kernel(spec: Spec, kernel: Any, contact: bool) -> str:
    """The spec string of another kernel (None: generic) with ``spec``'s flags, but
    the contact flag ``contact``."""
    return make_spec(kernel, spec.distance, contact, spec.manipulability, spec.prismatic,
                     spec.pose, spec.torque_map)  # fmt: skip


def parse_spec(spec: str) -> Spec:
    head, *parts = spec.split("|")
    on = {part[0]: part[1:] == "1" for part in parts if part}
    flags = (on.get("d", False), on.get("c", False), on.get("m", True), on.get("j", True),
             on.get("t", True), on.get("r", False))  # fmt: skip
    if head == GENERIC:
        return Spec(GENERIC, "", *flags)
    module, rest = head.split(":")
    return Spec(module, rest.split("@")[0], *flags)


def literal_spec(spec: Any) -> Spec | None:
    """The parsed spec of a numba argument type, if it is a string literal (in overloads)."""
    if not isinstance(spec, types.StringLiteral):
        return None
    return parse_spec(spec.literal_value)


def resolve_stage(
    spec: str,
    kernel: Any,
    p: np.ndarray,
    mem: np.ndarray,
    ws: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    jac: np.ndarray,
    axes: np.ndarray,
    beta: np.ndarray,
    grad: np.ndarray,
    v: np.ndarray,
    dt: float,
    qd_ref: np.ndarray,
    w: np.ndarray,
    e_n: np.ndarray,
) -> int:
    """qd_ref, w, e_n of the kernel ``spec`` names, or of ``kernel`` (a :data:`KERNEL`)
    when the spec is generic (methods.kernel contract); a status code.

    Compiled code only: the overload below chooses the call when the caller
    is compiled, so no other method's kernel is typed or compiled.
    """
    raise SelfmotionError("resolve_stage runs only inside compiled code")


@overload(resolve_stage, prefer_literal=True, jit_options={"error_model": "numpy"})
def _resolve_stage(spec, kernel, p, mem, ws, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n):  # type: ignore[no-untyped-def]
    s = literal_spec(spec)
    if s is None:
        return None
    if s.generic:

        def call(spec, kernel, p, mem, ws, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n):  # type: ignore[no-untyped-def]
            return kernel(p, mem, ws, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n)

        return call
    named = s.kernel()

    def impl(spec, kernel, p, mem, ws, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n):  # type: ignore[no-untyped-def]
        return named(p, mem, ws, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n)

    return impl
