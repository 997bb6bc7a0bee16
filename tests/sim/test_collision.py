"""The collision stop: CollisionMonitor's rule, and a run with a sphere where the
WAM's elbow passes, stopped under the paper's subtasks and completed when an
ObstacleSubtask is appended to them."""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.control.build import build_controller, paper_subtasks
from selfmotion.control.torque import TaskSpaceController
from selfmotion.core.status import Status
from selfmotion.geometry import Obstacle, Scene, wam_collision_model
from selfmotion.robot.wam import wam7
from selfmotion.scenarios.line import StraightLine
from selfmotion.scenarios.paper import Scenario
from selfmotion.sim.loop import simulate
from selfmotion.sim.plant import KinematicPlant
from selfmotion.sim.safety import CollisionMonitor, CollisionStop
from selfmotion.subtasks import ObstacleSubtask

# Found by experiment (docs/obstacles.md): from Q0 the hand slides 0.35 m along
# +y in 2 s; the elbow (joint 4) moves from y = 0 to y = 0.19 m at x = 0.39 m,
# z = 0.39 -> 0.35 m. BALL sits 7 cm above that path, 7.2 cm from the arm at t = 0.
Q0 = np.array([0.0, 0.7, 0.0, 1.9, 0.0, 0.4, 0.0])
BALL = Obstacle.sphere((0.387, 0.18, 0.46), 0.05, name="ball")


def _scenario() -> Scenario:
    robot = wam7()
    x0 = robot.forward_kinematics(Q0)
    end = x0 + np.array([0.0, 0.35, 0.0])
    line = StraightLine(start=tuple(x0), end=(end[0], end[1], end[2]), period=4.0)
    return Scenario(
        "elbow-ball", robot, line, Q0, np.zeros(7), t_final=2.0, dt=1e-2, scene=Scene([BALL])
    ).validated()


def test_collision_status_code() -> None:
    assert Status.COLLISION.reason == "collision"


def test_monitor_interpolates_the_contact_time_and_names_the_pair() -> None:
    robot = wam7()
    cm = wam_collision_model(robot)
    q = np.zeros(7)  # straight up: the forearm runs along z from 0.55 to 0.85 m
    scene = Scene([Obstacle.sphere((0.1, 0.0, 0.7), 0.05, name="ball")])
    mon = CollisionMonitor(robot.lower, robot.upper, cm, scene)
    d_q = mon.distances.compute(q).distance.min()
    assert d_q == pytest.approx(0.1 - 0.05 - 0.028)  # centre to axis - radii
    q1 = np.array([0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0])  # lean towards +x
    assert mon.check(0.0, q, 0.1, q, None) is None
    stop = mon.check(0.0, q, 0.1, q1, None)
    assert isinstance(stop, CollisionStop)
    assert stop.reason == "collision" and stop.pair == ("link5", "ball")
    assert 0.0 < stop.time < 0.1 and stop.value is not None and stop.value <= 0.0
    assert "link5" in stop.detail and "ball" in stop.detail
    # the joint-limit rule still applies, and wins when it comes first
    past = q1.copy()
    past[1] = 2.1
    assert mon.check(0.0, q, 0.1, past, None).reason == "joint_limit"  # type: ignore[union-attr]


def test_runs_with_obstacles_take_the_compiled_loop() -> None:
    """The WAM's primitives pack: "auto" takes the compiled loop; a mesh model (the
    Panda's URDF geometry) has no compiled form and says why."""
    from selfmotion.geometry import panda_collision_model
    from selfmotion.robot.urdf import panda
    from selfmotion.sim import compiled

    sc = _scenario()
    assert sc.scene is not None
    cm = wam_collision_model(sc.robot)
    base = build_controller(sc, "conventional")
    ctrl = TaskSpaceController(
        sc.robot, base.resolver, [*paper_subtasks(sc), ObstacleSubtask(cm, sc.scene)], base.gains
    )
    monitor = CollisionMonitor(sc.robot.lower, sc.robot.upper, cm, sc.scene)
    plant = KinematicPlant(sc.robot.n)
    assert not isinstance(compiled.prepare(ctrl, plant, monitor), str)
    robot = panda()
    pcm = panda_collision_model(robot)
    sub = ObstacleSubtask(pcm, sc.scene)
    assert sub.block is None and "Convex" in str(sub.compiled_reason)
    pmon = CollisionMonitor(robot.lower, robot.upper, pcm, sc.scene)
    reason = compiled.prepare(base, plant, pmon)
    assert isinstance(reason, str) and "CollisionMonitor's geometry" in reason


@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_obstacle_on_the_elbow_path_stops_one_method_and_not_the_other(engine: str) -> None:
    sc = _scenario()
    assert sc.scene is not None
    robot = sc.robot
    cm = wam_collision_model(robot)
    base = build_controller(sc, "conventional")
    avoid = [*paper_subtasks(sc), ObstacleSubtask(cm, sc.scene, d_safe=0.03)]
    runs = {}
    for name, subtasks in (("ignores", paper_subtasks(sc)), ("avoids", avoid)):
        ctrl = TaskSpaceController(robot, base.resolver, subtasks, base.gains, name=name)
        monitor = CollisionMonitor(robot.lower, robot.upper, cm, sc.scene)
        run = simulate(
            ctrl,
            KinematicPlant(robot.n),
            sc.trajectory,
            sc.q0,
            sc.qd0,
            sc.t_final,
            sc.dt,
            monitor,
            mode="kinematic",
            engine=engine,  # type: ignore[arg-type]
        )
        assert run.log.meta["engine"] == engine
        runs[name] = (run, monitor)
    stopped, _ = runs["ignores"]
    assert stopped.status == "stopped" and stopped.stop is not None
    assert stopped.stop.reason == "collision"
    assert isinstance(stopped.stop, CollisionStop) and stopped.stop.pair == ("link4", "ball")
    assert 0.5 < stopped.stop.time < 1.5
    done, monitor = runs["avoids"]
    assert done.status == "completed", done.stop
    clearance = min(monitor.distances.compute(q).distance.min() for q in done.log.q)
    assert clearance > 0.03
    assert np.abs(done.log.e).max() < 5e-3  # the task is still tracked (m)
    assert "d(link4,ball)" in [lab for s in avoid for lab in s.labels()]
