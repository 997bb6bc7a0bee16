"""QP differential inverse kinematics with hard joint-position and
joint-velocity limits, in the formulation of pink and mink.

Decision variable: the displacement dq = qd dt over one control period (rad).

    minimise   || J dq - v dt ||^2 + mu || dq ||^2 + c_p || dq - k_p (a - q) dt ||^2
    subject to gamma (q^min - q) <= dq <= gamma (q^max - q)     (position limits)
               -qd^max dt <= dq <= qd^max dt                    (velocity limits)

and qd_ref = dq / dt. v = xd_d + alpha e (m/s) is the same closed-loop task
velocity as in the other methods (pink/mink write the task term as
||J dq + gain * error||^2 with error = current - target: the same thing with
gain = alpha dt and a feed-forward term added for a moving target). mu is a
Tikhonov damping (pink's ``damping``); gamma in (0, 1] is the
"configuration limit gain" (Kanoun 2012; 0.5 in pink, 0.95 in mink), which
lets a joint cover only the fraction gamma of its remaining distance to a
limit in one step, so q never crosses a limit in kinematic mode. The posture
term (c_p >= 0, default 0) is the optional "posture task" both libraries
offer, pulling toward the mid-range a. The two box constraints are merged
into one box, lb <= dq <= ub, and solved with qpsolvers (default solver
``daqp``).

References: S. Caron et al., pink (Python inverse kinematics on Pinocchio),
``pink/solve_ik.py`` and ``pink/limits/configuration_limit.py``; K. Zakka,
mink (on MuJoCo), ``mink/solve_ik.py``; O. Kanoun, F. Lamiraux and P.-B.
Wieber, "Kinematic control of redundant manipulators: generalizing the
task-priority framework to inequality task", IEEE Trans. Robot. 27(4),
785-792, 2011. Known weaknesses: one-step look-ahead, so it can get stuck at
a limit while the task error grows; the velocity limit caps tracking speed;
in dynamic mode the limits hold for qd_ref only, not for the arm, which lags.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from selfmotion.baselines.common import alpha_vector, check_limits, no_reference, task_velocity
from selfmotion.control.base import Resolution, ResolverInput, StepStatus
from selfmotion.errors import SelfmotionError
from selfmotion.validation import FloatArray, check_positive

# Joint-velocity limit used when the robot description gives none (the WAM's
# manufacturer publishes none): rad/s. A documented choice, see docs/baselines.md.
DEFAULT_VELOCITY_LIMIT = 2.0


@dataclass(frozen=True)
class QpSettings:
    """alpha (1/s); damping mu (dimensionless); gamma: configuration-limit gain in (0, 1];
    posture_cost c_p (>= 0) and posture_gain k_p (1/s); solver: a qpsolvers name."""

    alpha: tuple[float, ...] = (2.0, 2.0, 2.0)
    damping: float = 1e-6
    gamma: float = 0.5
    posture_cost: float = 0.0
    posture_gain: float = 1.0
    solver: str = "daqp"

    def __post_init__(self) -> None:
        alpha_vector(self.alpha)
        if not np.isfinite(self.damping) or self.damping < 0.0:
            raise SelfmotionError("damping must be a finite number >= 0")
        if not 0.0 < self.gamma <= 1.0:
            raise SelfmotionError(f"gamma must be in (0, 1], got {self.gamma}")
        if not np.isfinite(self.posture_cost) or self.posture_cost < 0.0:
            raise SelfmotionError("posture_cost must be a finite number >= 0")
        check_positive(self.posture_gain, "posture_gain")


def velocity_limits(
    model_limits: FloatArray, default: float = DEFAULT_VELOCITY_LIMIT
) -> FloatArray:
    """Joint-velocity limits (rad/s): the model's where finite and positive, else ``default``."""
    v = np.asarray(model_limits, dtype=float).copy()
    bad = ~np.isfinite(v) | (v <= 0.0) | (v > 1e10)
    v[bad] = default
    return v


class QpResolver:
    """pink/mink-style differential IK as a resolver."""

    def __init__(
        self,
        lower: FloatArray,
        upper: FloatArray,
        velocity_limit: FloatArray,
        settings: QpSettings | None = None,
        name: str = "qp",
    ) -> None:
        self.settings = settings or QpSettings()
        self.lower, self.upper = check_limits(lower, upper)
        self.velocity_limit = np.asarray(velocity_limit, dtype=float)
        if self.velocity_limit.shape != self.lower.shape or not np.all(self.velocity_limit > 0):
            raise SelfmotionError("need one positive velocity limit per joint")
        self.name = name
        self._alpha = alpha_vector(self.settings.alpha)
        self._mid = 0.5 * (self.lower + self.upper)
        try:
            import qpsolvers
        except ImportError:  # pragma: no cover - qpsolvers is a dependency
            raise SelfmotionError("the QP resolver needs the 'qpsolvers' package") from None
        if self.settings.solver not in qpsolvers.available_solvers:
            raise SelfmotionError(
                f"QP solver {self.settings.solver!r} is not installed; available: "
                f"{', '.join(sorted(qpsolvers.available_solvers))}"
            )
        self._solve_qp = qpsolvers.solve_qp

    def reset(self) -> None:
        """Stateless."""

    def bounds(self, q: FloatArray, dt: float) -> tuple[FloatArray, FloatArray]:
        """The merged box lb <= dq <= ub (rad) of the position and velocity limits."""
        g = self.settings.gamma
        vmax = self.velocity_limit * dt
        lb = np.maximum(g * (self.lower - q), -vmax)
        ub = np.minimum(g * (self.upper - q), vmax)
        return lb, ub

    def resolve(self, inp: ResolverInput) -> Resolution:
        s = self.settings
        n = inp.q.size
        dt = inp.dt
        jac = inp.kin.jacobian
        target = task_velocity(inp, self._alpha) * dt
        hess = jac.T @ jac + (s.damping + s.posture_cost) * np.eye(n)
        lin = -jac.T @ target
        if s.posture_cost > 0.0:
            lin = lin - s.posture_cost * s.posture_gain * dt * (self._mid - inp.q)
        lb, ub = self.bounds(inp.q, dt)
        if np.any(lb > ub):
            i = int(np.flatnonzero(lb > ub)[0])
            return no_reference(
                inp,
                f"q_{i + 1} is outside its limits: the QP is infeasible",
                status=StepStatus.INVALID_STATE,
            )
        dq = self._solve_qp(hess, lin, lb=lb, ub=ub, solver=s.solver)
        if dq is None or not np.all(np.isfinite(dq)):
            return no_reference(inp, f"the QP solver {s.solver!r} found no solution")
        # The solver meets the box to its tolerance only; clip so that q never
        # steps past a limit by round-off in kinematic mode.
        qd_ref: FloatArray = np.clip(np.asarray(dq, dtype=float), lb, ub) / dt
        return Resolution(qd_ref=qd_ref, w=np.ones(n), e_n=np.zeros(n))
