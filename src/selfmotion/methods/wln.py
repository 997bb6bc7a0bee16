"""Weighted least-norm joint-limit avoidance (Chan and Dubey 1995).

    qd_ref = J_w+ v = W^-1 J^T (J W^-1 J^T)^-1 v                     (rad/s)

(the paper's (6) with v = xd_d + alpha e). W = diag(w_i) comes from Zghal et
al.'s criterion H(q) = sum_i span_i^2 / [4 (q_i^max - q_i)(q_i - q_i^min)]:

    w_i = 1 + |dH/dq_i|   if |dH/dq_i| did not decrease since the last step
                          (the joint moves toward a limit),
    w_i = 1               otherwise (moving away: the joint is free again).

At the first step (no previous gradient) every joint counts as approaching.
w_i is capped at 1 + WEIGHT_CAP so that W stays finite at a limit.

Reference: T. F. Chan and R. V. Dubey, "A weighted least-norm solution based
scheme for avoiding joint limits for redundant joint manipulators", IEEE
Trans. Robot. Autom. 11(2), 286-292, 1995 (the paper's ref. 15). Known
weaknesses: it only slows joints, it never pushes one away from a limit; a
joint at its limit is frozen (one DOF less); the weight jumps back to 1 when
the motion reverses; nothing is done about singularities.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.jit import njit
from selfmotion.core.lapack import dot_into
from selfmotion.core.pinv import weighted_pinv_blas
from selfmotion.core.status import INVALID_STATE, OK, SINGULAR
from selfmotion.core.validation import FloatArray
from selfmotion.methods.base import Resolution, ResolverInput
from selfmotion.methods.common import (
    SINGULAR_MESSAGE,
    WEIGHT_CAP,
    alpha_vector,
    call_kernel,
    check_limits,
    no_reference,
    task_velocity,
    zghal_gradient_into,
)
from selfmotion.methods.kernel import KernelSpec

__all__ = [
    "WlnResolver",
    "WlnSettings",
    "chan_dubey_weights",
    "memory_size",
    "resolve_wln",
    "weights_error",
    "wln_weights",
]


@dataclass(frozen=True)
class WlnSettings:
    """alpha: task gain (1/s)."""

    alpha: tuple[float, ...] = (2.0, 2.0, 2.0)

    def __post_init__(self) -> None:
        alpha_vector(self.alpha)


def memory_size(n: int) -> int:
    """Length of the Chan-Dubey memory: [has_previous, |dH/dq| of the previous step (n)]."""
    return 1 + n


@njit(cache=True, error_model="numpy")
def chan_dubey_weights(
    q: np.ndarray, lower: np.ndarray, upper: np.ndarray, mem: np.ndarray, w: np.ndarray
) -> bool:
    """w_i = 1 + min(|dH/dq_i|, WEIGHT_CAP) if |dH/dq_i| >= its previous value, else 1.

    H is Zghal's criterion (zghal_gradient). mem = [has_previous (0/1),
    |dH/dq| of the previous step (n)]: without a previous value every joint
    counts as approaching; mem is updated to this step's |dH/dq|. Returns
    False if some w_i is not positive and finite (a non-finite q).
    """
    n = q.size
    has_prev = mem[0] != 0.0
    zghal_gradient_into(q, lower, upper, w)
    ok = True
    for i in range(n):
        g = abs(w[i])
        approaching = True if not has_prev else g >= mem[1 + i]
        if approaching:
            c = g
            if c > WEIGHT_CAP:
                c = WEIGHT_CAP
            w[i] = 1.0 + c
        else:
            w[i] = 1.0
        mem[1 + i] = g
        if not (w[i] > 0.0 and np.isfinite(w[i])):
            ok = False
    mem[0] = 1.0
    return ok


def wln_weights(grad_abs: FloatArray, grad_abs_prev: FloatArray | None) -> FloatArray:
    """Chan-Dubey weights: 1 + |dH/dq_i| where |dH/dq_i| is not decreasing, else 1."""
    approaching = (
        np.ones(grad_abs.size, dtype=bool) if grad_abs_prev is None else grad_abs >= grad_abs_prev
    )
    w: FloatArray = np.where(approaching, 1.0 + np.minimum(grad_abs, WEIGHT_CAP), 1.0)
    return w


@njit(cache=True, error_model="numpy")
def resolve_wln(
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
    """qd_ref = J_w+ v = W^-1 J^T (J W^-1 J^T)^-1 v (rad/s), W = chan_dubey_weights.

    v (m/s) the task velocity. p = [q_min (n), q_max (n)] (rad); mem =
    [has_previous, |dH/dq| of the previous step (n)] (1/rad), updated before
    the pseudo-inverse, so also on a SINGULAR step. e_n = zeros. INVALID_STATE
    if a weight is not positive and finite; SINGULAR (qd_ref = 0) when
    J W^-1 J^T is not positive definite.
    """
    m, n = jac.shape
    lower = p[0:n]
    upper = p[n : 2 * n]
    for i in range(n):
        e_n[i] = 0.0
        qd_ref[i] = 0.0
    if not chan_dubey_weights(q, lower, upper, mem, w):
        return INVALID_STATE
    pinv = ws[0 : n * m].reshape((n, m))
    proj = ws[n * m : n * m + n * n].reshape((n, n))
    rest = ws[n * m + n * n :]
    if not weighted_pinv_blas(jac, w, pinv, proj, rest):
        return SINGULAR
    dot_into(pinv, v, qd_ref)
    return OK


def weights_error(w: FloatArray) -> SelfmotionError:
    """What selfmotion.core.pinv reports for a non-positive or non-finite weight."""
    return SelfmotionError(f"every weight w_i must be positive and finite, got {w}")


class WlnResolver:
    """Chan and Dubey's weighted least-norm resolver (no null-space term)."""

    def __init__(
        self,
        lower: FloatArray,
        upper: FloatArray,
        settings: WlnSettings | None = None,
        name: str = "wln",
    ) -> None:
        self.settings = settings or WlnSettings()
        self.lower, self.upper = check_limits(lower, upper)
        self.name = name
        self._alpha = alpha_vector(self.settings.alpha)
        self.memory = np.zeros(memory_size(self.lower.size))
        self._params = self.kernel_spec(self.lower.size).params

    def kernel_spec(self, n: int) -> KernelSpec:
        """resolve_wln's p = [q_min, q_max]; memory [has_previous, |dH/dq| previous]."""
        if n != self.lower.size:
            raise SelfmotionError(f"the resolver has {self.lower.size} joints, not {n}")
        return KernelSpec(resolve_wln, np.concatenate([self.lower, self.upper]), memory_size(n))

    def reset(self) -> None:
        self.memory[:] = 0.0

    def weights(self, q: FloatArray) -> FloatArray:
        """W for this step; remembers |dH/dq| for the next one."""
        w = np.ones(self.lower.size)
        chan_dubey_weights(
            np.ascontiguousarray(q, dtype=float), self.lower, self.upper, self.memory, w
        )
        return w

    def resolve(self, inp: ResolverInput) -> Resolution:
        v = task_velocity(inp, self._alpha)
        status, qd_ref, w, e_n = call_kernel(resolve_wln, self._params, self.memory, inp, v)
        if status == INVALID_STATE:
            raise weights_error(w)
        if status != OK:
            return no_reference(inp, SINGULAR_MESSAGE, w)
        return Resolution(qd_ref=qd_ref, w=w, e_n=e_n)
