"""Damped least squares with variable damping (Nakamura and Hanafusa 1986;
Wampler 1986), the classic singularity-robust inverse.

    qd_ref = J^T (J J^T + lambda^2 I)^-1 v = sum_i sigma_i/(sigma_i^2 + lambda^2) v_i u_i^T v

with v = xd_d + alpha e (m/s). The damping lambda (m/rad) grows only near a
singularity, by one of two schedules:

* ``"manipulability"`` (Nakamura): lambda = lambda0 (1 - w/w0)^2 for w < w0,
  else 0, with w = sqrt(det(J J^T)) (the paper's beta_8, (63)), m^3;
* ``"sigma_min"`` (Maciejewski / Chiaverini): lambda^2 = lambda0^2 (1 - (sigma_min/eps)^2)
  for sigma_min < eps, else 0; sigma_min is J's smallest singular value (m/rad).

References: Y. Nakamura and H. Hanafusa, "Inverse kinematic solutions with
singularity robustness for robot manipulator control", ASME J. Dyn. Syst. Meas.
Control 108, 163-171, 1986; C. W. Wampler, "Manipulator inverse kinematic
solutions based on vector formulations and damped least-squares methods",
IEEE Trans. SMC 16(1), 93-101, 1986. Known weaknesses: a tracking error near
singularities, and no joint-limit handling at all (that is the point of
including it: it shows what the subtasks buy).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.jit import njit
from selfmotion.core.lapack import (
    damped_solve,
    determinant,
    gram_into,
    py_pow,
    smallest_singular_value,
)
from selfmotion.core.status import OK, SINGULAR
from selfmotion.core.validation import FloatArray, check_positive
from selfmotion.methods.base import Resolution, ResolverInput
from selfmotion.methods.common import alpha_vector, call_kernel, no_reference, task_velocity
from selfmotion.methods.kernel import KernelSpec

__all__ = [
    "DAMPED_SINGULAR_MESSAGE",
    "SCHEDULE_CODES",
    "DlsResolver",
    "DlsSettings",
    "Schedule",
    "damping_schedule",
    "resolve_dls",
    "variable_damping",
]

Schedule = Literal["manipulability", "sigma_min"]

# The schedule as the kernels' parameter p[0].
SCHEDULE_CODES: dict[str, float] = {"manipulability": 0.0, "sigma_min": 1.0}

# Message of a DLS step whose damped Gram matrix failed its Cholesky test
# (only for a non-finite J: with lambda > 0 at a singularity it is positive definite).
DAMPED_SINGULAR_MESSAGE = "J J^T + lambda^2 I is not positive definite (non-finite Jacobian?)"


@dataclass(frozen=True)
class DlsSettings:
    """alpha (1/s); lambda0: peak damping (m/rad); threshold: w0 (m^3) or eps (m/rad)."""

    alpha: tuple[float, ...] = (2.0, 2.0, 2.0)
    schedule: Schedule = "sigma_min"
    lambda0: float = 0.05
    threshold: float = 0.05

    def __post_init__(self) -> None:
        alpha_vector(self.alpha)
        check_positive(self.lambda0, "lambda0")
        check_positive(self.threshold, "threshold")
        if self.schedule not in ("manipulability", "sigma_min"):
            raise SelfmotionError(
                f"unknown damping schedule {self.schedule!r}: use 'manipulability' or 'sigma_min'"
            )

    def params(self) -> FloatArray:
        """[schedule code, lambda0, threshold], the kernels' damping parameters."""
        return np.array([SCHEDULE_CODES[self.schedule], self.lambda0, self.threshold])


@njit(cache=True, error_model="numpy")
def damping_schedule(
    jac: np.ndarray, schedule: float, lambda0: float, threshold: float, ws: np.ndarray
) -> float:
    """lambda (m/rad) for J (3, n): the variable damping of the module docstring.

    schedule 0 (manipulability): w = sqrt(max(det J J^T, 0)), lambda =
    lambda0 (1 - w/w0)^2 for w < w0 = threshold, else 0. schedule 1
    (sigma_min): lambda = lambda0 sqrt(1 - (sigma_min/eps)^2) for sigma_min <
    eps = threshold, else 0. Bitwise the numpy formula (variable_damping's
    docstring): J J^T, det and the SVD are numpy's BLAS / LAPACK calls. Uses
    about 2 m n + 10 m + 200 entries of ws.
    """
    m = jac.shape[0]
    if schedule == 0.0:
        a = ws[0 : m * m].reshape((m, m))
        gram_into(jac, a, ws[m * m : m * m + 8])
        det = determinant(a, ws[m * m + 8 :])
        w = np.sqrt(det if det > 0.0 else 0.0)
        if w >= threshold:
            return 0.0
        return lambda0 * py_pow(1.0 - w / threshold, 2.0)
    sigma_min = smallest_singular_value(jac, ws)
    if sigma_min >= threshold:
        return 0.0
    return lambda0 * np.sqrt(1.0 - py_pow(sigma_min / threshold, 2.0))


def variable_damping(jacobian: FloatArray, settings: DlsSettings) -> float:
    """lambda (m/rad) for this J under ``settings.schedule`` (damping_schedule)."""
    jac = np.ascontiguousarray(jacobian, dtype=float)
    ws = np.empty(8 * jac.size + 1024)  # dgesdd needs its optimal work (about 200 for 3 x 7)
    return float(
        damping_schedule(
            jac, SCHEDULE_CODES[settings.schedule], settings.lambda0, settings.threshold, ws
        )
    )


@njit(cache=True, error_model="numpy")
def resolve_dls(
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
    """qd_ref = J^T (J J^T + lambda^2 I)^-1 v (rad/s), lambda = damping_schedule (m/rad).

    v (m/s) the task velocity. p = [schedule (0 manipulability, 1 sigma_min),
    lambda0 (m/rad), threshold (m^3 or m/rad)]; mem = [lambda of this step]
    (written, never read: the schedule has no memory). w = ones, e_n =
    zeros. SINGULAR (qd_ref = 0) only if J J^T + lambda^2 I fails its Cholesky
    test, i.e. for a non-finite J.
    """
    n = jac.shape[1]
    for i in range(n):
        w[i] = 1.0
        e_n[i] = 0.0
        qd_ref[i] = 0.0
    lam = damping_schedule(jac, p[0], p[1], p[2], ws)
    mem[0] = lam
    if not damped_solve(jac, lam, v, qd_ref, ws):
        for i in range(n):
            qd_ref[i] = 0.0
        return SINGULAR
    return OK


class DlsResolver:
    """Damped least squares; never reports SINGULAR (the damping keeps J^# bounded)."""

    def __init__(self, settings: DlsSettings | None = None, name: str = "dls") -> None:
        self.settings = settings or DlsSettings()
        self.name = name
        self._alpha = alpha_vector(self.settings.alpha)
        self.memory = np.zeros(1)
        self._params = self.settings.params()

    def kernel_spec(self, n: int) -> KernelSpec:
        """resolve_dls's p = [schedule, lambda0, threshold]; memory [lambda of the last step]."""
        return KernelSpec(resolve_dls, self.settings.params(), 1)

    @property
    def last_damping(self) -> float:
        """lambda (m/rad) of the last step, 0 after reset."""
        return float(self.memory[0])

    def reset(self) -> None:
        self.memory[:] = 0.0

    def resolve(self, inp: ResolverInput) -> Resolution:
        v = task_velocity(inp, self._alpha)
        status, qd_ref, w, e_n = call_kernel(resolve_dls, self._params, self.memory, inp, v)
        if status != OK:
            return no_reference(inp, DAMPED_SINGULAR_MESSAGE)
        return Resolution(qd_ref=qd_ref, w=w, e_n=e_n)
