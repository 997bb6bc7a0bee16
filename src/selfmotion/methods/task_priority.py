"""Singularity-robust task priority (Chiaverini 1997) with the APF subtasks
as the secondary task.

    qd_ref = J1^# v1 + (I - J1+ J1) J2^# v2                           (rad/s)

* primary task: J1 = J (3 x n), v1 = xd_d + alpha e (m/s), J1^# the damped
  inverse with the variable damping of selfmotion.methods.dls;
* secondary task: the paper's auxiliary signals y_i = exp(-k_s beta_i) (22)
  over every subtask (joint limits (62), manipulability (63)), J2 = the stack
  of J_si = dy_i/dq (27) (j x n), and v2 = -k_h y, which drives every y_i
  toward 0, i.e. every beta_i up; J2^# = J2^T (J2 J2^T + lambda2^2 I)^-1;
* I - J1+ J1 is the exact projector onto null(J), J1+ the SVD pseudo-inverse
  (core.lapack.pinv_projector, numpy's pinv: singular values below 1e-15
  sigma_max count as zero). For full-row-rank J it equals
  I - J^T (J J^T)^-1 J; where J has lost rank it is the projector onto the
  larger null space, so the step stays defined and OK at a singularity (the
  primary task is damped there): the method is singularity-robust.

Unlike the classical priority law of Nakamura et al., the secondary task is
solved on its own and then projected, so there are no algorithmic
singularities where J2 N1 loses rank; the price is that the secondary task
is not met exactly even when it could be.

Reference: S. Chiaverini, "Singularity-robust task-priority redundancy
resolution for real-time kinematic control of robot manipulators", IEEE
Trans. Robot. Autom. 13(3), 398-410, 1997 (the paper's ref. 9).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from selfmotion.core.jit import njit
from selfmotion.core.lapack import damped_solve, dot_into, pinv_projector
from selfmotion.core.status import OK, SINGULAR
from selfmotion.core.validation import FloatArray, check_positive
from selfmotion.methods.base import Resolution, ResolverInput
from selfmotion.methods.common import alpha_vector, call_kernel, no_reference, task_velocity
from selfmotion.methods.dls import DAMPED_SINGULAR_MESSAGE, DlsSettings, damping_schedule
from selfmotion.methods.kernel import KernelSpec
from selfmotion.subtasks.apf import apf_jacobians, auxiliary_signals

__all__ = ["TaskPriorityResolver", "TaskPrioritySettings", "resolve_task_priority"]


@dataclass(frozen=True)
class TaskPrioritySettings:
    """alpha (1/s); ks: APF constant of (22); kh: secondary gain (1/s);
    lambda2: damping of J2^# (> 0: J2 has more rows than columns);
    primary: damping schedule of J1^# (see DlsSettings)."""

    alpha: tuple[float, ...] = (2.0, 2.0, 2.0)
    ks: float = 5.0
    kh: float = 1.0
    lambda2: float = 0.1
    primary: DlsSettings = field(default_factory=DlsSettings)

    def __post_init__(self) -> None:
        alpha_vector(self.alpha)
        check_positive(self.ks, "k_s")
        check_positive(self.kh, "k_h")
        check_positive(self.lambda2, "lambda2")


@njit(cache=True, error_model="numpy")
def resolve_task_priority(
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
    """qd_ref = J^# v + (I - J+ J) J2^# v2 (rad/s), Chiaverini's SR task priority.

    J^# = J^T (J J^T + lambda^2 I)^-1 with lambda = dls.damping_schedule (m/rad),
    v (m/s) the task velocity; y_i = exp(-k_s beta_i) (22), J2 = the rows
    -k_s y_i d beta_i/dq (27) (1/rad), v2 = -k_h y (1/s), J2^# = J2^T (J2 J2^T
    + lambda2^2 I)^-1; I - J+ J with J+ the SVD pseudo-inverse (defined, and
    the projector onto null(J), also where J has lost rank).
    p = [k_s, k_h (1/s), lambda2, schedule, lambda0 (m/rad), threshold]; no
    memory. w = ones, e_n = zeros. SINGULAR (qd_ref = 0) only for a
    non-finite J or subtask (a solve or the SVD fails).
    """
    n = jac.shape[1]
    nb = beta.size
    ks = p[0]
    kh = p[1]
    lambda2 = p[2]
    for i in range(n):
        w[i] = 1.0
        e_n[i] = 0.0
        qd_ref[i] = 0.0
    proj = ws[0 : n * n].reshape((n, n))
    o = n * n
    j2 = ws[o : o + nb * n].reshape((nb, n))
    o += nb * n
    v2 = ws[o : o + nb]
    o += nb
    sec = ws[o : o + n]
    o += n
    nsec = ws[o : o + n]
    o += n
    rest = ws[o:]
    lam = damping_schedule(jac, p[3], p[4], p[5], rest)
    if not damped_solve(jac, lam, v, qd_ref, rest):
        for i in range(n):
            qd_ref[i] = 0.0
        return SINGULAR
    if not pinv_projector(jac, proj, rest):
        for i in range(n):
            qd_ref[i] = 0.0
        return SINGULAR
    for i in range(nb):
        y = np.exp(-ks * beta[i])
        a = -ks * y
        for j in range(n):
            j2[i, j] = a * grad[i, j]
        v2[i] = -kh * y
    if not damped_solve(j2, lambda2, v2, sec, rest):
        for i in range(n):
            qd_ref[i] = 0.0
        return SINGULAR
    dot_into(proj, sec, nsec)
    for r in range(n):
        qd_ref[r] = qd_ref[r] + nsec[r]
    return OK


class TaskPriorityResolver:
    """Chiaverini's SR task priority: task first, APF subtasks projected second."""

    def __init__(
        self, settings: TaskPrioritySettings | None = None, name: str = "task_priority"
    ) -> None:
        self.settings = settings or TaskPrioritySettings()
        self.name = name
        self._alpha = alpha_vector(self.settings.alpha)
        self.memory = np.zeros(0)
        self._params = self.kernel_spec(0).params

    def kernel_spec(self, n: int) -> KernelSpec:
        """resolve_task_priority's p = [k_s, k_h, lambda2, schedule, lambda0, threshold]."""
        s = self.settings
        params = np.concatenate([[s.ks, s.kh, s.lambda2], s.primary.params()])
        return KernelSpec(resolve_task_priority, params, 0)

    def reset(self) -> None:
        """Stateless (the memory is empty)."""
        self.memory[:] = 0.0

    def secondary(self, inp: ResolverInput) -> tuple[FloatArray, FloatArray]:
        """J2 (j x n) and v2 = -k_h y (j,) from the subtasks at this step."""
        s = self.settings
        y = auxiliary_signals(inp.subtasks.beta, s.ks)
        j2 = apf_jacobians(y, inp.subtasks.gradient, s.ks)
        return j2, -s.kh * y

    def resolve(self, inp: ResolverInput) -> Resolution:
        v = task_velocity(inp, self._alpha)
        status, qd_ref, w, e_n = call_kernel(
            resolve_task_priority, self._params, self.memory, inp, v
        )
        if status != OK:
            return no_reference(inp, DAMPED_SINGULAR_MESSAGE)
        return Resolution(qd_ref=qd_ref, w=w, e_n=e_n)
