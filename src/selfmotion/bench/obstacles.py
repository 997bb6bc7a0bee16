"""The benchmark's ``obstacle`` family: the construction verdict of a scenario.

The set-up of a run with a scene (the obstacle subtask, the clearance rows,
the collision monitor) and its clearance score are selfmotion.sim.scene_setup's,
shared with the single-scenario commands.
"""

from __future__ import annotations

from typing import Any

__all__ = ["obstacle_verdict"]


def obstacle_verdict(settings: Any, index: int) -> str:
    """"feasible" / "infeasible": the obstacle family's construction verdict of
    scenario ``index`` under GeneratorSettings ``settings`` (feasible ones are
    feasible by construction, or generation raises), "" for other families."""
    from selfmotion.bench.obstacle_family import is_infeasible_index
    from selfmotion.scenarios.generate import OBSTACLE

    families = settings.families
    if families[index % len(families)] != OBSTACLE:
        return ""
    return "infeasible" if is_infeasible_index(index, settings.obstacle) else "feasible"
