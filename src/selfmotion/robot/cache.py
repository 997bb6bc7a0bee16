"""One object per robot model and process (collision models, bound solvers, ...)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

from selfmotion.robot.model import RobotModel

__all__ = ["T", "per_robot"]

T = TypeVar("T")


def per_robot(store: dict[int, tuple[RobotModel, T]], robot: RobotModel,
              build: Callable[[RobotModel], T]) -> T:  # fmt: skip
    """``build(robot)``, made once per robot object and kept in ``store`` (keyed by
    id, with the robot kept alongside, so a new object at a recycled id is rebuilt)."""
    hit = store.get(id(robot))
    if hit is None or hit[0] is not robot:
        hit = (robot, build(robot))
        store[id(robot)] = hit
    return hit[1]
