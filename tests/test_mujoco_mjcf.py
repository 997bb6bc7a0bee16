"""The generated MJCF against the Pinocchio model it is built from."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.mujoco.mjcf import (
    COULOMB_FRACTION,
    MOTOR_CONTINUOUS_TORQUE,
    PlantDifferences,
    build_wam7_model,
    default_coulomb,
)
from selfmotion.robot.model import RobotModel
from selfmotion.robot.wam import J2MP, LINK_MASS, LOWER, ROTOR_INERTIA, UPPER, VISCOUS_FRICTION
from selfmotion.robot.wam import wam7 as nominal_wam
from tests.conftest import random_configurations


def _mujoco_terms(
    model: mujoco.MjModel, q: np.ndarray, qd: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    data = mujoco.MjData(model)
    data.qpos[:] = q
    data.qvel[:] = qd
    mujoco.mj_forward(model, data)
    mass = np.zeros((model.nv, model.nv))
    try:
        mujoco.mj_fullM(model, data, mass)  # MuJoCo 4: (m, d, dst)
    except TypeError:
        mujoco.mj_fullM(model, mass, data.qM)  # MuJoCo 3: (m, dst, M)
    return mass, np.array(data.qfrc_bias), np.array(data.site("ee").xpos)


def test_mass_bias_and_ee_agree_with_pinocchio(wam: RobotModel, rng: np.random.Generator) -> None:
    model = build_wam7_model(PlantDifferences.none())
    for q in random_configurations(wam, rng, 20):
        qd = rng.normal(scale=1.5, size=wam.n)
        mass, bias, ee = _mujoco_terms(model, q, qd)
        # M includes the rotor inertia (armature) in both; MuJoCo's joint damping
        # is a passive force, not part of qfrc_bias, so bias = Vm qd + G.
        np.testing.assert_allclose(mass, wam.mass_matrix(q), rtol=0, atol=1e-10)
        np.testing.assert_allclose(bias, wam.bias(q, qd), rtol=0, atol=1e-9)
        np.testing.assert_allclose(ee, wam.forward_kinematics(q), rtol=0, atol=1e-12)


def test_ee_orientation_is_dh_frame_n(wam: RobotModel, rng: np.random.Generator) -> None:
    model = build_wam7_model(PlantDifferences.none())
    data = mujoco.MjData(model)
    for q in random_configurations(wam, rng, 5):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        pin.framesForwardKinematics(wam.model, wam.data, q)
        rot = wam.data.oMf[wam.ee_id].rotation
        np.testing.assert_allclose(data.site("ee").xmat.reshape(3, 3), rot, atol=1e-12)


def test_joint_data_come_from_the_wam_tables() -> None:
    diff = PlantDifferences()
    model = build_wam7_model(diff)
    np.testing.assert_allclose(model.jnt_range[:, 0], LOWER)
    np.testing.assert_allclose(model.jnt_range[:, 1], UPPER)
    assert model.jnt_limited.all()
    np.testing.assert_allclose(model.dof_armature, ROTOR_INERTIA)
    np.testing.assert_allclose(model.dof_damping, VISCOUS_FRICTION)
    np.testing.assert_allclose(model.dof_frictionloss, diff.coulomb)
    assert model.ngeom > 0
    assert not np.any(model.geom_contype) and not np.any(model.geom_conaffinity)


def test_default_coulomb_is_a_fraction_of_reflected_continuous_torque() -> None:
    expected = COULOMB_FRACTION * np.abs(np.asarray(J2MP)).T @ np.asarray(MOTOR_CONTINUOUS_TORQUE)
    np.testing.assert_allclose(default_coulomb(), expected)
    np.testing.assert_allclose(default_coulomb(0.0), np.zeros(7))
    with pytest.raises(SelfmotionError):
        default_coulomb(-0.1)


def _nominal_with_payload(mass: float, com_flange: tuple[float, float, float]) -> RobotModel:
    robot = nominal_wam()
    model = robot.model.copy()
    ee = model.frames[model.getFrameId("ee")]
    point = pin.Inertia(mass, ee.placement.act(np.asarray(com_flange)), np.zeros((3, 3)))
    model.appendBodyToJoint(ee.parentJoint, point, pin.SE3.Identity())
    return RobotModel(model)


def test_payload_matches_a_point_mass_on_the_flange(rng: np.random.Generator) -> None:
    com = (0.01, -0.02, 0.05)
    model = build_wam7_model(
        PlantDifferences(coulomb=(0.0,) * 7, payload_mass=0.4, payload_com=com)
    )
    reference = _nominal_with_payload(0.4, com)
    nominal = nominal_wam()
    for q in random_configurations(nominal, rng, 10):
        qd = rng.normal(size=7)
        mass, bias, _ = _mujoco_terms(model, q, qd)
        # the payload's own inertia (1e-7 kg m^2 per axis in the MJCF) is the only difference
        np.testing.assert_allclose(mass, reference.mass_matrix(q), atol=1e-6)
        np.testing.assert_allclose(bias, reference.bias(q, qd), atol=1e-5)
        assert np.abs(mass - nominal.mass_matrix(q)).max() > 1e-3


def test_link_mass_scale_scales_the_masses() -> None:
    scale = (1.0, 1.0, 1.1, 1.0, 0.9, 1.0, 1.0)
    model = build_wam7_model(
        PlantDifferences(coulomb=(0.0,) * 7, payload_mass=0.0, link_mass_scale=scale)
    )
    np.testing.assert_allclose(model.body_mass[1:], np.asarray(LINK_MASS) * scale)


@pytest.mark.parametrize(
    "diff",
    [
        PlantDifferences(payload_mass=-1.0),
        PlantDifferences(coulomb=(1.0,) * 6),
        PlantDifferences(link_mass_scale=(1.0,) * 6 + (0.0,)),
        PlantDifferences(coulomb=(float("nan"),) * 7),
    ],
)
def test_bad_differences_are_rejected(diff: PlantDifferences) -> None:
    with pytest.raises(SelfmotionError):
        build_wam7_model(diff)
