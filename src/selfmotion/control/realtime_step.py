"""The compiled step of the real-time API: one flat buffer, checked inputs and outputs.

``RealtimeController`` keeps the packed controller, its memory, the scratch,
the output vector and dt in one float64 buffer (:func:`buffer_layout`), since
every array argument costs numba's dispatcher about 50 ns per call from
Python. :func:`realtime_step` is the step of every method: the generic sense
stage (:func:`sense_checked`) and act stage (control.step.act_stage) around a
call of the method's kernel through its code address (control.kernel_pointer),
in one compiled function.
:func:`checked_control_step` is the same step on separate arrays, for
benchmarks and tests that time the stages.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from numba import literally, types

from selfmotion.control import pack as P
from selfmotion.control import variants as cv
from selfmotion.control.dispatch import parse_spec, with_kernel
from selfmotion.control.kernel_pointer import kernel_at
from selfmotion.control.step import (
    act_stage,
    control_step,
    resolver_call,
    sense_stage,
    step_views,
    unpack_chain,
)
from selfmotion.core import status as S
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.jit import njit
from selfmotion.tasks.compiled import task_region_size

__all__ = [
    "BUFFER_FIELDS",
    "SENSE_ONLY",
    "STEP",
    "STEP_ARGS",
    "STEP_SIGNATURE",
    "WRONG_SHAPE",
    "buffer_layout",
    "checked_control_step",
    "checked_output",
    "generic_spec",
    "inputs_finite",
    "realtime_step",
    "step_function",
]

@njit(cache=True, inline="always", error_model="numpy")
def inputs_finite(q: np.ndarray, qd: np.ndarray, x_d: np.ndarray, xd_d: np.ndarray, n: int) -> bool:
    """Whether every entry of q, qd (n) and x_d, xd_d (3) is finite."""
    bad = False
    for i in range(n):
        if not (np.isfinite(q[i]) and np.isfinite(qd[i])):
            bad = True
    for r in range(3):
        if not (np.isfinite(x_d[r]) and np.isfinite(xd_d[r])):
            bad = True
    return not bad


@njit(cache=True, inline="always", error_model="numpy")
def checked_output(code: int, out: np.ndarray, mem: np.ndarray, n: int, dynamic: bool) -> int:
    """``code``, or NON_FINITE with a zero output and the memory cleared as ``reset``
    clears it (no non-finite history) when an OK step's command is not finite."""
    if code != S.OK:
        return code
    for i in range(n):
        if not (np.isfinite(out[n + i]) and (np.isfinite(out[i]) or not dynamic)):
            for k in range(out.size):
                out[k] = 0.0
            for k in range(mem.size):
                mem[k] = 0.0
            return S.NON_FINITE
    return code


@njit(cache=True, error_model="numpy")
def checked_control_step(
    spec: str,
    fp: np.ndarray,
    ip: np.ndarray,
    mem: np.ndarray,
    ws: np.ndarray,
    out: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    x_d: np.ndarray,
    xd_d: np.ndarray,
    dt: float,
    dynamic: bool,
) -> int:
    """:func:`control_step` after checking that every input is finite (INVALID_STATE if not)
    and that the command it formed is finite (NON_FINITE if not).

    The real-time API's entry point: a NaN from a sensor gives a status and a
    zero command, not a NaN torque. Memory is left unchanged on an invalid
    input. The kernels divide without Python's zero check (error_model
    "numpy": an inf instead of an exception numba cannot report as a status),
    so a finite but absurd input (qd = 1e308) that overflows or divides by
    zero is caught here, on the output, with a zero command; the memory is
    then cleared as ``reset`` clears it, so no non-finite reference is held
    into the next step.
    """
    literally(spec)
    n = ip[P.I_N]
    if not inputs_finite(q, qd, x_d, xd_d, n):
        for i in range(out.size):
            out[i] = 0.0
        return S.INVALID_STATE
    code = control_step(spec, fp, ip, mem, ws, out, q, qd, x_d, xd_d, dt, dynamic)
    return checked_output(code, out, mem, n, dynamic)


# The real-time API keeps the packed vector, the memory, the scratch, the
# output vector and dt in one float64 buffer, carved by BUFFER_FIELDS offsets
# appended to ip: every array argument costs numba's dispatcher about 50 ns
# per call from Python, a third of the Python-side cost of a step.
BUFFER_FIELDS = 8
"""ip[-8:] = [end of fp, end of mem, end of ws, end of out, 1 = dynamic, the kernel's C
wrapper address, its numba entry address (control.kernel_pointer), 1 = sense only]."""
SENSE_ONLY = 7
"""ip[-BUFFER_FIELDS + SENSE_ONLY]: 1 makes the step stop after its sense stage (x, e, beta
at q; no command, the memory untouched): the compiled loop's terminal row. 0 for the
real-time API."""


WRONG_SHAPE = -1

STEP_ARGS = (types.float64[::1], types.int64[::1], *(types.float64[::1],) * 4)
"""The argument types of :func:`realtime_step`'s step: buf, ip, q, qd, x_d, xd_d."""
STEP_SIGNATURE = types.int64(*STEP_ARGS)
STEP = types.FunctionType(STEP_SIGNATURE)
"""A real-time step passed to compiled code as a first-class function: the compiled loop's
control step (sim.compiled_loop)."""


def buffer_layout(fp: np.ndarray, ip: np.ndarray, mem_size: int, ws_size: int, out_size: int,
                  dt: float, dynamic: bool,
                  kernel: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """(buf, ip_buf) for :func:`realtime_step`: buf = [fp | mem | ws | out | dt], zeros
    but fp and dt; ip_buf = ip followed by the BUFFER_FIELDS fields, ``kernel`` the
    method kernel's addresses (control.kernel_pointer.kernel_addresses)."""
    if min(kernel) <= 0:
        raise SelfmotionError("the real-time step needs the kernel's two code addresses")
    ends = np.cumsum([fp.size, mem_size, ws_size, out_size])
    buf = np.zeros(int(ends[-1]) + 1)
    buf[: fp.size] = fp
    buf[-1] = dt
    tail = np.array([1 if dynamic else 0, kernel[0], kernel[1], 0], ip.dtype)
    ip_buf = np.concatenate([ip, ends.astype(ip.dtype), tail])
    return buf, ip_buf




@njit(cache=True, inline="always", error_model="numpy")
def buffer_views(
    buf: np.ndarray, ip: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float, bool]:
    """(fp, mem, ws, out, dt, dynamic) of a real-time buffer (:func:`buffer_layout`)."""
    b = ip.size - BUFFER_FIELDS
    return (buf[0 : ip[b]], buf[ip[b] : ip[b + 1]], buf[ip[b + 1] : ip[b + 2]],
            buf[ip[b + 2] : ip[b + 3]], buf[ip[b + 3]], ip[b + 4] != 0)  # fmt: skip


@njit(cache=True, inline="always", error_model="numpy")
def sense_checked(
    gspec: str, chain: Any, fp: np.ndarray, ip: np.ndarray, ws: np.ndarray, out: np.ndarray,
    q: np.ndarray, qd: np.ndarray, x_d: np.ndarray, xd_d: np.ndarray,
) -> int:  # fmt: skip
    """The real-time step up to the resolver, for inputs of the right length: INVALID_STATE
    and a zero output for a non-finite input (memory kept), the pose rows' status (a
    zero output if not OK) for a pose task, else OK with x, e, v, beta and the frames
    in the buffer (control.step.sense_stage)."""
    n = ip[P.I_N]
    if not inputs_finite(q, qd, x_d, xd_d, n):
        for i in range(out.size):
            out[i] = 0.0
        return S.INVALID_STATE
    sense_stage(gspec, chain, fp, ip, ws, out, q, x_d, xd_d)
    if ip[P.I_TASK] != 0:  # the task rows after the subtasks, which use the same scratch
        nb = ip[P.I_NB]
        jac, axes, _g, _r, _dd, _y, _v, cws, rest = step_views(ws, n, nb)
        x = out[4 * n : 4 * n + 3]
        a = ip[P.I_ALPHA]
        code = cv.pose_rows_stage(gspec, fp, ip[P.I_TASK], fp[a : a + 3], chain, cws, x, jac,
                                  axes, x_d, xd_d, rest[0 : task_region_size(n)])  # fmt: skip
        if code != S.OK:
            for i in range(out.size):
                out[i] = 0.0
            return code
    return S.OK


def realtime_step(spec: str) -> Any:
    """The real-time step for the method ``spec`` names (control.dispatch):
    ``step(buf, ip, q, qd, x_d, xd_d) -> code``, the same operations as
    :func:`checked_control_step` on the buffer of :func:`buffer_layout`.

    The step is generic: it runs :func:`sense_checked`, the method's kernel
    through the two addresses at the end of ``ip`` (control.kernel_pointer: one
    indirect call) and the act stage, so it depends on the spec's flags only;
    every method with the same flags shares one compiled (and cached) step, and
    a method costs its own kernel to compile, once. Compiled (or loaded) for
    :data:`STEP_ARGS` on the first call with these flags. With ``ip``'s
    :data:`SENSE_ONLY` field set it stops after the sense stage."""
    return _generic_step(generic_spec(spec))


def generic_spec(spec: str) -> str:
    """The spec of the generic step ``spec``'s flags select (:data:`control.dispatch.GENERIC`
    kernel, no contact flag): the key of :func:`step_function`."""
    return with_kernel(parse_spec(spec), None, False)


@functools.cache
def step_function(gspec: str) -> Any:
    """The generic real-time step for the flags of ``gspec`` (a generic spec), not yet
    compiled: :func:`realtime_step` compiles it; the compile note asks whether it is
    cached (sim.compile_note)."""

    @njit(cache=True, error_model="numpy")
    def step(buf, ip, q, qd, x_d, xd_d):  # type: ignore[no-untyped-def]
        # one function, the chain unpacked once: a sense and an act stage compiled as
        # functions of their own cost about 0.5 us a step in calls and array views
        n = ip[P.I_N]
        pose = ip[P.I_TASK] != 0  # x_d = (p, quaternion) (7,), xd_d = (v, w) (6,)
        if q.size != n or qd.size != n or x_d.size != (7 if pose else 3) \
                or xd_d.size != (6 if pose else 3):  # fmt: skip
            return WRONG_SHAPE
        fp, mem, ws, out, dt, dynamic = buffer_views(buf, ip)
        chain = unpack_chain(fp, ip[P.I_CHAIN], ip[P.I_EE_JOINT], n)
        code = sense_checked(gspec, chain, fp, ip, ws, out, q, qd, x_d, xd_d)
        b = ip.size - BUFFER_FIELDS
        if code != S.OK or ip[b + SENSE_ONLY] != 0:
            return code
        kernel = kernel_at(ip[b + 5], ip[b + 6])
        code = resolver_call(gspec, kernel, fp, ip, mem, ws, out, q, qd, dt, dynamic)
        act_stage(gspec, code, chain, fp, ip, mem, ws, out, qd, dt, dynamic)
        return checked_output(code, out, mem, n, dynamic)

    return step


@functools.cache
def _generic_step(gspec: str) -> Any:
    step = step_function(gspec)
    # compiled (or loaded) once for its one signature and closed to others, so an
    # array of another dtype raises at the call instead of compiling in a control loop
    step.compile(STEP_ARGS)
    step.disable_compile()
    return step
