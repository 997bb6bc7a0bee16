"""Weighted least-norm plus a weighted null-space term.

    qd_ref = J_w+ v + (I - J_w+ J) qd_s,   qd_s = k_m W^-1 grad H2(q)      (rad/s)

W is the Chan-Dubey weight (selfmotion.baselines.wln) and H2 = sqrt(det(J J^T))
is the manipulability (the paper's beta_8, (63)), so qd_s climbs H2 in the
metric W. This is the solution of min (qd - qd_s)^T W (qd - qd_s) s.t. J qd = v;
W = I gives plain gradient projection on H2.

This is the idea of J. Xiang, C. Zhong and W. Wei, "General-weighted
least-norm control for redundant manipulators", IEEE Trans. Robot. 26(4),
660-669, 2010 (the paper's ref. 17) as reconstructed in our algorithm notes;
we could not check it against that paper, so it is named for what it is:
"WLN + weighted null-space term", not GWLN. Known weaknesses: those of WLN
plus the gain k_m, which has to be scaled against the task by hand.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from selfmotion.baselines.common import alpha_vector, check_limits, no_reference, task_velocity
from selfmotion.baselines.wln import WlnResolver, WlnSettings
from selfmotion.control.base import Resolution, ResolverInput
from selfmotion.errors import SelfmotionError
from selfmotion.pinv import SingularJacobianError, weighted_pinv
from selfmotion.subtasks.manipulability import ManipulabilitySubtask
from selfmotion.validation import FloatArray


@dataclass(frozen=True)
class WlnNullspaceSettings:
    """alpha: task gain (1/s); km: gain on grad H2 (rad^2 / (m^3 s) for m = 3), >= 0."""

    alpha: tuple[float, ...] = (2.0, 2.0, 2.0)
    km: float = 20.0

    def __post_init__(self) -> None:
        alpha_vector(self.alpha)
        if not np.isfinite(self.km) or self.km < 0.0:
            raise SelfmotionError("km must be a finite number >= 0")


class WlnNullspaceResolver:
    """Chan-Dubey W with a W^-1-weighted manipulability gradient in the null space."""

    def __init__(
        self,
        lower: FloatArray,
        upper: FloatArray,
        settings: WlnNullspaceSettings | None = None,
        name: str = "wln_nullspace",
    ) -> None:
        self.settings = settings or WlnNullspaceSettings()
        lo, hi = check_limits(lower, upper)
        self._wln = WlnResolver(lo, hi, WlnSettings(alpha=self.settings.alpha))
        self._alpha = alpha_vector(self.settings.alpha)
        self._manip = ManipulabilitySubtask()
        self.name = name

    def reset(self) -> None:
        self._wln.reset()

    def resolve(self, inp: ResolverInput) -> Resolution:
        n = inp.q.size
        w = self._wln.weights(inp.q)
        try:
            pw = weighted_pinv(inp.kin.jacobian, w)
        except SingularJacobianError as exc:
            return no_reference(inp, str(exc), w)
        grad_h2 = self._manip.evaluate(inp.q, inp.kin).gradient[0]
        qd_s = self.settings.km * grad_h2 / w
        qd_ref = pw.pinv @ task_velocity(inp, self._alpha) + pw.projector @ qd_s
        return Resolution(qd_ref=qd_ref, w=w, e_n=np.zeros(n))
