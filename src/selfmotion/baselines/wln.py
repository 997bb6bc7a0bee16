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

from selfmotion.baselines.common import (
    WEIGHT_CAP,
    alpha_vector,
    check_limits,
    no_reference,
    task_velocity,
    zghal_gradient,
)
from selfmotion.control.base import Resolution, ResolverInput
from selfmotion.pinv import SingularJacobianError, weighted_pinv
from selfmotion.validation import FloatArray


@dataclass(frozen=True)
class WlnSettings:
    """alpha: task gain (1/s)."""

    alpha: tuple[float, ...] = (2.0, 2.0, 2.0)

    def __post_init__(self) -> None:
        alpha_vector(self.alpha)


def wln_weights(grad_abs: FloatArray, grad_abs_prev: FloatArray | None) -> FloatArray:
    """Chan-Dubey weights: 1 + |dH/dq_i| where |dH/dq_i| is not decreasing, else 1."""
    approaching = (
        np.ones(grad_abs.size, dtype=bool) if grad_abs_prev is None else grad_abs >= grad_abs_prev
    )
    w: FloatArray = np.where(approaching, 1.0 + np.minimum(grad_abs, WEIGHT_CAP), 1.0)
    return w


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
        self._grad_prev: FloatArray | None = None

    def reset(self) -> None:
        self._grad_prev = None

    def weights(self, q: FloatArray) -> FloatArray:
        """W for this step; remembers |dH/dq| for the next one."""
        grad_abs = np.abs(zghal_gradient(q, self.lower, self.upper))
        w = wln_weights(grad_abs, self._grad_prev)
        self._grad_prev = grad_abs
        return w

    def resolve(self, inp: ResolverInput) -> Resolution:
        n = inp.q.size
        w = self.weights(inp.q)
        try:
            pw = weighted_pinv(inp.kin.jacobian, w)
        except SingularJacobianError as exc:
            return no_reference(inp, str(exc), w)
        qd_ref = pw.pinv @ task_velocity(inp, self._alpha)
        return Resolution(qd_ref=qd_ref, w=w, e_n=np.zeros(n))
