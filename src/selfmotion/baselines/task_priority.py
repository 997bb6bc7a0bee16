"""Singularity-robust task priority (Chiaverini 1997) with the APF subtasks
as the secondary task.

    qd_ref = J1^# v1 + (I - J1+ J1) J2^# v2                           (rad/s)

* primary task: J1 = J (3 x n), v1 = xd_d + alpha e (m/s), J1^# the damped
  inverse with the variable damping of selfmotion.baselines.dls;
* secondary task: the paper's auxiliary signals y_i = exp(-k_s beta_i) (22)
  over every subtask (joint limits (62), manipulability (63)), J2 = the stack
  of J_si = dy_i/dq (27) (j x n), and v2 = -k_h y, which drives every y_i
  toward 0, i.e. every beta_i up; J2^# = J2^T (J2 J2^T + lambda2^2 I)^-1;
* I - J1+ J1 is the exact projector onto null(J) (SVD pseudo-inverse).

Unlike the classical priority law of Nakamura et al., the secondary task is
solved on its own and then projected, so there are no algorithmic
singularities where J2 N1 loses rank; the price is that the secondary task
is not met exactly even when it could be.

Reference: S. Chiaverini, "Singularity-robust task-priority redundancy
resolution for real-time kinematic control of robot manipulators", IEEE
Trans. Robot. Autom. 13(3), 398-410, 1997 (the paper's ref. 9).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from selfmotion.apf import apf_jacobians, auxiliary_signals
from selfmotion.baselines.common import alpha_vector, damped_inverse, task_velocity
from selfmotion.baselines.dls import DlsSettings, variable_damping
from selfmotion.control.base import Resolution, ResolverInput
from selfmotion.validation import FloatArray, check_positive


@dataclass(frozen=True)
class TaskPrioritySettings:
    """alpha (1/s); ks: APF constant of (22); kh: secondary gain (1/s);
    lambda2: damping of J2^# (> 0: J2 has more rows than columns);
    primary: damping schedule of J1^# (see DlsSettings)."""

    alpha: tuple[float, ...] = (2.0, 2.0, 2.0)
    ks: float = 5.0
    kh: float = 1.0
    lambda2: float = 0.1
    primary: DlsSettings = field(default_factory=DlsSettings)

    def __post_init__(self) -> None:
        alpha_vector(self.alpha)
        check_positive(self.ks, "k_s")
        check_positive(self.kh, "k_h")
        check_positive(self.lambda2, "lambda2")


class TaskPriorityResolver:
    """Chiaverini's SR task priority: task first, APF subtasks projected second."""

    def __init__(
        self, settings: TaskPrioritySettings | None = None, name: str = "task_priority"
    ) -> None:
        self.settings = settings or TaskPrioritySettings()
        self.name = name
        self._alpha = alpha_vector(self.settings.alpha)

    def reset(self) -> None:
        """Stateless."""

    def secondary(self, inp: ResolverInput) -> tuple[FloatArray, FloatArray]:
        """J2 (j x n) and v2 = -k_h y (j,) from the subtasks at this step."""
        s = self.settings
        y = auxiliary_signals(inp.subtasks.beta, s.ks)
        j2 = apf_jacobians(y, inp.subtasks.gradient, s.ks)
        return j2, -s.kh * y

    def resolve(self, inp: ResolverInput) -> Resolution:
        s = self.settings
        n = inp.q.size
        j1 = inp.kin.jacobian
        lam = variable_damping(j1, s.primary)
        primary = damped_inverse(j1, lam) @ task_velocity(inp, self._alpha)
        projector = np.eye(n) - np.linalg.pinv(j1) @ j1
        j2, v2 = self.secondary(inp)
        secondary = projector @ (damped_inverse(j2, s.lambda2) @ v2)
        return Resolution(qd_ref=primary + secondary, w=np.ones(n), e_n=np.zeros(n))
