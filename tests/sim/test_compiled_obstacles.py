"""Obstacle and self-collision subtasks and the collision monitor on the compiled
loop give the Python loop's run, to round-off (the tolerances of
tests/sim/test_compiled.py).

Scene: three obstacles of three kinds around the WAM's elbow and hand path
(the sphere of tests/sim/test_collision.py 7 cm above the elbow's path, a box
under the hand, a cylinder post beside the upper arm); the subtasks: the
paper's (62)-(63), an ObstacleSubtask (7 links x 3 obstacles) and the
SelfCollisionSubtask; the CollisionMonitor watches every pair.

The proposed controller on the dynamic plant is run for 0.5 s only: with the
obstacle subtasks that run is chaotic after ~0.6 s (on the Python loop alone a
1e-15 rad change of q0 grows to 1e-2 rad by t = 2 s, with qd up to 5.8 rad/s),
so the two loops, which differ by round-off, agree only over its first part
(docs/simulation.md, "A chaotic configuration").
"""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.control.build import build_controller, paper_subtasks
from selfmotion.control.torque import TaskSpaceController
from selfmotion.geometry import Obstacle, Scene, wam_collision_model
from selfmotion.robot.wam import wam7
from selfmotion.scenarios.line import StraightLine
from selfmotion.scenarios.paper import Scenario
from selfmotion.sim.loop import RunResult, simulate
from selfmotion.sim.plant import KinematicPlant, RigidBodyPlant
from selfmotion.sim.safety import CollisionMonitor, CollisionStop
from selfmotion.subtasks import ObstacleSubtask, SelfCollisionSubtask
from tests.sim.test_compiled import _assert_same

Q0 = np.array([0.0, 0.7, 0.0, 1.9, 0.0, 0.4, 0.0])
SCENE = Scene(
    [
        Obstacle.sphere((0.387, 0.18, 0.46), 0.05, name="ball"),
        Obstacle.box((0.62, 0.2, -0.06), (0.2, 0.3, 0.1), rpy=(0.0, 0.0, 0.3), name="crate"),
        Obstacle.cylinder((0.2, 0.32, 0.3), 0.04, 0.6, name="post"),
    ]
)


def _scenario(t_final: float) -> Scenario:
    robot = wam7()
    x0 = robot.forward_kinematics(Q0)
    end = x0 + np.array([0.0, 0.35, 0.0])
    line = StraightLine(start=tuple(x0), end=(end[0], end[1], end[2]), period=4.0)
    return Scenario(
        "elbow-3", robot, line, Q0, np.zeros(7), t_final=t_final, dt=1e-2, scene=SCENE
    ).validated()


def _run(
    method: str, mode: str, engine: str, t_final: float, clearance: bool = False
) -> RunResult:
    sc = _scenario(t_final)
    robot = sc.robot
    cm = wam_collision_model(robot)
    base = build_controller(sc, method)
    subtasks = [
        *paper_subtasks(sc),
        ObstacleSubtask(cm, SCENE, d_safe=0.03),
        SelfCollisionSubtask(cm),
    ]
    ctrl = TaskSpaceController(robot, base.resolver, subtasks, base.gains, name=method)
    if clearance:  # the obstacle push of gradient projection / WLN + null space
        from selfmotion.methods.obstacle_constraint import ClearanceRows

        ctrl.resolver.use_clearance(ClearanceRows.of(subtasks))  # type: ignore[attr-defined]
    monitor = CollisionMonitor(robot.lower, robot.upper, cm, SCENE)
    plant = KinematicPlant(robot.n) if mode == "kinematic" else RigidBodyPlant(robot)
    return simulate(
        ctrl, plant, sc.trajectory, sc.q0, sc.qd0, sc.t_final, sc.dt, monitor, mode=mode,
        engine=engine,  # type: ignore[arg-type]
    )  # fmt: skip


CASES = [
    ("proposed_sec51", "kinematic", 2.0, "completed"),
    ("proposed_sec51", "dynamic", 0.5, "completed"),
    ("gradient_projection", "kinematic", 2.0, "stopped"),
    ("gradient_projection", "dynamic", 2.0, "stopped"),
    ("task_priority", "dynamic", 2.0, "completed"),
]


@pytest.mark.parametrize(("method", "mode", "t_final", "status"), CASES)
def test_three_obstacle_scene_same_run_on_both_loops(
    method: str, mode: str, t_final: float, status: str
) -> None:
    a = _run(method, mode, "python", t_final)
    b = _run(method, mode, "compiled", t_final)
    assert a.status == status
    _assert_same(a, b)
    # the obstacle betas are in the log: the run came near the obstacles
    clearance = a.log.beta[:, 8 : 8 + 21].min() + 0.03
    assert clearance < 0.08
    if status == "stopped":
        assert isinstance(a.stop, CollisionStop) and isinstance(b.stop, CollisionStop)
        assert a.stop.pair == b.stop.pair == ("link4", "ball")
        assert b.stop.value == pytest.approx(a.stop.value, abs=1e-12)


@pytest.mark.parametrize("method", ["gradient_projection", "wln_nullspace"])
def test_the_obstacle_push_is_the_same_on_both_loops(method: str) -> None:
    """With the clearance rows (use_clearance) gradient projection and WLN + null space
    push away from the obstacles: the run that stops at the ball without the push
    (gradient projection, CASES) completes, and both loops give the same run."""
    a = _run(method, "kinematic", "python", 2.0, clearance=True)
    b = _run(method, "kinematic", "compiled", 2.0, clearance=True)
    assert a.log.meta.get("engine") != b.log.meta.get("engine")
    assert a.status == "completed", a.stop
    _assert_same(a, b)
