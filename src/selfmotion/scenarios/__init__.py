"""Scenarios: a robot, a task trajectory, an initial state, gains and a horizon."""

from selfmotion.scenarios.paper import PAPER_Q0, Scenario, paper_scenario
from selfmotion.scenarios.trajectory import Lissajous, Trajectory

__all__ = ["PAPER_Q0", "Lissajous", "Scenario", "Trajectory", "paper_scenario"]
