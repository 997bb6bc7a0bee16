"""A solved window or global plan (selfmotion.methods.lookahead): knot arrays q, qd
(n, N+1), u (n, N) h apart from ``start``, the solver's z and multipliers, and the
plan between the knots, exact for the double integrator:

    q(t) = q_j + s qd_j + s^2 u_j / 2,    qd(t) = qd_j + s u_j,    s = t - t_j,

t held inside [start, end]."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from selfmotion.core.validation import FloatArray

__all__ = ["Plan"]


@dataclass
class Plan:
    """A solved window: knot arrays q, qd (n, N+1), u (n, N), first knot at ``start``."""

    start: float
    h: float
    q: FloatArray
    qd: FloatArray
    u: FloatArray
    z: FloatArray
    lam_x: FloatArray
    lam_g: FloatArray
    problem: Any  # the WindowProblem it solved (or the global Transcription)

    @property
    def end(self) -> float:
        return self.start + self.h * self.u.shape[1]

    def at(self, t: float) -> tuple[FloatArray, FloatArray]:
        """(q, qd) of the plan at time t (exact, piecewise quadratic / linear)."""
        n_int = self.u.shape[1]
        tau = min(max(t - self.start, 0.0), self.h * n_int)
        j = min(int(tau / self.h), n_int - 1)
        s = tau - j * self.h
        a = self.u[:, j]
        q = self.q[:, j] + s * self.qd[:, j] + 0.5 * s * s * a
        qd = self.qd[:, j] + s * a
        return q, qd
