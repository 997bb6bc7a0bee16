"""Gradient projection (Liegeois 1977), the classic null-space method.

    qd_ref = J+ v + k0 (I - J+ J) grad H(q)                          (rad/s)

with J+ = J^T (J J^T)^-1, v = xd_d + alpha e (m/s) and Liegeois' joint-range
criterion H(q) = (1/n) sum_i ((q_i - a_i)/(a_i - q_i^max))^2, a_i the mid-range.
k0 < 0 descends H, i.e. pulls every joint toward the middle of its range.

Reference: A. Liegeois, "Automatic supervisory control of the configuration
and behavior of multibody mechanisms", IEEE Trans. SMC-7(12), 868-871, 1977
(the paper's ref. 7). Known weaknesses: no guarantee that limits are kept when
the task itself drives a joint there; the result depends on the gain k0; J+
grows without bound near a singularity (reported as status SINGULAR).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from selfmotion.baselines.common import (
    alpha_vector,
    check_limits,
    no_reference,
    range_criterion_gradient,
    task_velocity,
)
from selfmotion.control.base import Resolution, ResolverInput
from selfmotion.errors import SelfmotionError
from selfmotion.pinv import SingularJacobianError, weighted_pinv
from selfmotion.validation import FloatArray


@dataclass(frozen=True)
class GradientProjectionSettings:
    """alpha: task gain (1/s); k0: null-space gain on grad H (rad^2/s, negative descends H)."""

    alpha: tuple[float, ...] = (2.0, 2.0, 2.0)
    k0: float = -10.0

    def __post_init__(self) -> None:
        alpha_vector(self.alpha)
        if not np.isfinite(self.k0):
            raise SelfmotionError("k0 must be finite")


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

    def reset(self) -> None:
        """Stateless."""

    def resolve(self, inp: ResolverInput) -> Resolution:
        n = inp.q.size
        try:
            pw = weighted_pinv(inp.kin.jacobian, np.ones(n))
        except SingularJacobianError as exc:
            return no_reference(inp, str(exc))
        grad = range_criterion_gradient(inp.q, self.lower, self.upper)
        null = self.settings.k0 * (pw.projector @ grad)
        qd_ref = pw.pinv @ task_velocity(inp, self._alpha) + null
        return Resolution(qd_ref=qd_ref, w=np.ones(n), e_n=np.zeros(n))
