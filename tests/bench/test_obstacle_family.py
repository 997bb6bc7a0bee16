"""The obstacle benchmark family: determinism, the feasible-by-construction
claim, the infeasibility certificate, the clearance columns and summary."""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.bench.obstacle_family import (
    PathGeometry,
    ee_point_gap,
    generate_obstacle_case,
    is_infeasible_index,
)
from selfmotion.bench.obstacle_summary import obstacle_summary
from selfmotion.bench.obstacles import obstacle_verdict
from selfmotion.bench.robots import load_robot
from selfmotion.bench.single_run import run_single
from selfmotion.bench.summary import summarize_runs
from selfmotion.control.build import build_controller
from selfmotion.core.criteria import DEFAULT_TOLERANCE
from selfmotion.core.errors import SelfmotionError
from selfmotion.geometry import Obstacle, Scene
from selfmotion.robot.wam import wam7
from selfmotion.scenarios.generate import GeneratorSettings, ObstacleSettings
from selfmotion.scenarios.line import StraightLine
from selfmotion.scenarios.paper import Scenario
from selfmotion.sim.scene_setup import D_SAFE, add_scene, cached_collision_model

# The elbow-ball run of docs/obstacles.md section 6 (tests/sim/test_collision.py).
Q0 = np.array([0.0, 0.7, 0.0, 1.9, 0.0, 0.4, 0.0])
BALL = Obstacle.sphere((0.387, 0.18, 0.46), 0.05, name="ball")


def elbow_ball() -> Scenario:
    robot = wam7()
    x0 = robot.forward_kinematics(Q0)
    end = x0 + np.array([0.0, 0.35, 0.0])
    line = StraightLine(start=tuple(x0), end=(end[0], end[1], end[2]), period=4.0)
    return Scenario(
        "elbow-ball", robot, line, Q0, np.zeros(7), t_final=2.0, dt=1e-2, scene=Scene([BALL])
    ).validated()


def test_family_is_known_but_not_in_the_default_cycle() -> None:
    assert "obstacle" not in GeneratorSettings().families
    GeneratorSettings(families=("obstacle",))
    with pytest.raises(SelfmotionError, match="unknown scenario families"):
        GeneratorSettings(families=("obstacles",))


def test_infeasible_indices_are_about_seven_percent() -> None:
    bad = [i for i in range(200) if is_infeasible_index(i)]
    assert len(bad) == 14 and bad[0] == 13
    s = GeneratorSettings(families=("obstacle",))
    assert obstacle_verdict(s, 13) == "infeasible" and obstacle_verdict(s, 12) == "feasible"
    assert obstacle_verdict(GeneratorSettings(), 13) == ""


def test_infeasible_scenario_is_deterministic_and_swallows_the_final_target() -> None:
    robot = wam7()
    a = generate_obstacle_case(robot, 0, 13)
    b = generate_obstacle_case(robot, 0, 13)
    assert a.scenario.scene == b.scenario.scene
    assert np.array_equal(a.scenario.q0, b.scenario.q0)
    assert not a.certificate.feasible
    assert a.scenario.scene is not None
    (ball,) = a.scenario.scene.obstacles
    x_end = np.asarray(a.scenario.trajectory(a.scenario.t_final)[0])
    assert np.allclose(ball.position, x_end)
    delta = ee_point_gap(cached_collision_model(robot), a.scenario.q0)
    assert ball.radius > DEFAULT_TOLERANCE + delta
    assert generate_obstacle_case(robot, 1, 13).scenario.scene != a.scenario.scene


@pytest.mark.parametrize("robot_name,low,high", [("wam", 0.0, 0.0), ("panda", 0.01, 0.03)])
def test_end_effector_gap(robot_name: str, low: float, high: float) -> None:
    """delta: 0 on the WAM (the flange point is inside link7's capsule), about
    2 cm on the Panda (its TCP sits between the fingers)."""
    robot = load_robot(robot_name)
    cm = cached_collision_model(robot)
    rng = np.random.default_rng(3)
    deltas = [
        ee_point_gap(cm, rng.uniform(robot.lower, robot.upper)) for _ in range(3)
    ]
    assert np.ptp(deltas) < 1e-9  # a constant of the body
    assert low <= deltas[0] <= high


def test_infeasible_certificate_holds_where_the_hand_reaches_the_target() -> None:
    """Put the hand exactly on the swallowed target (by IK from the path): every
    arm geometry of the hand's body is then inside the ball, i.e. in contact."""
    robot = wam7()
    cm = cached_collision_model(robot)
    case = generate_obstacle_case(robot, 0, 13)
    sc = case.scenario
    assert sc.scene is not None
    (ball,) = sc.scene.obstacles
    q = sc.q0.copy()
    target = np.asarray(sc.trajectory(sc.t_final)[0])
    for _ in range(200):  # damped Newton on x(q) = target, inside the limits
        kin = robot.kinematics(q)
        e = target - kin.x
        if np.linalg.norm(e) < 1e-6:
            break
        jac = kin.jacobian
        q = np.clip(q + jac.T @ np.linalg.solve(jac @ jac.T + 1e-4 * np.eye(3), e),
                    robot.lower, robot.upper)
    assert np.linalg.norm(robot.kinematics(q).x - target) < DEFAULT_TOLERANCE
    d = PathGeometry(cm, q[None, :]).clearance(ball)
    assert d < 0.0


@pytest.mark.slow
@pytest.mark.parametrize("robot_name,index", [("wam", 0)])
def test_feasible_by_construction(robot_name: str, index: int) -> None:
    """The reference run, made again on the scenario WITH its obstacle under the
    collision monitor, succeeds without contact at the recorded clearance."""
    from selfmotion.bench.metrics import score_run
    from selfmotion.sim.loop import simulate_scenario
    from selfmotion.sim.plant import KinematicPlant

    robot = load_robot(robot_name)
    s = ObstacleSettings()
    case = generate_obstacle_case(robot, 0, index, settings=s)
    again = generate_obstacle_case(robot, 0, index, settings=s)
    assert case.scenario.scene == again.scenario.scene  # deterministic
    assert case.certificate.feasible
    sc = case.scenario
    ctrl = build_controller(sc, s.reference)
    base = list(ctrl.subtasks)
    monitor, _ = add_scene(ctrl, sc)
    ctrl.subtasks = base  # the reference method as generated, the monitor watching
    ctrl.resolver.use_clearance(None)  # type: ignore[attr-defined]
    result = simulate_scenario(sc, ctrl, KinematicPlant(robot.n), monitor, "kinematic")
    m = score_run(result, robot.lower, robot.upper, scenario=sc.name, family="obstacle",
                  controller=s.reference, mode="kinematic")
    assert result.stop is None and m.success
    d = np.array([monitor.distances.distances(q).min() for q in result.log.q])
    assert d.min() == pytest.approx(case.certificate.clearance, abs=1e-6)
    assert s.clearance[0] * 0.5 <= d.min() <= s.clearance[1] + 1e-6


@pytest.mark.slow
def test_contact_fails_the_run_and_clearance_is_reported() -> None:
    sc = elbow_ball()
    # scored on the joint limits and the contact only (`--limits position`): this test is
    # about the contact rule; under the default `all` the APF run also exceeds the WAM's
    # 2 rad/s velocity limit, checked below
    dls = run_single(sc, "dls", "kinematic", DEFAULT_TOLERANCE, limits="position").row()
    apf = run_single(sc, "conventional", "kinematic", DEFAULT_TOLERANCE, limits="position").row()
    strict = run_single(sc, "conventional", "kinematic", DEFAULT_TOLERANCE).row()
    assert strict["success_position"] and not strict["success"]
    assert strict["limit_fault"] == "velocity_limit" and strict["velocity_ratio"] > 1.0
    assert dls["contact"] and not dls["success"] and dls["stop_reason"] == "collision"
    assert dls["min_clearance"] <= 0.0 and dls["clearance_pair"] == "link4|ball"
    assert not apf["contact"] and apf["success"]
    assert apf["min_clearance"] > D_SAFE
    # the paper's subtasks alone decide beta_positive; manipulability is its own column
    assert apf["beta_positive"] and 0.0 < apf["min_manipulability"] < 1.0
    rows = [dict(r, obstacle_feasible="feasible") for r in (dls, apf)]
    summary = summarize_runs(rows, ["dls", "conventional"])
    o = summary["obstacle"]["controllers"]
    assert o["dls"]["contact_stops"] == 1 and o["conventional"]["contact_stops"] == 0
    assert o["dls"]["min_min_clearance"] == dls["min_clearance"]
    assert o["conventional"]["median_min_clearance"] == apf["min_clearance"]
    assert o["conventional"]["success_rate_feasible"] == 1.0
    assert obstacle_summary([dict(r, obstacle_feasible="") for r in rows], ["dls"]) is None
