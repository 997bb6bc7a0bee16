"""The benchmark's scenario source: every family of the seeded generator, obstacle included.

The plain families come from :func:`selfmotion.scenarios.generate.generate_scenario`;
the ``obstacle`` family (:mod:`selfmotion.bench.obstacle_family`) runs two
controllers to place its obstacle, so it is drawn here, above the methods.
"""

from __future__ import annotations

from selfmotion.bench.obstacle_family import generate_obstacle_case
from selfmotion.robot.model import RobotModel
from selfmotion.scenarios.generate import OBSTACLE, GeneratorSettings, generate_scenario
from selfmotion.scenarios.paper import Scenario

__all__ = ["benchmark_scenario"]


def benchmark_scenario(
    robot: RobotModel, seed: int, index: int, settings: GeneratorSettings | None = None
) -> Scenario:
    """Scenario ``index`` of seed ``seed`` in the family cycle of ``settings``."""
    s = settings or GeneratorSettings()
    if s.families[index % len(s.families)] == OBSTACLE:
        return generate_obstacle_case(robot, seed, index, s.t_final, s.dt, s.obstacle).scenario
    return generate_scenario(robot, seed, index, s)
