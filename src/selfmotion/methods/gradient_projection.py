"""Gradient projection (Liegeois 1977), the classic null-space method.

    qd_ref = J+ v + (I - J+ J) (k0 grad H(q) + qd_c)                 (rad/s)

with J+ = J^T (J J^T)^-1, v = xd_d + alpha e (m/s) and Liegeois' joint-range
criterion H(q) = (1/n) sum_i ((q_i - a_i)/(a_i - q_i^max))^2, a_i the mid-range.
k0 < 0 descends H, i.e. pulls every joint toward the middle of its range.
qd_c is the obstacle push of selfmotion.methods.obstacle_constraint (gain
k_clear), present only when the resolver is given clearance rows
(``use_clearance``, as the benchmark does for a scenario with a scene).

Reference: A. Liegeois, "Automatic supervisory control of the configuration
and behavior of multibody mechanisms", IEEE Trans. SMC-7(12), 868-871, 1977
(the paper's ref. 7). Known weaknesses: no guarantee that limits are kept when
the task itself drives a joint there; the result depends on the gain k0; J+
grows without bound near a singularity (reported as status SINGULAR).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.jit import njit
from selfmotion.core.lapack import dot_into
from selfmotion.core.pinv import weighted_pinv_blas
from selfmotion.core.status import OK, SINGULAR
from selfmotion.core.validation import FloatArray
from selfmotion.methods.base import Resolution, ResolverInput
from selfmotion.methods.common import (
    SINGULAR_MESSAGE,
    alpha_vector,
    call_kernel,
    check_limits,
    no_reference,
    range_gradient_into,
    task_velocity,
)
from selfmotion.methods.kernel import KernelSpec
from selfmotion.methods.obstacle_constraint import (
    K_CLEAR,
    ClearanceRows,
    clearance_params,
    clearance_push_into,
)

__all__ = [
    "GradientProjectionResolver",
    "GradientProjectionSettings",
    "resolve_gradient_projection",
]


@njit(cache=True, error_model="numpy")
def resolve_gradient_projection(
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
    """qd_ref = J+ v + (I - J+ J) (k0 grad H(q) + qd_c) (rad/s), J+ = J^T (J J^T)^-1.

    grad H is Liegeois' joint-range gradient (1/rad, range_criterion_gradient)
    and v (m/s) the task velocity. p = [k0 (rad^2/s), q_min (n), q_max (n)]
    (rad) followed by the clearance tail of obstacle_constraint.clearance_params
    (qd_c from the obstacle rows of beta; none when its rows are empty); no
    memory (mem is empty). w = ones, e_n = zeros; SINGULAR (qd_ref
    = 0) when J J^T is not positive definite.
    """
    m, n = jac.shape
    k0 = p[0]
    lower = p[1 : 1 + n]
    upper = p[1 + n : 1 + 2 * n]
    for i in range(n):
        w[i] = 1.0
        e_n[i] = 0.0
        qd_ref[i] = 0.0
    pinv = ws[0 : n * m].reshape((n, m))
    proj = ws[n * m : n * m + n * n].reshape((n, n))
    o = n * m + n * n
    gh = ws[o : o + n]
    ng = ws[o + n : o + 2 * n]
    rest = ws[o + 2 * n :]
    if not weighted_pinv_blas(jac, w, pinv, proj, rest):
        return SINGULAR
    range_gradient_into(q, lower, upper, gh)
    dot_into(proj, gh, ng)  # the products by BLAS, as numpy's @ in the old resolver
    dot_into(pinv, v, qd_ref)
    for r in range(n):
        qd_ref[r] = qd_ref[r] + k0 * ng[r]
    tail = p[1 + 2 * n :]
    if tail[2] > tail[1]:  # obstacle rows: project qd_c separately, so that a run
        # without them keeps the arithmetic of the frozen logs bit for bit
        for r in range(n):
            gh[r] = 0.0
        clearance_push_into(tail, beta, grad, gh)
        dot_into(proj, gh, ng)
        for r in range(n):
            qd_ref[r] = qd_ref[r] + ng[r]
    return OK


@dataclass(frozen=True)
class GradientProjectionSettings:
    """alpha: task gain (1/s); k0: null-space gain on grad H (rad^2/s, negative
    descends H); k_clear: gain of the obstacle push (rad^2/(m s), >= 0; acts only
    with clearance rows, obstacle_constraint)."""

    alpha: tuple[float, ...] = (2.0, 2.0, 2.0)
    k0: float = -10.0
    k_clear: float = K_CLEAR

    def __post_init__(self) -> None:
        alpha_vector(self.alpha)
        if not np.isfinite(self.k0):
            raise SelfmotionError("k0 must be finite")
        if not np.isfinite(self.k_clear) or self.k_clear < 0.0:
            raise SelfmotionError(f"k_clear must be a finite number >= 0, got {self.k_clear!r}")


class GradientProjectionResolver:
    """Liegeois' gradient projection with the joint-range criterion."""

    def __init__(
        self,
        lower: FloatArray,
        upper: FloatArray,
        settings: GradientProjectionSettings | None = None,
        name: str = "gradient_projection",
    ) -> None:
        self.settings = settings or GradientProjectionSettings()
        self.lower, self.upper = check_limits(lower, upper)
        self.name = name
        self._alpha = alpha_vector(self.settings.alpha)
        self.memory = np.zeros(0)
        self.clearance: ClearanceRows | None = None
        self._params = self.kernel_spec(self.lower.size).params

    def use_clearance(self, rows: ClearanceRows | None) -> None:
        """Push away from the obstacles of these subtask rows (qd_c, obstacle_constraint)."""
        self.clearance = rows
        self._params = self.kernel_spec(self.lower.size).params

    def kernel_spec(self, n: int) -> KernelSpec:
        """resolve_gradient_projection's p = [k0, q_min, q_max, clearance tail]; no memory."""
        if n != self.lower.size:
            raise SelfmotionError(f"the resolver has {self.lower.size} joints, not {n}")
        tail = clearance_params(self.clearance, self.settings.k_clear)
        params = np.concatenate([[float(self.settings.k0)], self.lower, self.upper, tail])
        return KernelSpec(resolve_gradient_projection, params, 0)

    def reset(self) -> None:
        """Stateless (the memory is empty)."""
        self.memory[:] = 0.0

    def resolve(self, inp: ResolverInput) -> Resolution:
        status, qd_ref, w, e_n = call_kernel(
            resolve_gradient_projection,
            self._params,
            self.memory,
            inp,
            task_velocity(inp, self._alpha),
        )
        if status != OK:
            return no_reference(inp, SINGULAR_MESSAGE)
        return Resolution(qd_ref=qd_ref, w=w, e_n=e_n)
