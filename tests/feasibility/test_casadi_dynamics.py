"""casadi inverse dynamics (RNEA of the packed chain) against Pinocchio's rnea."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from selfmotion.feasibility.casadi_dynamics import rnea_expression, torque_expression
from selfmotion.robot.model import RobotModel
from selfmotion.robot.urdf import panda
from selfmotion.robot.wam import wam7

ca = pytest.importorskip("casadi")


def _function(robot: RobotModel, expr: object) -> object:
    q, qd, qdd = (ca.SX.sym(s, robot.n) for s in ("q", "qd", "qdd"))
    return ca.Function("tau", [q, qd, qdd], [expr(robot, q, qd, qdd)])  # type: ignore[operator]


@pytest.mark.parametrize("make", [wam7, panda], ids=["wam", "panda"])
def test_rnea_matches_pinocchio(make: type[RobotModel]) -> None:
    robot = make()
    f = _function(robot, rnea_expression)
    data = robot.model.createData()
    rng = np.random.default_rng(11)
    for _ in range(50):
        q = rng.uniform(robot.lower, robot.upper)
        qd = rng.uniform(-3.0, 3.0, robot.n)
        qdd = rng.uniform(-20.0, 20.0, robot.n)
        ref = pin.rnea(robot.model, data, q, qd, qdd)
        got = np.asarray(f(q, qd, qdd), dtype=float).reshape(-1)  # type: ignore[operator]
        np.testing.assert_allclose(got, ref, rtol=0.0, atol=1e-9)


@pytest.mark.parametrize("make", [wam7, panda], ids=["wam", "panda"])
def test_torque_is_rnea_plus_viscous_friction_and_inverts_forward_dynamics(
    make: type[RobotModel],
) -> None:
    robot = make()
    f = _function(robot, torque_expression)
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = rng.uniform(robot.lower, robot.upper)
        qd = rng.uniform(-2.0, 2.0, robot.n)
        qdd = rng.uniform(-10.0, 10.0, robot.n)
        tau = np.asarray(f(q, qd, qdd), dtype=float).reshape(-1)  # type: ignore[operator]
        # the plant's forward dynamics (Pinocchio + the friction of (3)) gives qdd back
        np.testing.assert_allclose(robot.forward_dynamics(q, qd, tau), qdd, atol=1e-8)
