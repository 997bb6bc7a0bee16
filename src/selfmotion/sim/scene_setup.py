"""A run with a scene: what a controller gets for it, and how the run is scored.

* The controller gets, after its own subtasks (the paper's (62), (63)), an
  :class:`ObstacleSubtask` (d_safe = :data:`D_SAFE`, every moving link against
  every obstacle). The methods that take subtasks act on it (the APF
  controllers, task priority, the APF inside the safety layer); gradient
  projection and WLN + null space take its rows as a repulsive null-space term,
  and qp, safe_qp and the safety layer as the velocity damper, through
  ``use_clearance`` (selfmotion.methods.obstacle_constraint); DLS, WLN and
  SNS ignore it.
* The monitor is a :class:`CollisionMonitor` on the same pairs (self-collision
  off) with the run's torque limit, if any: a contact stops the run with
  reason ``collision``.

``selfmotion reproduce``/``tune``/``sensitivity`` (through
selfmotion.sim.run.run_scenario) and ``benchmark`` (the ``obstacle``
family) all set a scene up here, so a scenario file's ``[scene]`` means the
same thing to every command. The code does not care which loop runs: it builds
objects, and selfmotion.sim.loop picks the compiled loop where it can.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from selfmotion.control.torque import TaskSpaceController
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray
from selfmotion.geometry.collision import CollisionModel, collision_model
from selfmotion.methods.obstacle_constraint import ClearanceRows
from selfmotion.robot.cache import per_robot
from selfmotion.robot.model import RobotModel
from selfmotion.scenarios.paper import Scenario
from selfmotion.sim.loop import RunResult
from selfmotion.sim.safety import COLLISION, CollisionMonitor
from selfmotion.subtasks.base import Subtask

__all__ = [
    "D_SAFE",
    "ClearanceScore",
    "add_scene",
    "cached_collision_model",
    "obstacle_subtask",
    "scene_rows",
    "score_clearance",
]

# m: the ObstacleSubtask's d_safe in the benchmark (= the damper's d_s).
D_SAFE = 0.03

_MODELS: dict[int, tuple[RobotModel, CollisionModel]] = {}


def cached_collision_model(robot: RobotModel) -> CollisionModel:
    """collision_model(robot), built once per robot object in this process."""
    return per_robot(_MODELS, robot, collision_model)


def obstacle_subtask(scenario: Scenario) -> Subtask:
    """The ObstacleSubtask of ``scenario.scene``: every moving link against every
    obstacle, d_safe = D_SAFE (m)."""
    from selfmotion.subtasks.obstacles import ObstacleSubtask

    if scenario.scene is None:
        raise SelfmotionError(f"scenario {scenario.name!r} has no scene")
    return ObstacleSubtask(cached_collision_model(scenario.robot), scenario.scene, d_safe=D_SAFE)


def scene_rows(scenario: Scenario, subtasks: Sequence[Subtask]) -> ClearanceRows:
    """The clearance rows a controller with ``subtasks`` has after :func:`add_scene`."""
    rows = ClearanceRows.of([*subtasks, obstacle_subtask(scenario)])
    assert rows is not None
    return rows


def add_scene(
    ctrl: TaskSpaceController, scenario: Scenario, torque_limit: FloatArray | None = None
) -> tuple[CollisionMonitor, ClearanceRows]:
    """Give ``ctrl`` the obstacle subtask and, where it takes them, the clearance
    rows; return the collision monitor (with ``torque_limit``, N m, if given) and
    the clearance rows (module docstring)."""
    assert scenario.scene is not None
    robot = scenario.robot
    cm = cached_collision_model(robot)
    ctrl.subtasks = [*ctrl.subtasks, obstacle_subtask(scenario)]
    rows = ClearanceRows.of(ctrl.subtasks)
    assert rows is not None
    use = getattr(ctrl.resolver, "use_clearance", None)
    if use is not None:
        use(rows)
    monitor = CollisionMonitor(
        robot.lower, robot.upper, cm, scenario.scene, self_collision=False,
        torque_limit=torque_limit,
    )  # fmt: skip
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
