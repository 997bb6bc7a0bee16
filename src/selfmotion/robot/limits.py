"""The arm's limits, all in one place: position, velocity, effort, acceleration.

:class:`ArmLimits` holds one arm's limits per joint, in SI units (rad, rad/s,
N m, rad/s^2), +inf where the arm has none, with where each came from
(``sources``). :func:`arm_limits` builds it from a :class:`RobotModel`:

- position: ``RobotModel.lower`` / ``upper`` (the URDF's ``<limit lower upper>``,
  the WAM's Table IV);
- velocity and effort: the URDF's ``<limit velocity effort>`` (Pinocchio's
  ``model.velocityLimit``, ``model.effortLimit``; a missing attribute is read
  by Pinocchio as 0 or as the largest double, both meaning "none" here);
- for the WAM (``robot/wam.py``, no URDF): effort is the joint torque at the
  3.91 A motor-current fault of the paper's Section 5.2, and the exact check is
  on the motor currents themselves (``current_map``, ``current``), through the
  50 ms first-order lag ``current_filter`` that the project's WAM safety model
  applies (docs/experiment.md, "The 3.91 A fault at start-up"); velocity is
  the project's 2 rad/s choice (Barrett publishes none, docs/model.md "Limits");
- acceleration: no arm here publishes one in its description: +inf.

:meth:`ArmLimits.with_overrides` replaces velocity or effort per run (the
benchmark's ``--velocity-limit`` / ``--effort-limit``). The loads a run puts on
the limits (``|tau| / effort``, ``|qd| / velocity``) are
:mod:`selfmotion.robot.limit_load`'s; which limits a run's success counts is
``LIMIT_CRITERIA`` (docs/benchmark.md, "Success"; with :func:`check_criterion` and
:func:`parse_limit_values` in selfmotion.core.criteria, light enough for the CLI's
flag parsing, and re-exported here).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from types import MappingProxyType

import numpy as np

from selfmotion.core.criteria import LIMIT_CRITERIA, check_criterion, parse_limit_values
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray
from selfmotion.robot import wam
from selfmotion.robot.model import RobotModel

__all__ = [
    "DEFAULT_VELOCITY_LIMIT",
    "LIMIT_CRITERIA",
    "ArmLimits",
    "arm_limits",
    "check_criterion",
    "limit_margin",
    "parse_limit_values",
    "velocity_limits",
]

# Joint-velocity limit used when the robot description gives none (the WAM's
# manufacturer publishes none): rad/s. A documented choice, see docs/baselines.md.
DEFAULT_VELOCITY_LIMIT = 2.0

# Pinocchio reads a missing <limit velocity/effort> as the largest double; a
# value at or above this means "no limit".
_NONE_ABOVE = 1e300


def _none_to_inf(values: object) -> FloatArray:
    """A description's per-joint limits with "none" (0, negative, NaN, huge) as +inf."""
    v = np.array(values, dtype=float).ravel()
    v[~np.isfinite(v) | (v <= 0.0) | (v >= _NONE_ABOVE)] = np.inf
    return v


@dataclass(frozen=True)
class ArmLimits:
    """One arm's limits per joint (module docstring). Arrays of length n, SI units,
    +inf where unknown.

    Attributes:
        lower, upper: joint position limits (rad).
        velocity: joint speed limits |qd_i| <= velocity_i (rad/s).
        effort: joint torque limits |tau_i| <= effort_i (N m).
        acceleration: joint acceleration limits (rad/s^2); +inf: none known.
        current_map: (n_motors, n) matrix giving motor currents from joint torques,
            I = current_map @ tau (A per N m), or None for an arm without
            motor-current data.
        current: per-motor current limits |I_m| <= current_m (A), or None.
        current_filter: time constant (s) of the first-order lag |I| passes through
            before it is compared with ``current`` (0: the instantaneous rule).
        sources: field name -> where its values came from (one line each).
    """

    lower: FloatArray
    upper: FloatArray
    velocity: FloatArray
    effort: FloatArray
    acceleration: FloatArray
    current_map: FloatArray | None = None
    current: FloatArray | None = None
    current_filter: float = 0.0
    sources: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = np.asarray(self.lower).size
        for name in ("upper", "velocity", "effort", "acceleration"):
            if np.asarray(getattr(self, name)).size != n:
                raise SelfmotionError(f"ArmLimits.{name} must have {n} entries (one per joint)")
        object.__setattr__(self, "sources", MappingProxyType(dict(self.sources)))

    @property
    def n(self) -> int:
        return int(np.asarray(self.lower).size)

    def with_overrides(
        self,
        velocity: Sequence[float] | None = None,
        effort: Sequence[float] | None = None,
        current_filter: float | None = None,
    ) -> ArmLimits:
        """These limits with ``velocity`` (rad/s) and/or ``effort`` (N m) replaced: one
        value for every joint or one per joint, each > 0 (+inf: no limit). An effort
        override also drops the motor-current check, so the given values are the
        torque limits exactly. ``current_filter`` (s, >= 0) replaces the fault
        rule's filter time constant."""
        out = self
        sources = dict(self.sources)
        if current_filter is not None:
            if not (math.isfinite(current_filter) and current_filter >= 0.0):
                raise SelfmotionError(
                    f"--fault-filter must be a number >= 0 s, got {current_filter!r}"
                )
            out = replace(out, current_filter=float(current_filter))
            if "current" in sources:
                sources["current"] += f"; filter overridden for this run ({current_filter:g} s)"
        if velocity is not None:
            out = replace(out, velocity=_override(velocity, self.n, "--velocity-limit", "rad/s"))
            sources["velocity"] = "overridden for this run (--velocity-limit)"
        if effort is not None:
            out = replace(
                out,
                effort=_override(effort, self.n, "--effort-limit", "N m"),
                current_map=None,
                current=None,
            )
            sources["effort"] = "overridden for this run (--effort-limit)"
            sources.pop("current", None)
        return replace(out, sources=sources)


def _override(values: Sequence[float], n: int, flag: str, unit: str) -> FloatArray:
    v = np.array([float(x) for x in values], dtype=float)
    if v.size not in (1, n):
        raise SelfmotionError(f"{flag} takes 1 value or {n} (one per joint), got {v.size}")
    bad = ~(v > 0.0)  # NaN, zero and negative alike
    if np.any(bad):
        i = int(np.argmax(bad))
        where = "" if v.size == 1 else f" (joint {i + 1})"
        raise SelfmotionError(f"{flag} must be > 0 {unit}{where}, got {v[i]:g}")
    return np.full(n, v[0]) if v.size == 1 else v


def arm_limits(robot: RobotModel) -> ArmLimits:
    """The limits of ``robot`` (module docstring): from its description, and for the
    WAM (``robot.name == "wam7"``) from Barrett's and the paper's data in ``robot/wam.py``."""
    n = robot.n
    lower = np.array(robot.lower, dtype=float)
    upper = np.array(robot.upper, dtype=float)
    none = np.full(n, np.inf)
    if robot.name == "wam7":
        return ArmLimits(
            lower=lower,
            upper=upper,
            velocity=np.full(n, wam.VELOCITY_LIMIT),
            effort=wam.fault_torques(),
            acceleration=none,
            current_map=wam.current_map(),
            current=np.full(n, wam.FAULT_CURRENT_A),
            current_filter=wam.FAULT_FILTER_S,
            sources={
                "position": "the paper's Table IV (robot/wam.py LOWER, UPPER)",
                "velocity": "a choice: 2 rad/s per joint, Barrett publishes none (docs/model.md)",
                "effort": "torque at the 3.91 A fault, the pair partner carrying none "
                "(paper Sec. 5.2, Kt and j2mp; robot/wam.py fault_torques)",
                "current": "3.91 A per motor, the fault of the paper's Section 5.2, on |I| "
                "through a 50 ms first-order lag (docs/experiment.md)",
                "acceleration": "none published: not limited",
            },
        )
    vel = _none_to_inf(robot.model.velocityLimit)
    eff = _none_to_inf(robot.model.effortLimit)
    return ArmLimits(
        lower=lower,
        upper=upper,
        velocity=vel,
        effort=eff,
        acceleration=none,
        sources={
            "position": "the robot description (<limit lower upper>)",
            "velocity": "the robot description (<limit velocity>)"
            + ("" if np.all(np.isfinite(vel)) else "; +inf where it gives none"),
            "effort": "the robot description (<limit effort>)"
            + ("" if np.all(np.isfinite(eff)) else "; +inf where it gives none"),
            "acceleration": "none in the robot description: not limited",
        },
    )


def velocity_limits(
    model_limits: FloatArray, default: float = DEFAULT_VELOCITY_LIMIT
) -> FloatArray:
    """Joint-velocity limits (rad/s): the model's where finite and positive, else ``default``."""
    v = np.asarray(model_limits, dtype=float).copy()
    bad = ~np.isfinite(v) | (v <= 0.0) | (v > 1e10)
    v[bad] = default
    return v


def limit_margin(q: FloatArray, lower: FloatArray, upper: FloatArray) -> FloatArray:
    """Distance to the nearer joint limit (rad) per sample and joint; negative if crossed."""
    return np.minimum(q - lower, upper - q)
