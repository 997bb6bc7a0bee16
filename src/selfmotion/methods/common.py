"""Pieces shared by the baseline resolvers: the task velocity, damped inverses,
joint-limit criteria and the "no reference" answer.

Every baseline tracks the same closed-loop task velocity as the APF
controllers (the first term of the paper's (37)):

    v = xd_d + alpha e,   e = x_d - x  (34)        (m/s)

so the only difference between methods is how v and the subtasks are mapped
to qd_ref (rad/s).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.jit import njit
from selfmotion.core.validation import FloatArray, check_positive
from selfmotion.core.workspace import workspace_size
from selfmotion.methods.base import Resolution, ResolverInput, StepStatus

__all__ = [
    "SINGULAR_MESSAGE",
    "WEIGHT_CAP",
    "alpha_vector",
    "call_kernel",
    "check_limits",
    "damped_inverse",
    "no_reference",
    "range_criterion",
    "range_criterion_gradient",
    "range_gradient_into",
    "task_gain",
    "task_velocity",
    "zghal_criterion",
    "zghal_gradient",
    "zghal_gradient_into",
]

# A weight / criterion value that stands for "infinite" at a joint limit, so
# that W stays finite (the weighted pseudo-inverse (6) needs 0 < w_i < inf).
WEIGHT_CAP = 1e8

# The message of a SINGULAR step of the pseudo-inverse methods (selfmotion.core.pinv's).
SINGULAR_MESSAGE = "the Jacobian is singular: J W^-1 J^T is not positive definite"


def call_kernel(
    kernel: Callable[..., int],
    params: FloatArray,
    mem: FloatArray,
    inp: ResolverInput,
    v: FloatArray,
    ws: FloatArray | None = None,
) -> tuple[int, FloatArray, FloatArray, FloatArray]:
    """Run a method kernel (methods.kernel contract) on ``inp``: (status, qd_ref, w, e_n).

    The outputs and a scratch ``ws`` are allocated here (or ``ws`` given, for a
    kernel that reads the torque map at its head), so the kernel itself
    allocates nothing; ``mem`` is updated in place.
    """
    n = inp.q.size
    beta = np.ascontiguousarray(inp.subtasks.beta, dtype=float)
    grad = np.ascontiguousarray(inp.subtasks.gradient, dtype=float).reshape((beta.size, n))
    if ws is None:
        ws = np.empty(workspace_size(n, beta.size))
    qd_ref = np.zeros(n)
    w = np.ones(n)
    e_n = np.zeros(n)
    status = kernel(
        params,
        mem,
        ws,
        np.ascontiguousarray(inp.q, dtype=float),
        np.ascontiguousarray(inp.qd, dtype=float),
        np.ascontiguousarray(inp.kin.jacobian, dtype=float),
        np.ascontiguousarray(inp.kin.axes, dtype=float),
        beta,
        grad,
        np.ascontiguousarray(v, dtype=float),
        float(inp.dt),
        qd_ref,
        w,
        e_n,
    )
    return int(status), qd_ref, w, e_n


@njit(cache=True, error_model="numpy")
def range_gradient_into(
    q: np.ndarray, lower: np.ndarray, upper: np.ndarray, out: np.ndarray
) -> None:
    """out = dH/dq of Liegeois' joint-range criterion (see range_criterion_gradient)."""
    n = q.size
    for i in range(n):
        mid = 0.5 * (upper[i] + lower[i])
        half = 0.5 * (upper[i] - lower[i])
        out[i] = 2.0 * (q[i] - mid) / (n * (half * half))


@njit(cache=True, error_model="numpy")
def zghal_gradient_into(
    q: np.ndarray, lower: np.ndarray, upper: np.ndarray, out: np.ndarray
) -> None:
    """out = dH/dq of Zghal et al.'s criterion, capped at +-WEIGHT_CAP (see zghal_gradient)."""
    for i in range(q.size):
        span = upper[i] - lower[i]
        u = upper[i] - q[i]
        lo = q[i] - lower[i]
        num = span * span * (2.0 * q[i] - upper[i] - lower[i])
        if u > 0.0 and lo > 0.0:
            g = num / (4.0 * (u * u) * (lo * lo))
        else:
            g = np.sign(num) * WEIGHT_CAP
        if g < -WEIGHT_CAP:
            g = -WEIGHT_CAP
        elif g > WEIGHT_CAP:
            g = WEIGHT_CAP
        out[i] = g


def task_velocity(inp: ResolverInput, alpha: FloatArray) -> FloatArray:
    """v = xd_d + alpha e (m/s, rad/s), the closed-loop task velocity of (37).

    alpha is per axis (3,); on a task of another size m (a pose task,
    selfmotion.tasks.pose) it is :func:`task_gain`'s (m,) vector.
    """
    return inp.xd_d + task_gain(alpha, inp.e.size) * inp.e


def task_gain(alpha: FloatArray, m: int) -> FloatArray:
    """alpha (3,) for a task of m rows: itself for m = 3, (alpha, alpha) for the six
    pose rows (the same per-axis gain on the position and orientation rows, 1/s),
    the common value for a masked task (a per-axis alpha needs all the rows)."""
    a = np.asarray(alpha, dtype=float)
    if a.size == m or a.ndim == 0:
        return a
    if m == 2 * a.size:
        return np.concatenate([a, a])
    if np.all(a == a.flat[0]):
        return np.full(m, float(a.flat[0]))
    raise SelfmotionError(
        f"alpha = {a.tolist()} is per axis, but the task has {m} rows (a mask): give one alpha"
    )


def alpha_vector(alpha: tuple[float, ...] | float) -> FloatArray:
    """alpha as a (3,) vector of positive gains (1/s)."""
    a = np.broadcast_to(np.asarray(alpha, dtype=float), (3,)).copy()
    for v in a:
        check_positive(float(v), "alpha")
    return a


def damped_inverse(jacobian: FloatArray, damping: float) -> FloatArray:
    """J^# = J^T (J J^T + lambda^2 I)^-1 (damped least squares), shape (n, m).

    With damping = 0 this is the Moore-Penrose inverse of a full-row-rank J.
    """
    m = jacobian.shape[0]
    a = jacobian @ jacobian.T + damping**2 * np.eye(m)
    inv: FloatArray = np.asarray(np.linalg.solve(a, jacobian), dtype=float).T
    return inv


def no_reference(
    inp: ResolverInput,
    message: str,
    w: FloatArray | None = None,
    status: StepStatus = StepStatus.SINGULAR,
) -> Resolution:
    """No reference could be formed (SINGULAR by default): zero qd_ref and the reason."""
    n = inp.q.size
    return Resolution(
        qd_ref=np.zeros(n),
        w=np.ones(n) if w is None else w,
        e_n=np.zeros(n),
        status=status,
        message=message,
    )


def check_limits(lower: FloatArray, upper: FloatArray) -> tuple[FloatArray, FloatArray]:
    """lower, upper as float vectors with upper > lower everywhere."""
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    if lo.shape != hi.shape or lo.ndim != 1:
        raise SelfmotionError("joint limits must be two vectors of the same length")
    if not np.all(np.isfinite(lo)) or not np.all(np.isfinite(hi)) or not np.all(hi > lo):
        raise SelfmotionError("every joint needs finite limits with upper > lower")
    return lo, hi


def range_criterion_gradient(q: FloatArray, lower: FloatArray, upper: FloatArray) -> FloatArray:
    """Gradient of Liegeois' joint-range criterion (dimensionless per rad).

    H(q) = (1/n) sum_i ((q_i - a_i) / (a_i - q_i^max))^2, a_i = (q_i^max + q_i^min)/2,
    dH/dq_i = 2 (q_i - a_i) / (n (q_i^max - a_i)^2).
    """
    grad = np.empty(q.size)
    range_gradient_into(
        np.ascontiguousarray(q, dtype=float),
        np.ascontiguousarray(lower, dtype=float),
        np.ascontiguousarray(upper, dtype=float),
        grad,
    )
    return grad


def range_criterion(q: FloatArray, lower: FloatArray, upper: FloatArray) -> float:
    """Liegeois' H(q) = (1/n) sum_i ((q_i - a_i) / (a_i - q_i^max))^2 (dimensionless)."""
    mid = 0.5 * (upper + lower)
    half = 0.5 * (upper - lower)
    return float(np.mean(((q - mid) / half) ** 2))


def zghal_criterion(q: FloatArray, lower: FloatArray, upper: FloatArray) -> float:
    """Zghal et al.'s H(q) = sum_i (q_i^max - q_i^min)^2 / [4 (q_i^max - q_i)(q_i - q_i^min)].

    1 per joint at mid-range, infinite at a limit (dimensionless).
    """
    span = upper - lower
    den = 4.0 * (upper - q) * (q - lower)
    with np.errstate(divide="ignore"):
        terms = np.where(den > 0.0, span**2 / np.where(den > 0.0, den, 1.0), np.inf)
    return float(terms.sum())


def zghal_gradient(q: FloatArray, lower: FloatArray, upper: FloatArray) -> FloatArray:
    """dH/dq_i = span_i^2 (2 q_i - q_i^max - q_i^min) / [4 (q_i^max - q_i)^2 (q_i - q_i^min)^2].

    Capped at +-WEIGHT_CAP at or beyond a limit (1/rad).
    """
    grad = np.empty(np.size(q))
    zghal_gradient_into(
        np.ascontiguousarray(q, dtype=float),
        np.ascontiguousarray(lower, dtype=float),
        np.ascontiguousarray(upper, dtype=float),
        grad,
    )
    return grad
