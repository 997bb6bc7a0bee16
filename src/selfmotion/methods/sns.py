"""Saturation in the Null Space (SNS), velocity level, with task scaling.

The task is the closed-loop velocity v = xd_d + alpha e (m/s) of every other
method; the joint velocities (rad/s) must satisfy the box lb(q) <= qd <= ub(q)
of :mod:`selfmotion.methods.joint_bounds` (margin inside the limits,
braking-distance bound sqrt(2 a d) on the *actual* position, one-step bound
d / dt, velocity limit and, by default, the rate limit on the command), so
that the joint limits hold in the dynamic loop and not only for qd_ref.

Algorithm (the velocity-level SNS with task scaling of Flacco, De Luca and
Khatib, ICRA 2012 and T-RO 2015, as reconstructed from the papers' description;
the paper text was not available to check step numbering here), with
W = diag(w_i), w_i in {0, 1} the enabled joints and qd_N the velocity of the
saturated joints:

    W = I, qd_N = qd_0, s* = -1 (no feasible scaling yet)
    repeat
        a  = (J W)^# v,   b = qd_N - (J W)^# J qd_N,   qd = a + b
        if lb <= qd <= ub: return qd, s = 1                      (nothing (more) to saturate)
        for every enabled joint i with a_i != 0:
            [S_i^min, S_i^max] = sorted((lb_i - b_i)/a_i, (ub_i - b_i)/a_i)
        s_max = min_i S_i^max,  s_min = max_i S_i^min,  j = argmin_i S_i^max   (most critical joint)
        if s_min <= s_max and s_max >= 0 and s_min <= 1:          (some s in [0, 1] is feasible)
            s = min(1, s_max); if s > s*: s*, W*, qd_N* = s, W, qd_N      (keep the best scaling)
        W_jj = 0,  qd_N,j = ub_j if a_j > 0 else lb_j       (saturate j at the bound it hits)
        if rank(J W) < m: W, qd_N = W*, qd_N*;  return s* a + b      (scaled task, best found)

so that, whenever the result is feasible, J qd = s v (J (J W)^# = I while
J W has full row rank, and J b = 0) with the largest s <= 1 the search found,
and the saturated joints sit exactly on their bounds. qd_0 is the optional
secondary task: qd_0 = k0 grad H(q) with H Liegeois' joint-range criterion
(baselines/common.py; ``null_gain`` k0 in rad^2/s, 0 = off, the default), the
gradient-projection term; it acts on the enabled joints only, through the
null space of the enabled part of J (our extension: the same update
qd = qd_N + (J W)^# (s v - J qd_N), with qd_N initialised to qd_0 instead of 0).

Rate limit. With the rate limit of the box (on by default: without it SNS's
saturation switching makes qd_ref jump and the M qdd_ref feed-forward of (41)
reached 3-8 kN m on WAM toward-limit scenarios), the box is a window around
the previous command qd_p and no longer contains qd = 0, which is what the
scaling falls back on at s = 0. SNS is then run, unchanged, on the increment
delta = qd - qd_p: task v - J qd_p, box [lb - qd_p, ub - qd_p] (which contains
0 whenever qd_p is inside the position box), secondary velocity
clip(qd_0 - qd_p) into that box. So J qd = J qd_p + s (v - J qd_p): s = 1
is the full task, s = 0 keeps the previous task velocity; when nothing
saturates, qd = J^+ v + N clip(qd_0 - qd_p) + N qd_p, which is J^+ v (+ N qd_0)
as soon as the window allows. Without the rate limit qd_p is replaced by 0 and
this is the paper's algorithm on qd itself.

Changes against the paper: (1) a joint with |a_i| < 1e-12 does not limit s
when b_i is inside its bounds; when b_i is outside (possible only with a
secondary task, or when the arm is past the margin so that 0 is not in the
box) it is the most critical joint (S_i^max = -inf) and is saturated first;
(2) rank(J W) < m is decided on the smallest singular value of J W, below
``rank_tol`` (1e-5 m/rad); (3) if no feasible scaling was found at all
(the box cannot be met even with s = 0, e.g. several joints past their margin
at once), the command is the last iterate clipped into the box and the task
equation is given up (``Sns.feasible`` is False); (4) an exactly singular J
with nothing saturated is reported SINGULAR, as by the other methods; (5) the
tolerance 1e-12 rad/s on the box check.

Compiled form (``kernel_spec``): methods/sns_kernel.py, the same box, increment
form and loop in numba, with (J W)^# from a one-sided Jacobi SVD instead of
LAPACK's (the one numerical difference; docs/safe_qp_compiled.md, "SNS"), so
the compiled loop and the real-time step run SNS. The Python path is unchanged.

References: F. Flacco, A. De Luca and O. Khatib, "Motion control of redundant
robots under joint constraints: Saturation in the Null Space", ICRA 2012,
285-292; "Control of redundant robots under hard joint constraints:
Saturation in the null space", IEEE Trans. Robotics 31(3), 637-654, 2015.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray
from selfmotion.methods.base import Resolution, ResolverInput
from selfmotion.methods.common import (
    alpha_vector,
    check_limits,
    no_reference,
    range_criterion_gradient,
    task_velocity,
)
from selfmotion.methods.joint_bounds import BoundSettings, JointBounds
from selfmotion.methods.kernel import KernelSpec
from selfmotion.methods.sns_kernel import HEAD, memory_size, resolve_sns

__all__ = [
    "A_TOL",
    "BOX_TOL",
    "Sns",
    "SnsResolver",
    "SnsSettings",
    "scaling_factor",
    "sns",
]

BOX_TOL = 1e-12  # rad/s
A_TOL = 1e-12  # rad/s per unit of s


@dataclass(frozen=True)
class SnsSettings:
    """alpha (1/s); bounds: margin, braking acceleration, rate limit; null_gain k0 of
    the joint-range secondary task (rad^2/s, <= 0 descends H; 0 = off); rank_tol (m/rad)."""

    alpha: tuple[float, ...] = (2.0, 2.0, 2.0)
    bounds: BoundSettings = field(default_factory=BoundSettings)
    null_gain: float = 0.0
    rank_tol: float = 1e-5

    def __post_init__(self) -> None:
        alpha_vector(self.alpha)
        if not np.isfinite(self.null_gain):
            raise SelfmotionError("null_gain must be finite")
        if not self.rank_tol > 0.0:
            raise SelfmotionError("rank_tol must be > 0")


@dataclass(frozen=True)
class Sns:
    """SNS's answer: qd (rad/s), task scale s in [0, 1], the saturated joints, the
    number of iterations, and whether the box was met with J qd = s v."""

    qd: FloatArray
    scale: float
    saturated: np.ndarray
    iterations: int
    feasible: bool


def _pinv(jac: FloatArray, enabled: np.ndarray, rank_tol: float) -> FloatArray | None:
    """(J W)^# (n x m) with W = diag(enabled), or None if rank(J W) < m."""
    jw = jac * enabled
    u, sv, vt = np.linalg.svd(jw, full_matrices=False)
    if sv.size < jac.shape[0] or sv[-1] < rank_tol:
        return None
    pinv: FloatArray = (vt.T / sv) @ u.T
    return pinv


def scaling_factor(
    a: FloatArray, b: FloatArray, lb: FloatArray, ub: FloatArray, enabled: np.ndarray
) -> tuple[float, int, bool]:
    """The paper's getTaskScalingFactor: (s, most critical joint, feasible)."""
    n = a.size
    s_lo = np.full(n, -np.inf)
    s_hi = np.full(n, np.inf)
    moving = enabled & (np.abs(a) > A_TOL)
    with np.errstate(divide="ignore", invalid="ignore"):
        r1 = (lb - b) / a
        r2 = (ub - b) / a
    s_lo[moving] = np.minimum(r1, r2)[moving]
    s_hi[moving] = np.maximum(r1, r2)[moving]
    stuck = enabled & ~moving & ((b < lb - BOX_TOL) | (b > ub + BOX_TOL))
    s_hi[stuck] = -np.inf
    candidates = np.where(enabled, s_hi, np.inf)
    j = int(np.argmin(candidates))
    s_max = float(candidates[j])
    s_min = float(np.max(np.where(enabled, s_lo, -np.inf)))
    feasible = s_min <= s_max and s_max >= 0.0 and s_min <= 1.0
    return (min(1.0, s_max) if feasible else 0.0), j, feasible


def sns(
    jac: FloatArray,
    v: FloatArray,
    lb: FloatArray,
    ub: FloatArray,
    qd0: FloatArray | None = None,
    rank_tol: float = 1e-5,
) -> Sns | None:
    """SNS with task scaling (module docstring); None if J itself is rank deficient."""
    n = jac.shape[1]
    enabled = np.ones(n, dtype=bool)
    qd_n = np.zeros(n) if qd0 is None else np.asarray(qd0, dtype=float).copy()
    pinv = _pinv(jac, enabled, rank_tol)
    if pinv is None:
        return None
    best: tuple[float, FloatArray, FloatArray, np.ndarray] | None = None
    qd = np.zeros(n)
    for it in range(1, n + 2):
        a = pinv @ v
        b = qd_n - pinv @ (jac @ qd_n)
        qd = a + b
        if np.all(qd >= lb - BOX_TOL) and np.all(qd <= ub + BOX_TOL):
            return Sns(np.clip(qd, lb, ub), 1.0, ~enabled, it, True)
        s, j, feasible = scaling_factor(a, b, lb, ub, enabled)
        if feasible and (best is None or s > best[0]):
            best = (s, a, b, ~enabled)
        enabled[j] = False
        qd_n[j] = ub[j] if (a[j] > A_TOL or (abs(a[j]) <= A_TOL and b[j] > ub[j])) else lb[j]
        pinv = _pinv(jac, enabled, rank_tol) if enabled.any() else None
        if pinv is None:
            break
    if best is None:
        return Sns(np.clip(qd, lb, ub), 0.0, ~enabled, it, False)
    s, a, b, saturated = best
    return Sns(np.clip(s * a + b, lb, ub), s, saturated, it, True)


class SnsResolver:
    """SNS with task scaling and the safe joint-velocity box, as a resolver."""

    def __init__(
        self,
        lower: FloatArray,
        upper: FloatArray,
        velocity_limit: FloatArray | None = None,
        settings: SnsSettings | None = None,
        name: str = "sns",
    ) -> None:
        self.settings = settings or SnsSettings()
        self.lower, self.upper = check_limits(lower, upper)
        self.bounds = JointBounds(self.lower, self.upper, velocity_limit, self.settings.bounds)
        self.name = name
        self._alpha = alpha_vector(self.settings.alpha)
        self._prev: FloatArray | None = None
        self.last: Sns | None = None
        # the kernel's memory (sns_kernel.memory_size); the Python path keeps _prev, the
        # compiled loop hands its final memory back here
        self.memory = np.zeros(memory_size(self.lower.size))

    def reset(self) -> None:
        self._prev = None
        self.last = None
        self.memory[:] = 0.0

    def kernel_spec(self, n: int) -> KernelSpec:
        """sns_kernel.resolve_sns's p = [rate_limit, margin, a, rate, k0, rank_tol, q_min,
        q_max, qd_max]; memory [has_previous, previous command, s, iterations, feasible]."""
        if n != self.lower.size:
            raise SelfmotionError(f"the resolver has {self.lower.size} joints, not {n}")
        s = self.settings
        b = s.bounds
        head = [float(b.rate_limit), b.margin, b.accel_max, b.rate, s.null_gain, s.rank_tol]
        assert len(head) == HEAD
        params = np.concatenate([head, self.lower, self.upper, self.bounds.velocity_limit])
        return KernelSpec(resolve_sns, params, memory_size(n))

    def resolve(self, inp: ResolverInput) -> Resolution:
        s = self.settings
        n = inp.q.size
        previous = inp.qd if self._prev is None else self._prev
        lb, ub = self.bounds.box(inp.q, inp.dt, previous)
        jac = inp.kin.jacobian
        v = task_velocity(inp, self._alpha)
        qd0 = (
            s.null_gain * range_criterion_gradient(inp.q, self.lower, self.upper)
            if s.null_gain != 0.0
            else np.zeros(n)
        )
        # With the rate limit the box is a window around the previous command and
        # excludes qd = 0, the s = 0 fallback of the scaling: run SNS on the
        # increment (module docstring, "rate limit").
        base = previous if s.bounds.rate_limit else np.zeros(n)
        lo, hi = lb - base, ub - base
        out = sns(jac, v - jac @ base, lo, hi, np.clip(qd0 - base, lo, hi), s.rank_tol)
        if out is None:
            return no_reference(inp, "J J^T is singular: SNS cannot invert the task")
        qd: FloatArray = np.clip(base + out.qd, lb, ub)
        self.last = out
        self._prev = qd
        return Resolution(qd_ref=qd, w=np.ones(n), e_n=np.zeros(n))
