"""The torque law as an affine map of qd_ref (control/torque_map.py) against the law itself.

A probe resolver asks for the TorqueMap and answers a random qd_ref; the torque
the controller then sends (TaskSpaceController.step: control.stages, Pinocchio)
must be A qd_ref + b to 1e-9 N m, on random states and a sequence of steps
(first step without a previous reference, later ones with it), for both
reference holds, with and without the acceleration feed-forward, on the Panda
(effort limits) and the WAM (rotor inertia, friction). The held command must
be hold_gain qd_ref + hold_offset. Other resolvers get no map.
"""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.bench.robots import load_robot
from selfmotion.control.torque import TaskSpaceController, TorqueGains
from selfmotion.methods.base import Resolution, ResolverInput, TorqueMap
from selfmotion.robot.model import RobotModel
from selfmotion.subtasks.base import Subtask
from selfmotion.subtasks.joint_limits import JointLimitSubtask
from selfmotion.subtasks.manipulability import ManipulabilitySubtask
from selfmotion.tasks.pose import PoseTask


class _Probe:
    """Answers a random qd_ref and keeps what it was given."""

    name = "probe"
    needs_torque_map = True

    def __init__(self, rng: np.random.Generator, n: int) -> None:
        self.rng, self.n = rng, n
        self.maps: list[TorqueMap | None] = []
        self.answers: list[np.ndarray] = []

    def reset(self) -> None:
        self.maps.clear()
        self.answers.clear()

    def resolve(self, inp: ResolverInput) -> Resolution:
        self.maps.append(inp.torque)
        qd = self.rng.uniform(-1.5, 1.5, self.n)
        self.answers.append(qd)
        return Resolution(qd_ref=qd, w=np.ones(self.n), e_n=np.zeros(self.n))


@pytest.fixture(scope="module", params=["panda", "wam"])
def robot(request: pytest.FixtureRequest) -> RobotModel:
    return load_robot(request.param, None, None)


@pytest.mark.parametrize("hold", ["midpoint", "zoh"])
@pytest.mark.parametrize("feedforward", [True, False])
def test_the_map_gives_the_torque_the_controller_sends(
    robot: RobotModel, hold: str, feedforward: bool
) -> None:
    rng = np.random.default_rng(7)
    n = robot.n
    probe = _Probe(rng, n)
    gains = TorqueGains(k=40.0, feedforward_acceleration=feedforward, reference_hold=hold)
    subtasks: list[Subtask] = [JointLimitSubtask(robot.lower, robot.upper), ManipulabilitySubtask()]
    ctrl = TaskSpaceController(robot, probe, subtasks, gains)
    dt = 1e-3
    worst = 0.0
    for k in range(12):
        q = robot.lower + (robot.upper - robot.lower) * rng.uniform(0.1, 0.9, n)
        qd = rng.uniform(-1.0, 1.0, n)
        x_d = rng.uniform(-0.5, 0.5, 3)
        xd_d = rng.uniform(-0.3, 0.3, 3)
        out = ctrl.step(k * dt, q, qd, x_d, xd_d, dt)
        tmap = probe.maps[-1]
        assert tmap is not None
        x = probe.answers[-1]
        np.testing.assert_allclose(tmap.a @ x + tmap.b, out.tau, rtol=0, atol=1e-9)
        offset = np.zeros(n) if tmap.hold_offset is None else tmap.hold_offset
        np.testing.assert_allclose(tmap.hold_gain * x + offset, out.qd_ref, rtol=0, atol=1e-12)
        worst = max(worst, float(np.max(np.abs(out.tau))))
    assert worst > 1.0  # the law did produce torque: the comparison is not of zeros


def test_the_map_is_the_first_step_without_a_previous_reference(robot: RobotModel) -> None:
    """At the first step (no previous reference) A = Vm + K: no M / dt term."""
    rng = np.random.default_rng(3)
    probe = _Probe(rng, robot.n)
    subtasks: list[Subtask] = [JointLimitSubtask(robot.lower, robot.upper), ManipulabilitySubtask()]
    ctrl = TaskSpaceController(robot, probe, subtasks, TorqueGains(k=40.0))
    q = 0.5 * (robot.lower + robot.upper)
    qd = rng.uniform(-1.0, 1.0, robot.n)
    ctrl.step(0.0, q, qd, np.zeros(3), np.zeros(3), 1e-3)
    tmap = probe.maps[0]
    assert tmap is not None and tmap.hold_gain == 1.0
    expected = robot.coriolis_matrix(q, qd) + 40.0 * np.eye(robot.n)
    np.testing.assert_allclose(tmap.a, expected, rtol=0, atol=1e-12)


def test_no_map_for_a_resolver_that_does_not_ask_or_in_kinematic_mode(robot: RobotModel) -> None:
    rng = np.random.default_rng(5)
    probe = _Probe(rng, robot.n)
    subtasks: list[Subtask] = [JointLimitSubtask(robot.lower, robot.upper)]
    ctrl = TaskSpaceController(robot, probe, subtasks, TorqueGains())
    q = 0.5 * (robot.lower + robot.upper)
    ctrl.reference(0.0, q, np.zeros(robot.n), np.zeros(3), np.zeros(3), 1e-3)  # kinematic
    assert probe.maps == [None]
    probe.needs_torque_map = False
    ctrl.step(0.0, q, np.zeros(robot.n), np.zeros(3), np.zeros(3), 1e-3)
    assert probe.maps == [None, None]


def test_the_map_holds_for_a_pose_task(robot: RobotModel) -> None:
    """With a pose task the law's J^T e is the task's rows (6 here): the map uses the same."""
    rng = np.random.default_rng(11)
    n = robot.n
    probe = _Probe(rng, n)
    subtasks: list[Subtask] = [JointLimitSubtask(robot.lower, robot.upper)]
    ctrl = TaskSpaceController(robot, probe, subtasks, TorqueGains(), task=PoseTask(kind="pose"))
    for k in range(4):
        q = robot.lower + (robot.upper - robot.lower) * rng.uniform(0.2, 0.8, n)
        qd = rng.uniform(-0.5, 0.5, n)
        quat = rng.normal(size=4)
        x_d = np.concatenate([rng.uniform(-0.5, 0.5, 3), quat / np.linalg.norm(quat)])
        xd_d = rng.uniform(-0.2, 0.2, 6)
        before = len(probe.maps)
        out = ctrl.step(k * 1e-3, q, qd, x_d, xd_d, 1e-3)
        if len(probe.maps) == before:  # a task error near pi cannot be formed: no resolve
            continue
        tmap = probe.maps[-1]
        assert tmap is not None
        np.testing.assert_allclose(tmap.a @ probe.answers[-1] + tmap.b, out.tau, rtol=0, atol=1e-9)
    assert any(m is not None for m in probe.maps)
