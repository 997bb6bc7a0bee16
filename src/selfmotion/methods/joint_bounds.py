"""Joint-velocity bounds that keep the *actual* joint position inside its limits
in the dynamic loop, shared by the safety layer, SNS and the safe QP.

For joint i with measured position q_i, limits q_i^min < q_i^max, a margin m
(rad), an acceleration bound a (rad/s^2), a velocity limit qd_i^max (rad/s) and
the control period dt (s), let

    d_i^+ = q_i^max - m - q_i,    d_i^- = q_i - q_i^min - m    (rad, distances to the margin)

Inside the margin (d >= 0) the upper bound is the smallest of

    qd_i^max                     (velocity limit),
    d_i^+ / dt                   (one-step bound: q_i + dt qd_i <= q_i^max - m),
    sqrt(2 a d_i^+)              (braking distance: from this speed the joint can
                                  stop at the margin decelerating at a),

and symmetrically the lower bound is -min(qd_i^max, d_i^- / dt, sqrt(2 a d_i^-)).
Past the margin (d < 0, the arm has overshot it, which the dynamic loop can do
because the arm lags qd_ref) the bound is the braking curve continued to
negative distances, -min(qd_i^max, sqrt(2 a |d|)): the joint must move back
toward the margin, at the speed from which it would stop exactly on it. This is
a deliberate change against the one-step bound d / dt, which past the margin
asks for a dead-beat return (1 mrad past -> -1 rad/s in one step, an
acceleration of 1000 rad/s^2 in the M qdd_ref feed-forward of (41)). The bound
is continuous in q_i (0 at the margin from both sides) and monotone.

Optionally the command is rate limited, |qd_k - qd_{k-1}| <= a_rate dt, so that
the backward-difference qdd_ref of the torque law stays below a_rate. When the
position box and the rate window do not intersect (the position bound moved
away faster than the rate allows) the position bound wins: the box collapses
to the position bound nearest the rate window.

The margin is sized from the loop's tracking error: :func:`tracking_drift`
measures how far the arm runs from where its own velocity command would have
taken it over a window of a braking time, and :func:`margin_from_log` turns
that into a margin. The defaults (margin 5 mrad, a = 10 rad/s^2) are justified
in docs/baselines.md.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.jit import njit
from selfmotion.core.validation import FloatArray, check_positive
from selfmotion.robot.limits import DEFAULT_VELOCITY_LIMIT

if TYPE_CHECKING:
    from selfmotion.sim.log import RunLog

__all__ = [
    "DEFAULT_ACCEL",
    "DEFAULT_MARGIN",
    "BoundSettings",
    "JointBounds",
    "braking_bound",
    "joint_box_into",
    "margin_from_log",
    "tracking_drift",
]

DEFAULT_MARGIN = 5e-3  # rad
DEFAULT_ACCEL = 10.0  # rad/s^2


@dataclass(frozen=True)
class BoundSettings:
    """margin (rad, >= 0); accel_max a of the braking bound (rad/s^2);
    rate_limit: also bound |qd_k - qd_{k-1}| <= rate_accel dt; rate_accel (rad/s^2,
    None: accel_max)."""

    margin: float = DEFAULT_MARGIN
    accel_max: float = DEFAULT_ACCEL
    rate_limit: bool = True
    rate_accel: float | None = None

    def __post_init__(self) -> None:
        if not np.isfinite(self.margin) or self.margin < 0.0:
            raise SelfmotionError("margin must be a finite number >= 0")
        check_positive(self.accel_max, "accel_max")
        if self.rate_accel is not None:
            check_positive(self.rate_accel, "rate_accel")

    @property
    def rate(self) -> float:
        """The rate limit's acceleration (rad/s^2)."""
        return self.accel_max if self.rate_accel is None else self.rate_accel


def braking_bound(distance: FloatArray, accel: float, vmax: FloatArray, dt: float) -> FloatArray:
    """Largest velocity toward a margin at signed ``distance`` (rad) from it (rad/s).

    distance >= 0: min(vmax, distance/dt, sqrt(2 a distance)); distance < 0:
    -min(vmax, sqrt(2 a |distance|)) (move back).
    """
    d = np.asarray(distance, dtype=float)
    root = np.sqrt(2.0 * accel * np.abs(d))
    inside = np.minimum(np.minimum(vmax, d / dt), root)
    past = -np.minimum(vmax, root)
    out: FloatArray = np.where(d >= 0.0, inside, past)
    return out


class JointBounds:
    """The velocity box lb <= qd <= ub (rad/s) of the module docstring for one arm."""

    def __init__(
        self,
        lower: FloatArray,
        upper: FloatArray,
        velocity_limit: FloatArray | None = None,
        settings: BoundSettings | None = None,
    ) -> None:
        self.settings = settings or BoundSettings()
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        if self.lower.shape != self.upper.shape or self.lower.ndim != 1:
            raise SelfmotionError("joint limits must be two vectors of the same length")
        if not np.all(self.upper - self.lower > 2.0 * self.settings.margin):
            raise SelfmotionError("every joint range must be wider than twice the margin")
        vmax = (
            np.full(self.lower.size, DEFAULT_VELOCITY_LIMIT)
            if velocity_limit is None
            else np.asarray(velocity_limit, dtype=float)
        )
        if vmax.shape != self.lower.shape or not np.all(vmax > 0.0):
            raise SelfmotionError("need one positive velocity limit per joint")
        self.velocity_limit = vmax

    def position_box(self, q: FloatArray, dt: float) -> tuple[FloatArray, FloatArray]:
        """Margin + braking + one-step + velocity bounds at the measured q (rad/s)."""
        s = self.settings
        m = s.margin
        ub = braking_bound(self.upper - m - q, s.accel_max, self.velocity_limit, dt)
        lb = -braking_bound(q - self.lower - m, s.accel_max, self.velocity_limit, dt)
        # Both sides bind only if the margin band is narrower than a step; keep lb <= ub.
        lb = np.minimum(lb, ub)
        return lb, ub

    def box(
        self, q: FloatArray, dt: float, previous: FloatArray | None
    ) -> tuple[FloatArray, FloatArray]:
        """position_box, intersected with the rate window around ``previous`` if enabled."""
        lb, ub = self.position_box(q, dt)
        if not self.settings.rate_limit or previous is None:
            return lb, ub
        r = self.settings.rate * dt
        lo = np.maximum(lb, previous - r)
        hi = np.minimum(ub, previous + r)
        # Empty intersection: the position bound wins (nearest point of the position box).
        lo_empty = previous - r > ub
        hi_empty = previous + r < lb
        lo = np.where(lo_empty, ub, np.where(hi_empty, lb, lo))
        hi = np.where(lo_empty, ub, np.where(hi_empty, lb, hi))
        return lo, hi


@njit(cache=True, inline="always", error_model="numpy")
def _braking_at(d: float, accel: float, vmax: float, dt: float) -> float:
    """:func:`braking_bound` of one joint, the same operations in the same order."""
    root = np.sqrt(2.0 * accel * abs(d))
    if d >= 0.0:
        return min(min(vmax, d / dt), root)
    return -min(vmax, root)


@njit(cache=True, error_model="numpy")
def joint_box_into(
    q: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    vmax: np.ndarray,
    margin: float,
    accel: float,
    dt: float,
    rate_limit: bool,
    rate: float,
    previous: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
) -> None:
    """:meth:`JointBounds.box` in compiled form, into lb, ub (rad/s).

    The position box of the module docstring (margin, braking distance,
    one-step and velocity bounds), then, with ``rate_limit``, the window
    previous +- rate dt with the position bound winning an empty
    intersection. Bitwise the numpy form for finite input (np.minimum and
    min agree there); tests/baselines/test_safe_qp_kernel.py checks it.
    """
    r = rate * dt
    for i in range(q.size):
        hi = _braking_at(upper[i] - margin - q[i], accel, vmax[i], dt)
        lo = -_braking_at(q[i] - lower[i] - margin, accel, vmax[i], dt)
        lo = min(lo, hi)
        if rate_limit:
            a = previous[i] - r
            b = previous[i] + r
            if a > hi:  # the window is above the position box: its top wins
                lo = hi
            elif b < lo:  # below it: its bottom wins
                hi = lo
            else:
                lo = max(lo, a)
                hi = min(hi, b)
        lb[i] = lo
        ub[i] = hi


def tracking_drift(log: RunLog, window: float) -> FloatArray:
    """Per joint, max over k of |q(t_k + T) - q(t_k) - int_{t_k}^{t_k+T} qd_ref dt| (rad).

    How far the arm runs from where its own (logged, held) velocity command
    would have taken it over a window T (s): the overshoot a velocity-level
    bound on the actual position has to absorb. T is typically a braking time,
    qd^max / a.
    """
    q = np.asarray(log.q, dtype=float)
    qd_ref = np.asarray(log.qd_ref, dtype=float)
    ok = np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(qd_ref), axis=1)
    rows = int(np.argmin(ok)) if not ok.all() else q.shape[0]
    q, qd_ref, t = q[:rows], qd_ref[:rows], np.asarray(log.t, dtype=float)[:rows]
    if rows < 2:
        return np.zeros(q.shape[1])
    dt = float(t[1] - t[0])
    w = max(1, min(rows - 1, round(window / dt)))
    integral = np.vstack([np.zeros((1, q.shape[1])), np.cumsum(qd_ref[:-1] * dt, axis=0)])
    ref_move = integral[w:] - integral[:-w]
    drift: FloatArray = np.max(np.abs(q[w:] - q[:-w] - ref_move), axis=0)
    return drift


def margin_from_log(
    log: RunLog, window: float = 0.2, factor: float = 2.0, floor: float = 1e-3
) -> float:
    """A margin (rad) from a run: ``factor`` x the largest :func:`tracking_drift`, >= floor."""
    check_positive(factor, "factor")
    return max(floor, factor * float(np.max(tracking_drift(log, window))))
