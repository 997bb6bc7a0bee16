"""Shared fixtures: the WAM model and random configurations inside its limits."""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.robot.model import RobotModel
from selfmotion.robot.wam import wam7


@pytest.fixture(scope="session")
def wam() -> RobotModel:
    return wam7()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20140228)


def random_configurations(robot: RobotModel, rng: np.random.Generator, count: int) -> np.ndarray:
    """Configurations drawn uniformly from the inner 90 % of the joint ranges."""
    mid = 0.5 * (robot.lower + robot.upper)
    half = 0.45 * (robot.upper - robot.lower)
    return mid + half * rng.uniform(-1.0, 1.0, size=(count, robot.n))
