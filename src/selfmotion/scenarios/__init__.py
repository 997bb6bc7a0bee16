"""Scenarios: a robot, a task trajectory, an initial state, gains and a horizon."""

from __future__ import annotations

from typing import TYPE_CHECKING

from selfmotion.core.lazy import lazy_exports

if TYPE_CHECKING:
    from selfmotion.scenarios.paper import PAPER_Q0, Scenario, paper_scenario
    from selfmotion.scenarios.trajectory import Lissajous, Trajectory

__all__ = ["PAPER_Q0", "Lissajous", "Scenario", "Trajectory", "paper_scenario"]

__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "Lissajous": "selfmotion.scenarios.trajectory",
        "PAPER_Q0": "selfmotion.scenarios.paper",
        "Scenario": "selfmotion.scenarios.paper",
        "Trajectory": "selfmotion.scenarios.trajectory",
        "paper_scenario": "selfmotion.scenarios.paper",
    },
)
