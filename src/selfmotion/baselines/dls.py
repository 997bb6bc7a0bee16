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

from selfmotion.baselines.common import alpha_vector, damped_inverse, task_velocity
from selfmotion.control.base import Resolution, ResolverInput
from selfmotion.errors import SelfmotionError
from selfmotion.validation import FloatArray, check_positive

Schedule = Literal["manipulability", "sigma_min"]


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


def variable_damping(jacobian: FloatArray, settings: DlsSettings) -> float:
    """lambda (m/rad) for this J under ``settings.schedule``."""
    if settings.schedule == "manipulability":
        w = float(np.sqrt(max(np.linalg.det(jacobian @ jacobian.T), 0.0)))
        if w >= settings.threshold:
            return 0.0
        return settings.lambda0 * (1.0 - w / settings.threshold) ** 2
    sigma_min = float(np.linalg.svd(jacobian, compute_uv=False)[-1])
    if sigma_min >= settings.threshold:
        return 0.0
    return settings.lambda0 * float(np.sqrt(1.0 - (sigma_min / settings.threshold) ** 2))


class DlsResolver:
    """Damped least squares; never reports SINGULAR (the damping keeps J^# bounded)."""

    def __init__(self, settings: DlsSettings | None = None, name: str = "dls") -> None:
        self.settings = settings or DlsSettings()
        self.name = name
        self._alpha = alpha_vector(self.settings.alpha)
        self.last_damping = 0.0

    def reset(self) -> None:
        self.last_damping = 0.0

    def resolve(self, inp: ResolverInput) -> Resolution:
        n = inp.q.size
        jac = inp.kin.jacobian
        lam = variable_damping(jac, self.settings)
        self.last_damping = lam
        qd_ref = damped_inverse(jac, lam) @ task_velocity(inp, self._alpha)
        return Resolution(qd_ref=qd_ref, w=np.ones(n), e_n=np.zeros(n))
