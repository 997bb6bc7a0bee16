"""Every velocity-level method on a short pose scenario of the WAM: the orientation
and position errors fall below the pose task's success tolerances (lookahead and
torque_lookahead plan the full pose); they refuse an orientation-only task in one
line; a pose scenario file loads and runs."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from selfmotion.bench.single_run import run_single
from selfmotion.core.errors import SelfmotionError
from selfmotion.methods import registry
from selfmotion.robot.wam import wam7
from selfmotion.scenarios.files import load_scenario
from selfmotion.scenarios.generate import POSE_FAMILIES, GeneratorSettings, generate_scenario
from selfmotion.scenarios.paper import Scenario
from selfmotion.sim.run import run_scenario
from selfmotion.tasks.pose import PoseTask
from selfmotion.tasks.so3 import angle_between, quaternion_to_matrix

# pink and mink (the peers extra) get the pose as their frame task's target
# (docs/baselines.md); lookahead and torque_lookahead plan the full pose.
METHODS = list(registry.names())


@pytest.fixture(scope="module")
def pose_scenario() -> Scenario:
    """pose_hold scenario 2 of seed 0: a 15 deg, 7.5 cm step of the pose, 2.5 s."""
    s = GeneratorSettings(families=POSE_FAMILIES, t_final=2.5)
    scenario = generate_scenario(wam7(), 0, 2, s)
    assert scenario.name.endswith("pose_hold")
    return scenario


def test_the_pose_scenario_starts_with_an_orientation_error(pose_scenario: Scenario) -> None:
    x_d, _ = pose_scenario.trajectory(0.0)
    kin = pose_scenario.robot.kinematics(pose_scenario.q0)
    assert kin.rotation is not None
    start = np.degrees(angle_between(kin.rotation, quaternion_to_matrix(x_d[3:])))
    assert start > 10.0


@pytest.mark.slow
@pytest.mark.parametrize("method", METHODS)
def test_every_method_converges_on_a_pose_task(pose_scenario: Scenario, method: str) -> None:
    if method in ("pink", "mink") and importlib.util.find_spec(method) is None:
        pytest.skip(f"the peers extra is not installed ({method} missing)")
    m = run_single(pose_scenario, method, "dynamic", tolerance=0.01, loop="auto")
    assert m.completed and m.within_limits, m
    assert m.final_orientation_error < 1.0, m.final_orientation_error  # deg
    assert m.final_error < 0.01, m.final_error  # m
    if method in ("pink", "mink"):
        # their frame task is dead-beat (gain 1): it asks for the whole 15 deg step in
        # one control period, so the arm exceeds its velocity and effort limits in the
        # first steps (docs/baselines.md) and the run is not a success under the
        # default --limits all; it still converges, which is what is checked here
        assert m.limit_fault in ("velocity_limit", "torque_limit"), m.limit_fault
    else:
        assert m.success
    # the log's orientation error is the world-frame log3 the task formed
    assert m.rms_orientation_error > m.final_orientation_error


@pytest.mark.parametrize("method", ["lookahead", "torque_lookahead"])
def test_lookahead_refuses_an_orientation_task_in_one_line(
    pose_scenario: Scenario, method: str
) -> None:
    scenario = pose_scenario.with_(task=PoseTask(kind="orientation"))
    with pytest.raises(SelfmotionError, match="position or a full-pose task") as info:
        run_scenario(scenario, method)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    "method,mode", [("wln", "dynamic"), ("proposed", "dynamic"), ("safe_qp", "kinematic")]
)
def test_a_pose_task_gives_the_same_run_on_both_loops(
    pose_scenario: Scenario, method: str, mode: str
) -> None:
    """The compiled loop runs a pose task (the real-time step's pose rows): its log, the
    orientation error included, is the Python loop's to round-off."""
    from selfmotion.control.build import build_controller
    from selfmotion.sim.log import _ARRAYS
    from selfmotion.sim.loop import simulate_scenario
    from selfmotion.sim.plant import KinematicPlant, RigidBodyPlant
    from selfmotion.sim.safety import SafetyMonitor

    short = pose_scenario.with_(t_final=0.5)
    robot = short.robot
    runs = []
    for engine in ("python", "compiled"):
        ctrl = build_controller(short, method)
        plant = (RigidBodyPlant(robot, short.plant_substeps) if mode == "dynamic"
                 else KinematicPlant(robot.n))  # fmt: skip
        monitor = SafetyMonitor(robot.lower, robot.upper)
        runs.append(simulate_scenario(short, ctrl, plant, monitor, mode, engine=engine))
    a, b = runs
    assert (a.log.meta["engine"], b.log.meta["engine"]) == ("python", "compiled")
    assert a.stop is None and b.stop is None
    assert a.log.e_rot is not None and b.log.e_rot is not None
    for name in (*_ARRAYS, "e_rot"):
        np.testing.assert_allclose(getattr(b.log, name), getattr(a.log, name), atol=1e-9,
                                   rtol=0.0, err_msg=name)  # fmt: skip
    angle = np.linalg.norm(b.log.e_rot, axis=1)
    assert angle[0] > np.radians(10.0) and angle[-1] < 0.5 * angle[0]  # it turned


POSE_TOML = """\
t_final = 0.5
[robot]
name = "wam"
[start]
q0 = [0.0, 0.6, 0.0, 1.6, 0.0, 0.5, 0.0]
[trajectory]
type = "line"
start = [0.55, 0.0, 0.45]
end = [0.55, 0.05, 0.45]
period = 4.0
[task]
kind = "pose"
frame = "ee"
weights = [1, 1, 1, 1, 1, 0]
[orientation]
type = "slerp"
start_rpy = [0.0, 1.57, 0.0]
end_rpy = [0.0, 1.57, 0.3]
duration = 2.0
"""


def test_a_pose_scenario_file_loads_and_runs(tmp_path: Path) -> None:
    path = tmp_path / "pose.toml"
    path.write_text(POSE_TOML)
    scenario = load_scenario(path)
    assert scenario.task.kind == "pose" and scenario.task.size == 5
    x_d, xd_d = scenario.trajectory(1.0)
    assert x_d.shape == (7,) and xd_d.shape == (6,)
    result = run_scenario(scenario, "wln", mode="kinematic")
    assert result.status == "completed"
    assert result.log.e_rot is not None and np.all(np.isfinite(result.log.e_rot))


def test_the_obstacle_subtask_works_on_a_pose_task(tmp_path: Path) -> None:
    """The example scene with the pose held at x(q0): the APF with the obstacle
    subtask goes round the ball keeping the orientation; WLN, which ignores it, hits it."""
    example = Path(__file__).resolve().parents[2] / "examples" / "obstacle_scene.toml"
    text = example.read_text().replace(
        "[[scene.obstacles]]",
        '[orientation]\ntype = "constant"\nquaternion = [0.070737, 0.0, 0.997495, 0.0]\n\n'
        "[[scene.obstacles]]",
        1,
    )
    path = tmp_path / "pose_scene.toml"
    path.write_text(text)
    scenario = load_scenario(path)
    assert scenario.task.kind == "pose" and scenario.scene is not None
    apf = run_scenario(scenario, "proposed", mode="kinematic")
    assert apf.status == "completed"
    assert apf.log.e_rot is not None
    assert np.degrees(np.linalg.norm(apf.log.e_rot, axis=1)).max() < 0.1
    wln = run_scenario(scenario, "wln", mode="kinematic")
    assert wln.stop is not None and wln.stop.reason == "collision"
