"""The oracle's settings (selfmotion.feasibility.oracle, docs/feasibility.md) and
the limits they give.

``criterion`` says which question the oracle answers (``CRITERIA``):

* ``"limits"`` (the default, issue 21): the limits success counts, exactly,

      lower <= q(t) <= upper,   |qd_i(t)| <= v_i,   |tau_i(t)| <= tau_i^max,
      tau = M(q) qdd + Vm(q, qd) qd + G(q) + F(qd)   (model (3), the plant's),

  v_i and tau_i^max the model's (URDF ``velocity``, ``effort``) or
  ``velocity_limits`` / ``effort_limits``, +inf where unknown; no acceleration
  bound and no margin (``margin`` 0, ``velocity_default`` and ``acceleration``
  +inf). The NLP keeps a small numerical inset (``nlp_margin`` rad inside the
  joint box, ``nlp_inset`` relative inside v and tau^max) so that its solution,
  re-checked on the true limits, passes; the verdict is that re-check.
* ``"kinematic-legacy"``: the oracle before issue 21, to reproduce its verdicts:
  the box shrunk by ``margin`` = 1e-3 rad, |qd_i| <= v_i (the model's, else
  ``velocity_default`` = 2 rad/s), |qdd_i| <= ``acceleration`` = 10 rad/s^2
  (DEFAULT_ACCELERATION_LIMIT), no torque.

``None`` for margin, velocity_default or acceleration means the criterion's
default above (resolved at construction: build new settings to change criterion,
do not ``dataclasses.replace`` one criterion's into another). The rest: the
benchmark's tolerance, the knots N, the cost's w_T and rho, the first guess's DLS
lambda and alpha, the static bound's starts, the legacy check's slack and IPOPT's
iteration cap; ``orientation_tolerance`` (deg, success's 1 by default) is the angle
a pose scenario's final orientation error must stay under (the pose oracle,
docs/feasibility.md "Pose tasks"; a position scenario ignores it)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from selfmotion.core.criteria import DEFAULT_ORIENTATION_TOLERANCE, DEFAULT_TOLERANCE
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray, check_positive
from selfmotion.robot.limits import DEFAULT_VELOCITY_LIMIT, velocity_limits
from selfmotion.robot.model import RobotModel

__all__ = [
    "CRITERIA",
    "DEFAULT_ACCELERATION_LIMIT",
    "LEGACY",
    "LIMITS",
    "OracleSettings",
    "acceleration_limits",
    "joint_effort_limits",
    "joint_velocity_limits",
]


# rad/s^2. Neither arm description gives one. 10 rad/s^2 takes a joint from rest to
# the 2 rad/s default velocity bound in 0.2 s, well inside a 4 s horizon, and is
# below the peak accelerations the benchmark's controllers reach in their initial
# transients, so it does not make the oracle more optimistic than the arm.
# Used by the legacy criterion and by the lookahead planner only.
DEFAULT_ACCELERATION_LIMIT = 10.0

LIMITS = "limits"
LEGACY = "kinematic-legacy"
CRITERIA = (LIMITS, LEGACY)

# The legacy criterion's fields, in their pre-issue-21 order: its cache keys and its
# feasibility.json "oracle" block are exactly what they were.
_LEGACY_FIELDS = (
    "margin",
    "tolerance",
    "knots",
    "velocity_default",
    "acceleration",
    "final_weight",
    "regulariser",
    "dls_damping",
    "dls_gain",
    "starts",
    "check_tol",
    "max_iter",
)


def _limit_tuple(value: Any, name: str) -> tuple[float, ...] | None:
    if value is None:
        return None
    out = tuple(float(v) for v in np.asarray(value, dtype=float).reshape(-1))
    if not out or any(math.isnan(v) or v <= 0.0 for v in out):
        raise SelfmotionError(f"{name} must be positive numbers (inf: no limit), got {value!r}")
    return out


@dataclass(frozen=True)
class OracleSettings:
    """See the module docstring. criterion (CRITERIA); margin (rad); tolerance (m);
    knots N; velocity_default (rad/s, where the model has no velocity limit);
    acceleration (rad/s^2); velocity_limits (rad/s), effort_limits (N m): per-joint
    overrides of the model's (inf: none); final_weight w_T and regulariser rho;
    dls_damping lambda (m) and dls_gain alpha (1/s); starts of the static bound;
    check_tol (rad, the legacy check's slack on the margin box); max_iter of IPOPT;
    nlp_margin (rad) and nlp_inset (relative) of the limits criterion's NLP;
    orientation_tolerance (deg) of a pose scenario's success."""

    criterion: str = LIMITS
    margin: float | None = None
    tolerance: float = DEFAULT_TOLERANCE
    knots: int = 60
    velocity_default: float | None = None
    acceleration: float | None = None
    velocity_limits: tuple[float, ...] | None = None
    effort_limits: tuple[float, ...] | None = None
    final_weight: float = 10.0
    regulariser: float = 1e-6
    dls_damping: float = 0.05
    dls_gain: float = 5.0
    starts: int = 32
    check_tol: float = 1e-7
    max_iter: int = 500
    nlp_margin: float = 1e-6
    nlp_inset: float = 1e-3
    orientation_tolerance: float = DEFAULT_ORIENTATION_TOLERANCE

    def __post_init__(self) -> None:
        if self.criterion not in CRITERIA:
            raise SelfmotionError(
                f"criterion must be one of {', '.join(CRITERIA)}, got {self.criterion!r}"
            )
        legacy = self.criterion == LEGACY
        defaults = {
            "margin": 1e-3 if legacy else 0.0,
            "velocity_default": DEFAULT_VELOCITY_LIMIT if legacy else math.inf,
            "acceleration": DEFAULT_ACCELERATION_LIMIT if legacy else math.inf,
        }
        for name, value in defaults.items():
            if getattr(self, name) is None:
                object.__setattr__(self, name, value)
        for name in ("velocity_limits", "effort_limits"):
            object.__setattr__(self, name, _limit_tuple(getattr(self, name), name))
        if legacy and self.effort_limits is not None:
            raise SelfmotionError("the kinematic-legacy criterion has no effort limits")
        margin = float(self.margin)  # type: ignore[arg-type]
        if not np.isfinite(margin) or margin < 0.0:
            raise SelfmotionError(f"margin must be a finite number >= 0 rad, got {self.margin}")
        for name in ("tolerance", "final_weight", "dls_gain"):
            check_positive(getattr(self, name), name)
        for name in ("velocity_default", "acceleration"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not v > 0.0:
                raise SelfmotionError(f"{name} must be a positive number (inf: none), got {v!r}")
            if legacy:
                check_positive(v, name)
        if self.knots < 2:
            raise SelfmotionError(f"knots must be >= 2, got {self.knots}")
        if self.starts < 1:
            raise SelfmotionError(f"starts must be >= 1, got {self.starts}")
        if self.regulariser < 0.0 or self.dls_damping < 0.0 or self.check_tol < 0.0:
            raise SelfmotionError("regulariser, dls_damping and check_tol must be >= 0")
        if not (0.0 <= self.nlp_margin < 0.1 and 0.0 <= self.nlp_inset < 0.1):
            raise SelfmotionError("nlp_margin (rad) and nlp_inset must be in [0, 0.1)")
        o = self.orientation_tolerance
        if isinstance(o, bool) or not isinstance(o, int | float) or not 0.0 < o <= 180.0:
            raise SelfmotionError(f"orientation_tolerance must be in (0, 180] deg, got {o!r}")

    @property
    def box_margin(self) -> float:
        """``margin`` resolved (rad): the criterion's default when it was None."""
        return float(self.margin) if self.margin is not None else 0.0

    @property
    def legacy(self) -> bool:
        """Whether this is the pre-issue-21 kinematic criterion."""
        return self.criterion == LEGACY

    def as_dict(self, pose: bool = False) -> dict[str, Any]:
        """The settings as a dict; the legacy criterion's has exactly its old fields.
        ``orientation_tolerance`` only with ``pose`` (it judges pose scenarios only, so
        a position scenario's dict, and its cache key, are what they were before the
        pose oracle)."""
        d = asdict(self)
        orientation = d.pop("orientation_tolerance")
        if self.legacy:
            d = {k: d[k] for k in _LEGACY_FIELDS}
        if pose:
            d["orientation_tolerance"] = orientation
        return d


def _per_joint(robot: RobotModel, given: tuple[float, ...] | None, name: str) -> FloatArray:
    v = np.asarray(given, dtype=float)
    if v.size != robot.n:
        raise SelfmotionError(f"{name} needs {robot.n} values (one per joint), got {v.size}")
    return v


def acceleration_limits(robot: RobotModel, settings: OracleSettings) -> FloatArray:
    """a_i (rad/s^2): ``settings.acceleration`` for every joint (inf: none)."""
    return np.full(robot.n, float(settings.acceleration))  # type: ignore[arg-type]


def joint_velocity_limits(robot: RobotModel, settings: OracleSettings) -> FloatArray:
    """v_i (rad/s): ``settings.velocity_limits`` if given, else the model's where it has
    one, as in the QP baseline, else ``settings.velocity_default`` (inf: none)."""
    if settings.velocity_limits is not None:
        return _per_joint(robot, settings.velocity_limits, "velocity_limits")
    return velocity_limits(robot.model.velocityLimit, float(settings.velocity_default))  # type: ignore[arg-type]


def joint_effort_limits(robot: RobotModel, settings: OracleSettings) -> FloatArray:
    """tau_i^max (N m): ``settings.effort_limits`` if given, else the model's (URDF
    ``effort``) where finite and positive, else inf; all inf for the legacy criterion."""
    if settings.legacy:
        return np.full(robot.n, math.inf)
    if settings.effort_limits is not None:
        return _per_joint(robot, settings.effort_limits, "effort_limits")
    return velocity_limits(robot.model.effortLimit, math.inf)
