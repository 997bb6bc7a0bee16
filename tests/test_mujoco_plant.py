"""MujocoPlant: the Plant protocol on MuJoCo, its sensing and its velocity loops."""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.control.build import build_controller
from selfmotion.control.torque import ControlOutput
from selfmotion.core.errors import SelfmotionError
from selfmotion.methods.base import StepStatus
from selfmotion.mujoco.mjcf import PlantDifferences, build_wam7_model
from selfmotion.mujoco.plant import EncoderModel, MujocoPlant
from selfmotion.mujoco.run import ExperimentConfig, capped_gains, run_on_mujoco
from selfmotion.robot.model import RobotModel
from selfmotion.robot.wam import FAULT_CURRENT_A, J2MP
from selfmotion.scenarios.paper import paper_scenario
from selfmotion.sim.loop import simulate_scenario
from selfmotion.sim.plant import RigidBodyPlant
from selfmotion.subtasks.base import SubtaskValues
from tests.conftest import random_configurations


def hold_torque(tau: np.ndarray, gain: float = 0.0) -> ControlOutput:
    """A command that holds ``tau`` (N m) with velocity gain ``gain`` and qd_ref = 0."""
    n = tau.size
    return ControlOutput(
        tau=np.asarray(tau, dtype=float),
        velocity_gain=np.full(n, gain),
        qd_ref=np.zeros(n),
        x=np.zeros(3),
        e=np.zeros(3),
        w=np.ones(n),
        e_n=np.zeros(n),
        subtasks=SubtaskValues(beta=np.zeros(0), gradient=np.zeros((0, n))),
        status=StepStatus.OK,
    )


def test_quantisation_lies_on_the_motor_encoder_lattice(
    wam: RobotModel, rng: np.random.Generator
) -> None:
    enc = EncoderModel()
    step = 2.0 * np.pi / enc.counts  # type: ignore[operator]
    t = np.asarray(J2MP)
    bound = 0.5 * step * np.abs(np.linalg.inv(t)).sum(axis=1)
    for q in random_configurations(wam, rng, 20):
        qm = enc.quantise(q)
        counts = t @ qm / step
        np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
        assert np.all(np.abs(qm - q) <= bound + 1e-15)
    np.testing.assert_array_equal(EncoderModel.ideal().quantise(q), q)


def test_velocity_filter_converges_to_a_constant_velocity() -> None:
    enc = EncoderModel(counts=None, cutoff=180.0)
    dt, v = 2e-3, np.array([0.5, -1.0])
    a = 1.0 - np.exp(-180.0 * dt)
    est = np.zeros(2)
    for k in range(1, 40):
        est = enc.velocity(est, v * k * dt, v * (k - 1) * dt, dt)
        # first-order lag: the error shrinks by (1 - a) per sample
        np.testing.assert_allclose(est, v * (1.0 - (1.0 - a) ** k), rtol=1e-9)
    np.testing.assert_allclose(est, v, rtol=1e-6)


def test_reset_puts_the_arm_at_rest_at_q0(wam: RobotModel) -> None:
    plant = MujocoPlant(build_wam7_model(), substeps=2)
    q0 = 0.5 * (wam.lower + wam.upper)
    plant.reset(q0, np.zeros(7))
    assert plant.time == 0.0
    np.testing.assert_array_equal(plant.true_q, q0)
    np.testing.assert_array_equal(plant.q, EncoderModel().quantise(q0))
    np.testing.assert_array_equal(plant.qd, np.zeros(7))


def test_gravity_compensation_holds_the_nominal_arm_still(wam: RobotModel) -> None:
    plant = MujocoPlant(
        build_wam7_model(PlantDifferences.none()), 4, EncoderModel.ideal(), "digital"
    )
    q0 = np.array([0.3, 0.8, -0.4, 1.2, 0.2, -0.5, 0.1])
    plant.reset(q0, np.zeros(7))
    for _ in range(100):  # 0.2 s of a held gravity torque
        plant.apply(hold_torque(wam.gravity(plant.q)), 2e-3)
    assert np.abs(plant.true_q - q0).max() < 1e-4
    # without the held torque the arm falls
    plant.reset(q0, np.zeros(7))
    for _ in range(100):
        plant.apply(hold_torque(np.zeros(7)), 2e-3)
    assert np.abs(plant.true_q - q0).max() > 1e-2


def test_applied_torque_is_the_held_command_in_digital_mode() -> None:
    plant = MujocoPlant(build_wam7_model(), 3, velocity_loop="digital")
    plant.reset(np.zeros(7), np.zeros(7))
    tau = np.linspace(-1.0, 1.0, 7)
    plant.apply(hold_torque(tau, gain=40.0), 2e-3)
    np.testing.assert_allclose(plant.last_applied, np.tile(tau, (3, 1)))
    np.testing.assert_allclose(plant.last_times, [2e-3 / 3, 4e-3 / 3, 2e-3])


def test_ideal_mujoco_plant_follows_the_rigid_body_plant() -> None:
    """No mismatch, ideal sensing, analogue loop: MuJoCo's implicitfast step,
    (M + h (B + kv)) qd+ = (M + h (B + kv)) qd + h (tau - bias), q+ = q + h qd+,
    is RigidBodyPlant's linearly implicit Euler step, so the closed loops agree
    to rounding."""
    scenario = paper_scenario(dt=2e-3).with_(t_final=0.3)
    runs = []
    for plant in (
        RigidBodyPlant(scenario.robot, substeps=4),
        MujocoPlant(build_wam7_model(PlantDifferences.none()), 4, EncoderModel.ideal()),
    ):
        controller = build_controller(scenario, "proposed")
        runs.append(simulate_scenario(scenario, controller, plant))
    rigid, mj = runs
    assert rigid.status == mj.status == "completed"
    assert np.abs(rigid.log.q - mj.log.q).max() < 1e-9
    assert np.abs(rigid.log.e - mj.log.e).max() < 1e-9


def test_digital_velocity_loop_is_unstable_at_the_wrist() -> None:
    """K = 40 held for 2 ms at M_77 ~ 4e-4 kg m^2 (dt K / M >> 2) diverges; the
    analogue servo does not. Neither run is stopped by a rule, to see the currents
    (three control steps, before the digital run overflows)."""
    scenario = paper_scenario(dt=2e-3).with_(t_final=0.006)
    peaks = {}
    for loop in ("analog", "digital"):
        cfg = ExperimentConfig(
            velocity_loop=loop,
            current_fault=False,
            stop_at_joint_limit=False,
        )
        run = run_on_mujoco(scenario, "conventional", config=cfg)
        peaks[loop] = np.abs(run.current[:, 6]).max()
    assert peaks["analog"] < FAULT_CURRENT_A
    assert peaks["digital"] > 10.0 * FAULT_CURRENT_A


def test_bad_plant_settings_are_rejected() -> None:
    model = build_wam7_model()
    with pytest.raises(SelfmotionError):
        MujocoPlant(model, substeps=0)
    with pytest.raises(SelfmotionError):
        MujocoPlant(model, velocity_loop="fast")  # type: ignore[arg-type]
    plant = MujocoPlant(model)
    with pytest.raises(SelfmotionError):
        plant.reset(np.zeros(6), np.zeros(7))
    plant.reset(np.zeros(7), np.zeros(7))
    with pytest.raises(SelfmotionError):
        plant.apply(hold_torque(np.zeros(7)), 0.0)


def test_capped_wrist_gain_makes_the_digital_loop_stable() -> None:
    """K_i <= M_ii / dt keeps dt K_i / M_ii <= 1: the digital loop no longer diverges."""
    scenario = paper_scenario(dt=2e-3).with_(t_final=0.1)
    gains = capped_gains(scenario, 1.0)
    mass = np.diag(scenario.robot.mass_matrix(scenario.q0))
    assert np.all(gains <= scenario.k_gain) and np.all(scenario.dt * gains / mass <= 1.0 + 1e-12)
    assert gains[6] < 1.0 < gains[0]  # only the light joints are capped
    cfg = ExperimentConfig(
        velocity_loop="digital", gain_cap=1.0, current_fault=False, stop_at_joint_limit=False
    )
    run = run_on_mujoco(scenario, "conventional", config=cfg)
    assert run.result.status == "completed"
    assert np.abs(run.current[:, 4:]).max() < FAULT_CURRENT_A
    assert np.abs(run.result.log.qd[:, 6]).max() < 5.0
