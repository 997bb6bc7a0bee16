"""The oracle's settings for the limits a benchmark's success counts.

Success (``--limits``, selfmotion.bench.metrics) counts the arm's
:class:`~selfmotion.robot.limits.ArmLimits`; the oracle's ``limits`` criterion
bounds per-joint velocity and torque, by default the model's description's
(URDF ``velocity``, ``effort``). :func:`arm_oracle_settings` makes the oracle ask
success's question on the same arrays:

* velocity: ``ArmLimits.velocity`` when the criterion counts it
  (``position+velocity``, ``all``), else none;
* torque: in dynamic mode under ``all``, ``ArmLimits.effort``, and for an arm
  with a motor-current rule (the WAM's 3.91 A) the per-joint box inside it
  (:func:`selfmotion.robot.current_box.current_safe_effort`: a sufficient
  condition, so a ``feasible`` verdict holds under the current rule too); else none.

A value is passed to the settings only where it differs from what the oracle
reads from the model anyway, so an arm whose description has its limits (the
Panda) keeps the settings, and the cache keys, of the oracle's defaults. The
kinematic-legacy criterion is returned unchanged (it answers its own question).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from selfmotion.core.criteria import check_criterion
from selfmotion.feasibility.oracle_settings import (
    OracleSettings,
    joint_effort_limits,
    joint_velocity_limits,
)
from selfmotion.robot.current_box import current_safe_effort
from selfmotion.robot.limits import ArmLimits
from selfmotion.robot.model import RobotModel

__all__ = ["arm_oracle_settings"]


def arm_oracle_settings(
    robot: RobotModel,
    arm: ArmLimits,
    limits: str = "all",
    mode: str = "dynamic",
    base: OracleSettings | None = None,
) -> OracleSettings:
    """``base`` (default: the oracle's defaults) judged on the limits success counts
    under ``limits`` in ``mode`` (module docstring)."""
    base = base or OracleSettings()
    if base.legacy:
        return base
    check_criterion(limits)
    none = np.full(robot.n, math.inf)
    velocity = np.asarray(arm.velocity, dtype=float) if limits != "position" else none
    effort = current_safe_effort(arm) if limits == "all" and mode == "dynamic" else none
    plain = replace(base, velocity_limits=None, effort_limits=None)
    same_v = np.array_equal(joint_velocity_limits(robot, plain), velocity)
    same_e = np.array_equal(joint_effort_limits(robot, plain), effort)
    return replace(
        base,
        velocity_limits=None if same_v else tuple(float(v) for v in velocity),
        effort_limits=None if same_e else tuple(float(v) for v in effort),
    )
