"""What a benchmark run does with a scenario that has a scene (the ``obstacle`` family).

* Every method's controller gets, after the paper's subtasks (62), (63), an
  :class:`ObstacleSubtask` (d_safe = :data:`D_SAFE`, every moving link against
  every obstacle). It is evaluated and logged for every method, so the
  clearance columns mean the same thing for all of them; the methods that take
  subtasks (the APF controllers, task priority, the APF inside the safety
  layer) act on it, the others (DLS, WLN, WLN + null space, gradient
  projection with its joint-range criterion, SNS) ignore it: the control
  group.
* Resolvers with a ``use_clearance`` method (qp, safe_qp, the safety layer)
  are given the rows of that block and add the velocity damper
  (selfmotion.baselines.obstacle_constraint).
* The monitor is a :class:`CollisionMonitor` on the same pairs (self-collision
  off: the family is about obstacles, and the default benchmark does not watch
  self-collision either); a contact stops the run with reason ``collision``,
  so a run with a contact never succeeds.

The code does not care which loop runs: it builds objects, and
selfmotion.sim.loop picks the compiled loop where it can.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from selfmotion.baselines.obstacle_constraint import ClearanceRows
from selfmotion.control.torque import TaskSpaceController
from selfmotion.geometry.collision import CollisionModel, collision_model
from selfmotion.robot.model import RobotModel
from selfmotion.scenarios.paper import Scenario
from selfmotion.sim.loop import RunResult
from selfmotion.sim.safety import COLLISION, CollisionMonitor

# m: the ObstacleSubtask's d_safe in the benchmark (= the damper's d_s).
D_SAFE = 0.03

_MODELS: dict[int, tuple[RobotModel, CollisionModel]] = {}


def cached_collision_model(robot: RobotModel) -> CollisionModel:
    """collision_model(robot), built once per robot object in this process."""
    hit = _MODELS.get(id(robot))
    if hit is None or hit[0] is not robot:
        hit = (robot, collision_model(robot))
        _MODELS[id(robot)] = hit
    return hit[1]


def add_scene(
    ctrl: TaskSpaceController, scenario: Scenario
) -> tuple[CollisionMonitor, ClearanceRows]:
    """Give ``ctrl`` the obstacle subtask and, where it takes them, the damper rows;
    return the collision monitor and the clearance rows (module docstring)."""
    from selfmotion.subtasks.obstacles import ObstacleSubtask

    assert scenario.scene is not None
    robot = scenario.robot
    cm = cached_collision_model(robot)
    ctrl.subtasks = [*ctrl.subtasks, ObstacleSubtask(cm, scenario.scene, d_safe=D_SAFE)]
    rows = ClearanceRows.of(ctrl.subtasks)
    assert rows is not None
    use = getattr(ctrl.resolver, "use_clearance", None)
    if use is not None:
        use(rows)
    monitor = CollisionMonitor(robot.lower, robot.upper, cm, scenario.scene, self_collision=False)
    return monitor, rows


@dataclass(frozen=True)
class ClearanceScore:
    """contact: the run stopped with ``collision``; min_clearance: the smallest
    link-obstacle distance over the logged steps and, at a contact stop, the
    distance at the stop (m, negative in penetration); pair: "body|obstacle"."""

    contact: bool
    min_clearance: float
    pair: str


def score_clearance(result: RunResult, rows: ClearanceRows) -> ClearanceScore:
    """The clearance columns of a run with a scene."""
    beta = result.log.beta
    ok = np.isfinite(beta).all(axis=1)
    d = rows.distances(beta[ok]) if ok.any() else np.empty((0, rows.stop - rows.start))
    best, pair = float("inf"), ""
    if d.size:
        k, j = np.unravel_index(int(np.argmin(d)), d.shape)
        best = float(d[k, j])
        pair = rows.labels[j].removeprefix("d(").removesuffix(")").replace(",", "|")
    stop = result.stop
    contact = stop is not None and stop.reason == COLLISION
    if contact and stop is not None and stop.value is not None and float(stop.value) < best:
        best = float(stop.value)
        hit: Any = getattr(stop, "pair", None)
        if hit:
            pair = f"{hit[0]}|{hit[1]}"
    return ClearanceScore(bool(contact), best if np.isfinite(best) else float("nan"), pair)


def obstacle_verdict(settings: Any, index: int) -> str:
    """"feasible" / "infeasible": the obstacle family's construction verdict of
    scenario ``index`` under GeneratorSettings ``settings`` (feasible ones are
    feasible by construction, or generation raises), "" for other families."""
    from selfmotion.scenarios.obstacle import OBSTACLE, is_infeasible_index

    families = settings.families
    if families[index % len(families)] != OBSTACLE:
        return ""
    return "infeasible" if is_infeasible_index(index, settings.obstacle) else "feasible"
