"""The oracle's settings (selfmotion.feasibility.oracle, docs/feasibility.md) and
the bounds they give: the margin m of the joint box l + m <= q(t) <= u - m, the
benchmark's tolerance, the knots N, the velocity and acceleration bounds

    |qd_i(t)| <= v_i (the model's, else ``velocity_default``),
    |qdd_i(t)| <= a_i = ``acceleration`` (DEFAULT_ACCELERATION_LIMIT, 10 rad/s^2),

the cost's w_T and rho, the first guess's DLS lambda and alpha, the static bound's
starts, the independent check's slack and IPOPT's iteration cap."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from selfmotion.core.criteria import DEFAULT_TOLERANCE
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray, check_positive
from selfmotion.robot.limits import DEFAULT_VELOCITY_LIMIT, velocity_limits
from selfmotion.robot.model import RobotModel

__all__ = [
    "DEFAULT_ACCELERATION_LIMIT",
    "OracleSettings",
    "acceleration_limits",
    "joint_velocity_limits",
]


# rad/s^2. Neither arm description gives one. 10 rad/s^2 takes a joint from rest to
# the 2 rad/s default velocity bound in 0.2 s, well inside a 4 s horizon, and is
# below the peak accelerations the benchmark's controllers reach in their initial
# transients, so it does not make the oracle more optimistic than the arm.
DEFAULT_ACCELERATION_LIMIT = 10.0


@dataclass(frozen=True)
class OracleSettings:
    """margin (rad); tolerance (m, the benchmark's); knots N; velocity_default (rad/s,
    where the model has no velocity limit); acceleration (rad/s^2); final_weight
    w_T and regulariser rho of the cost; dls_damping lambda (m) and dls_gain alpha
    (1/s) of the first guess; starts of the static bound; check_tol (rad) allowed
    on the margin box in the independent check; max_iter of IPOPT."""

    margin: float = 1e-3
    tolerance: float = DEFAULT_TOLERANCE
    knots: int = 60
    velocity_default: float = DEFAULT_VELOCITY_LIMIT
    acceleration: float = DEFAULT_ACCELERATION_LIMIT
    final_weight: float = 10.0
    regulariser: float = 1e-6
    dls_damping: float = 0.05
    dls_gain: float = 5.0
    starts: int = 32
    check_tol: float = 1e-7
    max_iter: int = 500

    def __post_init__(self) -> None:
        if not np.isfinite(self.margin) or self.margin < 0.0:
            raise SelfmotionError(f"margin must be a finite number >= 0 rad, got {self.margin}")
        for name in ("tolerance", "velocity_default", "acceleration", "final_weight", "dls_gain"):
            check_positive(getattr(self, name), name)
        if self.knots < 2:
            raise SelfmotionError(f"knots must be >= 2, got {self.knots}")
        if self.starts < 1:
            raise SelfmotionError(f"starts must be >= 1, got {self.starts}")
        if self.regulariser < 0.0 or self.dls_damping < 0.0 or self.check_tol < 0.0:
            raise SelfmotionError("regulariser, dls_damping and check_tol must be >= 0")

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def acceleration_limits(robot: RobotModel, settings: OracleSettings) -> FloatArray:
    """a_i (rad/s^2): ``settings.acceleration`` for every joint."""
    return np.full(robot.n, settings.acceleration)


def joint_velocity_limits(robot: RobotModel, settings: OracleSettings) -> FloatArray:
    """v_i (rad/s): the model's where it has one, as in the QP baseline, else the default."""
    return velocity_limits(robot.model.velocityLimit, settings.velocity_default)
