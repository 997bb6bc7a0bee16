"""selfmotion.feasibility.arm_settings: the oracle judged on the limits success counts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from selfmotion.bench.config import BenchmarkConfig
from selfmotion.bench.feasibility import FeasibilityOptions, oracle_settings
from selfmotion.feasibility.arm_settings import arm_oracle_settings
from selfmotion.feasibility.oracle_settings import (
    LEGACY,
    OracleSettings,
    joint_effort_limits,
    joint_velocity_limits,
)
from selfmotion.robot.current_box import current_safe_effort
from selfmotion.robot.limits import arm_limits
from selfmotion.robot.model import RobotModel


def test_the_wam_oracle_reads_the_arms_velocity_and_current_box(wam: RobotModel) -> None:
    arm = arm_limits(wam)
    s = arm_oracle_settings(wam, arm)
    assert np.array_equal(joint_velocity_limits(wam, s), arm.velocity)  # 2 rad/s
    assert np.array_equal(joint_effort_limits(wam, s), current_safe_effort(arm))
    # the model alone has neither: the defaults would judge on position only
    assert np.all(np.isinf(joint_velocity_limits(wam, OracleSettings())))


@pytest.mark.parametrize(
    ("limits", "mode", "velocity", "effort"),
    [("position", "dynamic", False, False), ("position+velocity", "dynamic", True, False),
     ("all", "kinematic", True, False), ("all", "dynamic", True, True)],
)  # fmt: skip
def test_the_oracle_counts_what_the_criterion_counts(
    wam: RobotModel, limits: str, mode: str, velocity: bool, effort: bool
) -> None:
    s = arm_oracle_settings(wam, arm_limits(wam), limits, mode)
    assert bool(np.all(np.isfinite(joint_velocity_limits(wam, s)))) is velocity
    assert bool(np.all(np.isfinite(joint_effort_limits(wam, s)))) is effort


def test_an_arm_whose_description_has_its_limits_keeps_the_default_settings() -> None:
    """The Panda: the arm's limits are the URDF's, so the settings (and the cache
    keys of every verdict) are the oracle's defaults."""
    from selfmotion.robot.urdf import panda

    try:
        robot = panda()
    except Exception as exc:  # the arms extra is optional
        pytest.skip(f"no Panda description: {exc}")
    assert arm_oracle_settings(robot, arm_limits(robot)) == OracleSettings()


def test_the_legacy_criterion_is_left_alone(wam: RobotModel) -> None:
    legacy = OracleSettings(criterion=LEGACY)
    assert arm_oracle_settings(wam, arm_limits(wam)) != legacy
    assert arm_oracle_settings(wam, arm_limits(wam), base=legacy) is legacy


def test_the_benchmark_asks_its_own_criterion_and_overrides() -> None:
    config = BenchmarkConfig(robot="wam", scenarios=1, velocity_limit=(1.5,), tolerance=0.02)
    s = oracle_settings(config, FeasibilityOptions())
    assert s.velocity_limits == (1.5,) * 7 and s.tolerance == 0.02
    assert s.effort_limits is not None and all(math.isfinite(v) for v in s.effort_limits)
    given = OracleSettings(knots=20)
    assert oracle_settings(config, FeasibilityOptions(settings=given)).velocity_limits is None


def test_the_benchmark_passes_its_angle_tolerance_to_the_oracle() -> None:
    config = BenchmarkConfig(robot="wam", scenarios=1, orientation_tolerance=2.5)
    assert oracle_settings(config, FeasibilityOptions()).orientation_tolerance == 2.5
    given = FeasibilityOptions(settings=OracleSettings(knots=20))
    assert oracle_settings(config, given).orientation_tolerance == 2.5
    # the position dict (and so a position verdict's cache key) does not carry it
    assert "orientation_tolerance" not in oracle_settings(config, given).as_dict()
    assert oracle_settings(config, given).as_dict(pose=True)["orientation_tolerance"] == 2.5
