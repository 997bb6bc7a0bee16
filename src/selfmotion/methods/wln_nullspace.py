"""Weighted least-norm plus a weighted null-space term.

    qd_ref = J_w+ v + (I - J_w+ J) qd_s,   qd_s = W^-1 (k_m grad H2(q) + qd_c)  (rad/s)

W is the Chan-Dubey weight (selfmotion.methods.wln) and H2 = sqrt(det(J J^T))
is the manipulability (the paper's beta_8, (63)), so qd_s climbs H2 in the
metric W; qd_c is the obstacle push of selfmotion.methods.obstacle_constraint
(gain k_clear), present only with clearance rows (``use_clearance``). This
is the solution of min (qd - qd_s)^T W (qd - qd_s) s.t. J qd = v;
W = I gives plain gradient projection on H2.

This is the idea of J. Xiang, C. Zhong and W. Wei, "General-weighted
least-norm control for redundant manipulators", IEEE Trans. Robot. 26(4),
660-669, 2010 (the paper's ref. 17) as reconstructed in our algorithm notes;
we could not check it against that paper, so it is named for what it is:
"WLN + weighted null-space term", not GWLN. Known weaknesses: those of WLN
plus the gain k_m, which has to be scaled against the task by hand.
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
    alpha_vector,
    call_kernel,
    check_limits,
    no_reference,
    task_velocity,
)
from selfmotion.methods.kernel import KernelSpec
from selfmotion.methods.obstacle_constraint import (
    K_CLEAR,
    ClearanceRows,
    clearance_params,
    clearance_push_into,
)
from selfmotion.methods.wln import chan_dubey_weights, memory_size, weights_error
from selfmotion.subtasks.manipulability import manipulability_gradient

__all__ = ["WlnNullspaceResolver", "WlnNullspaceSettings", "resolve_wln_nullspace"]


@dataclass(frozen=True)
class WlnNullspaceSettings:
    """alpha: task gain (1/s); km: gain on grad H2 (rad^2 / (m^3 s) for m = 3), >= 0;
    k_clear: gain of the obstacle push (rad^2/(m s), >= 0; acts only with
    clearance rows, obstacle_constraint)."""

    alpha: tuple[float, ...] = (2.0, 2.0, 2.0)
    km: float = 20.0
    k_clear: float = K_CLEAR

    def __post_init__(self) -> None:
        alpha_vector(self.alpha)
        if not np.isfinite(self.km) or self.km < 0.0:
            raise SelfmotionError("km must be a finite number >= 0")
        if not np.isfinite(self.k_clear) or self.k_clear < 0.0:
            raise SelfmotionError(f"k_clear must be a finite number >= 0, got {self.k_clear!r}")


@njit(cache=True, error_model="numpy")
def resolve_wln_nullspace(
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
    """qd_ref = J_w+ v + (I - J_w+ J) qd_s, qd_s = k_m W^-1 grad H2 (rad/s).

    W = chan_dubey_weights (wln), H2 = sqrt(det J J^T) (63) with its gradient
    (m^3/rad) computed here from J and the joint axes
    (subtasks.manipulability.manipulability_gradient; the subtask rows are not used), v (m/s)
    the task velocity. p = [k_m, q_min (n), q_max (n)] and the clearance tail
    of obstacle_constraint.clearance_params (qd_c, none when its rows are
    empty); mem as resolve_wln's
    ([has_previous, previous |dH/dq| (n)], updated before the pseudo-inverse).
    On a task of m != 3 rows (selfmotion.tasks.pose) the gradient is the
    subtasks' manipulability row (63) instead (row n of grad, after the joint
    limits). e_n = zeros. INVALID_STATE for a non-finite weight, SINGULAR (qd_ref = 0)
    when J W^-1 J^T is not positive definite.
    """
    m, n = jac.shape
    km = p[0]
    lower = p[1 : 1 + n]
    upper = p[1 + n : 1 + 2 * n]
    for i in range(n):
        e_n[i] = 0.0
        qd_ref[i] = 0.0
    if not chan_dubey_weights(q, lower, upper, mem, w):
        return INVALID_STATE
    pinv = ws[0 : n * m].reshape((n, m))
    proj = ws[n * m : n * m + n * n].reshape((n, n))
    o = n * m + n * n
    qs = ws[o : o + n]
    ns = ws[o + n : o + 2 * n]
    rest = ws[o + 2 * n :]
    if not weighted_pinv_blas(jac, w, pinv, proj, rest):
        return SINGULAR
    if m == 3:
        manipulability_gradient(jac, axes, qs, rest)
    elif grad.shape[0] > n:
        # A pose task's rows are not the position Jacobian the formula of (63)
        # differentiates: take the paper's beta_8 row (63) of the subtasks
        # (joint limits n rows, then manipulability: control.build.paper_subtasks).
        for i in range(n):
            qs[i] = grad[n, i]
    else:
        return INVALID_STATE
    tail = p[1 + 2 * n :]
    if tail[2] > tail[1]:  # obstacle rows; without them the frozen logs' arithmetic
        for i in range(n):
            qs[i] = km * qs[i]
        clearance_push_into(tail, beta, grad, qs)
        for i in range(n):
            qs[i] = qs[i] / w[i]
    else:
        for i in range(n):
            qs[i] = km * qs[i] / w[i]
    dot_into(pinv, v, qd_ref)  # the products by BLAS, as numpy's @ in the old resolver
    dot_into(proj, qs, ns)
    for r in range(n):
        qd_ref[r] = qd_ref[r] + ns[r]
    return OK


class WlnNullspaceResolver:
    """Chan-Dubey W with a W^-1-weighted manipulability gradient in the null space."""

    def __init__(
        self,
        lower: FloatArray,
        upper: FloatArray,
        settings: WlnNullspaceSettings | None = None,
        name: str = "wln_nullspace",
    ) -> None:
        self.settings = settings or WlnNullspaceSettings()
        self.lower, self.upper = check_limits(lower, upper)
        self._alpha = alpha_vector(self.settings.alpha)
        self.name = name
        self.memory = np.zeros(memory_size(self.lower.size))
        self.clearance: ClearanceRows | None = None
        self._params = self.kernel_spec(self.lower.size).params

    def use_clearance(self, rows: ClearanceRows | None) -> None:
        """Push away from the obstacles of these subtask rows (qd_c, obstacle_constraint)."""
        self.clearance = rows
        self._params = self.kernel_spec(self.lower.size).params

    def kernel_spec(self, n: int) -> KernelSpec:
        """resolve_wln_nullspace's p = [k_m, q_min, q_max, clearance tail]; memory as WLN's."""
        if n != self.lower.size:
            raise SelfmotionError(f"the resolver has {self.lower.size} joints, not {n}")
        tail = clearance_params(self.clearance, self.settings.k_clear)
        params = np.concatenate([[float(self.settings.km)], self.lower, self.upper, tail])
        return KernelSpec(resolve_wln_nullspace, params, memory_size(n))

    def reset(self) -> None:
        self.memory[:] = 0.0

    def resolve(self, inp: ResolverInput) -> Resolution:
        v = task_velocity(inp, self._alpha)
        status, qd_ref, w, e_n = call_kernel(
            resolve_wln_nullspace, self._params, self.memory, inp, v
        )
        if status == INVALID_STATE:
            raise weights_error(w)
        if status != OK:
            return no_reference(inp, SINGULAR_MESSAGE, w)
        return Resolution(qd_ref=qd_ref, w=w, e_n=e_n)
