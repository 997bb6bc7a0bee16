"""A safety monitor: stops a run at the first joint-limit crossing (the paper's
"stops operation"), optionally at a torque limit, or on a non-finite state."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from selfmotion.validation import FloatArray


@dataclass(frozen=True)
class StopEvent:
    """Why and when a run stopped.

    time: s (for a joint-limit crossing, interpolated linearly within the step
    where it happened); reason: "joint_limit", "torque_limit", "singular",
    "non_finite", or another rule's name; joint: 1-based index or None;
    value: the offending quantity (rad, N m, ...); detail: free text.
    """

    time: float
    reason: str
    joint: int | None
    value: float | None = None
    detail: str = ""

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class SafetyMonitor:
    """Checks every step; returns the first rule that trips, or None."""

    def __init__(
        self,
        lower: FloatArray,
        upper: FloatArray,
        torque_limit: FloatArray | None = None,
        stop_at_joint_limit: bool = True,
    ) -> None:
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.torque_limit = None if torque_limit is None else np.asarray(torque_limit, dtype=float)
        self.stop_at_joint_limit = stop_at_joint_limit

    def check(
        self, t0: float, q0: FloatArray, t1: float, q1: FloatArray, tau: FloatArray | None
    ) -> StopEvent | None:
        """Inspect the step from (t0, q0) to (t1, q1) under torque ``tau``."""
        inside = bool((q1 >= self.lower).all() and (q1 <= self.upper).all())
        if inside and (tau is None or self.torque_limit is None):
            return None  # the common case, decided in two comparisons (NaN fails both)
        if not np.all(np.isfinite(q1)):
            return StopEvent(t1, "non_finite", None, None, "the state became NaN or infinite")
        if tau is not None and self.torque_limit is not None:
            over = np.flatnonzero(np.abs(tau) > self.torque_limit)
            if over.size:
                i = int(over[0])
                return StopEvent(
                    t0,
                    "torque_limit",
                    i + 1,
                    float(tau[i]),
                    f"|tau_{i + 1}| = {abs(tau[i]):.3f} N m > {self.torque_limit[i]:.3f} N m",
                )
        if self.stop_at_joint_limit:
            below = q1 < self.lower
            above = q1 > self.upper
            crossed = np.flatnonzero(below | above)
            if crossed.size:
                # Interpolate each crossing inside the step; report the earliest.
                bound = np.where(below, self.lower, self.upper)
                dq = q1 - q0
                with np.errstate(divide="ignore", invalid="ignore"):
                    frac = np.where(dq != 0.0, (bound - q0) / dq, 0.0)
                frac = np.clip(frac, 0.0, 1.0)
                i = int(crossed[np.argmin(frac[crossed])])
                t_cross = t0 + float(frac[i]) * (t1 - t0)
                side = "lower" if below[i] else "upper"
                return StopEvent(
                    t_cross,
                    "joint_limit",
                    i + 1,
                    float(bound[i]),
                    f"q_{i + 1} crossed its {side} limit {bound[i]:.4f} rad",
                )
        return None
