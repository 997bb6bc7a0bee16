"""Method ids and the kernel contract every built-in resolver follows.

A built-in method's velocity-level resolution is one numba kernel

    resolve_<name>(p, mem, ws, q, qd, jac, axes, beta, grad, v, dt,
                   qd_ref, w, e_n) -> status

* p: float64 (k,), the method's parameters (``Resolver.kernel_spec().params``),
  layout documented on the kernel;
* mem: float64 (``memory_size``,), the method's memory between steps; all
  zeros after ``reset`` (a flag entry says whether a previous value exists);
* ws: scratch (core.workspace), contents undefined on entry;
* q, qd (n,) rad, rad/s; jac (m, n) the task Jacobian: the position
  Jacobian (m = 3, m/rad) for the paper's task, the kept rows of the frame
  Jacobian for a pose task (m <= 6, selfmotion.tasks.pose); axes (3, n)
  joint axes in the world frame; beta (nb,), grad (nb, n): the subtask
  functions and their gradients at q; v (m,) the task velocity
  xd_d + alpha e, m/s (rad/s on orientation rows); dt the control period, s;
* outputs: qd_ref (n,) rad/s, w (n,) the diagonal of W used (ones for an
  unweighted method), e_n (n,) the null-space velocity error (20) or zeros;
* returns a code of core.status (OK, SINGULAR, NO_RULE, INVALID_STATE,
  SOLVER_FAILED).

A kernel that keeps torque limits (``KernelSpec.torque_map``, methods/torque_qp.py)
also needs the torque law (41) of the step as an affine map of its qd_ref,
tau = A qd_ref + b (control/torque_map.py). The kernel signature has no
dynamics, so the compiled step forms the map (its stage is compiled in only
for such a kernel, the spec's ``r1`` flag, control.dispatch) and hands it in
the head of ws, ``ws[0 : torque_map_size(n)]`` = [valid (1: dynamic mode; 0:
no torque, kinematic mode) | hold_gain (1 + c) | A (n x n, row-major,
N m s/rad) | b (n, N m) | hold_offset (n, rad/s)], the fields of
methods.base.TorqueMap; the kernel's own scratch is the rest of ws.

Kernels allocate nothing (tests/alloc.py). The Python resolver object is a
thin adapter: it owns p and mem and calls the kernel, so the Python loop, the
compiled loop and the real-time API run the same code.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["TM_A", "TM_GAIN", "TM_VALID", "KernelSpec", "torque_map_size"]

# The torque map's fields at the head of ws (module docstring); b and the hold
# offset follow A, at TM_A + n * n and TM_A + n * n + n.
TM_VALID = 0
TM_GAIN = 1
TM_A = 2


def torque_map_size(n: int) -> int:
    """Floats of the torque map at the head of ws for n joints (module docstring)."""
    return n * n + 2 * n + 2


@dataclass(frozen=True)
class KernelSpec:
    """A resolver's compiled form: its kernel (an ``njit`` function following the
    contract above), its parameters ``p`` and its memory length.

    The compiled step is specialised to the kernel (control.specialise): a run
    compiles the kernel it uses and no other, so a method of one's own needs no
    entry anywhere else to run on the compiled loop and the real-time step.
    """

    kernel: Any
    params: np.ndarray
    memory_size: int
    torque_map: bool = False
    """The kernel reads the step's torque map at the head of ws (module docstring)."""
    scratch: int = 0
    """The most entries of ws the kernel uses, the map included (0: within the step's
    workspace by construction); a controller whose step has less does not pack."""
