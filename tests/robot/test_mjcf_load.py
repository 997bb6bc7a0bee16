"""MJCF: a MuJoCo model loaded through Pinocchio against MuJoCo's own kinematics,
and the MJCF the project writes for any RobotModel (mink's model) against Pinocchio."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.robot.catalogue import load_arm
from selfmotion.robot.mjcf import load_mjcf
from selfmotion.robot.mjcf_export import model_mjcf
from selfmotion.robot.model import RobotModel
from selfmotion.robot.urdf import load_urdf

TOL = 1e-10
URDF = Path(__file__).parent / "data" / "two_branch.urdf"


def _mujoco_terms(
    model: mujoco.MjModel, q: np.ndarray, site: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """x of the site, its position Jacobian and M(q), from MuJoCo."""
    data = mujoco.MjData(model)
    n = q.size
    data.qpos[:n] = q
    mujoco.mj_forward(model, data)
    jacp = np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, data, jacp, None, model.site(site).id)
    mass = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, mass)
    return data.site(site).xpos.copy(), jacp[:, :n], mass[:n, :n]


def _compare(robot: RobotModel, model: mujoco.MjModel, site: str) -> None:
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = rng.uniform(robot.lower, robot.upper)
        x, jac, mass = _mujoco_terms(model, q, site)
        kin = robot.kinematics(q)
        np.testing.assert_allclose(kin.x, x, atol=TOL)
        np.testing.assert_allclose(kin.jacobian, jac, atol=TOL)
        np.testing.assert_allclose(robot.mass_matrix(q), mass, atol=TOL)


def test_the_wam_mjcf_through_pinocchio_equals_mujoco(tmp_path: Path) -> None:
    """--robot FILE.xml on the WAM MJCF the project writes: FK, J and M equal MuJoCo's."""
    from selfmotion.mujoco.mjcf import build_wam7_model, wam7_mjcf

    path = tmp_path / "wam.xml"
    path.write_text(wam7_mjcf())
    robot = load_arm(str(path), ee_frame="ee")
    assert robot.n == 7 and robot.joint_kinds == ("revolute",) * 7
    _compare(robot, build_wam7_model(), "ee")
    # and the WAM of DH parameters is the same arm
    wam = load_arm("wam")
    q = np.random.default_rng(1).uniform(wam.lower, wam.upper)
    np.testing.assert_allclose(robot.forward_kinematics(q), wam.forward_kinematics(q), atol=TOL)


def test_an_unlimited_hinge_is_continuous(tmp_path: Path) -> None:
    from selfmotion.mujoco.mjcf import wam7_mjcf

    xml = wam7_mjcf().replace('limited="true" range="-2.6 2.6"', 'limited="false"')
    path = tmp_path / "wam_c.xml"
    path.write_text(xml)
    robot = load_mjcf(path, "ee")
    assert robot.joint_kinds[0] == "continuous"
    assert robot.upper[0] == pytest.approx(2 * np.pi)


@pytest.mark.parametrize("arm", ["two_branch", "jaco", "tiago", "wam"])
def test_the_written_mjcf_equals_pinocchio(arm: str) -> None:
    """model_mjcf (mink's model of the arm): MuJoCo's FK, J and M equal the RobotModel's,
    prismatic and continuous joints included."""
    robot = load_urdf(URDF, "tool") if arm == "two_branch" else load_arm(arm)
    model = mujoco.MjModel.from_xml_string(model_mjcf(robot))
    assert model.nq == robot.n
    _compare(robot, model, "ee")


def test_bad_mjcf_files(tmp_path: Path) -> None:
    with pytest.raises(SelfmotionError, match="does not exist"):
        load_arm(str(tmp_path / "none.xml"))
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body>")
    with pytest.raises(SelfmotionError, match="cannot read MJCF") as info:
        load_arm(str(bad))
    assert "\n" not in str(info.value)
