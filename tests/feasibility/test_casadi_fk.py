"""casadi forward kinematics against Pinocchio on the WAM and the Panda."""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.feasibility.casadi_fk import casadi_kinematics
from selfmotion.robot.model import RobotModel
from selfmotion.robot.urdf import panda
from selfmotion.robot.wam import wam7

pytest.importorskip("casadi")


@pytest.mark.parametrize("make", [wam7, panda], ids=["wam", "panda"])
def test_fk_and_jacobian_match_pinocchio(make: type[RobotModel]) -> None:
    robot = make()
    kin = casadi_kinematics(robot)
    rng = np.random.default_rng(7)
    for _ in range(20):
        q = rng.uniform(robot.lower, robot.upper)
        ref = robot.kinematics(q)
        np.testing.assert_allclose(kin.x(q), ref.x, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(kin.jacobian(q), ref.jacobian, rtol=0.0, atol=1e-12)
