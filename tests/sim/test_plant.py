"""The rigid-body plant against an independent integrator and energy bookkeeping."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from selfmotion.control.torque import ControlOutput
from selfmotion.methods.base import StepStatus
from selfmotion.robot.wam import wam7
from selfmotion.sim import RigidBodyPlant
from selfmotion.subtasks.base import SubtaskValues


def command(tau: np.ndarray, gain: np.ndarray, qd_ref: np.ndarray) -> ControlOutput:
    n = tau.size
    return ControlOutput(
        tau=tau,
        velocity_gain=gain,
        qd_ref=qd_ref,
        x=np.zeros(3),
        e=np.zeros(3),
        w=np.ones(n),
        e_n=np.zeros(n),
        subtasks=SubtaskValues(np.zeros(1), np.zeros((1, n))),
        status=StepStatus.OK,
    )


def energy(robot, q: np.ndarray, qd: np.ndarray) -> float:
    kinetic = 0.5 * qd @ robot.mass_matrix(q) @ qd
    potential = pin.computePotentialEnergy(robot.model, robot.data, q)
    return float(kinetic + potential)


def test_free_motion_matches_an_adaptive_ode_solver() -> None:
    """No feedback, constant torque: the plant against scipy's RK45 on (3)."""
    robot = wam7()
    q0 = np.array([0.3, 0.8, -0.4, 1.2, 0.2, -0.5, 0.1])
    tau = np.array([1.0, 5.0, 0.5, 0.5, 0.02, 0.02, 0.0])

    def rhs(_t: float, s: np.ndarray) -> np.ndarray:
        q, qd = s[:7], s[7:]
        return np.concatenate([qd, robot.forward_dynamics(q, qd, tau)])

    ref = solve_ivp(rhs, (0.0, 0.2), np.concatenate([q0, np.zeros(7)]), rtol=1e-10, atol=1e-12)
    q_ref = ref.y[:7, -1]
    errors = []
    for dt in (1e-4, 5e-5):
        plant = RigidBodyPlant(robot)
        plant.reset(q0, np.zeros(7))
        for _ in range(round(0.2 / dt)):
            plant.apply(command(tau, np.zeros(7), np.zeros(7)), dt)
        errors.append(np.abs(plant.q - q_ref).max())
    assert errors[0] < 2e-3
    assert errors[1] < 0.6 * errors[0]  # first-order convergence to the ODE solution


def test_energy_balance_without_friction() -> None:
    """With no friction and no feedback the arm swings under gravity; energy drifts
    only by the integrator's (first-order) error."""
    robot = wam7(friction=False)
    q0 = np.array([0.0, 1.0, 0.0, 0.5, 0.0, 0.3, 0.0])
    plant = RigidBodyPlant(robot)
    plant.reset(q0, np.zeros(7))
    e0 = energy(robot, q0, np.zeros(7))
    for _ in range(500):
        plant.apply(command(np.zeros(7), np.zeros(7), np.zeros(7)), 1e-4)
    e1 = energy(robot, plant.q, plant.qd)
    assert np.abs(plant.qd).max() > 0.5  # it did move
    assert abs(e1 - e0) < 0.01 * (0.5 * plant.qd @ robot.mass_matrix(plant.q) @ plant.qd)


def test_implicit_feedback_is_the_law_at_the_end_of_the_step() -> None:
    """applied tau = tau - K (qd+ - qd): stable even where explicit Euler is not."""
    robot = wam7()
    q = np.array([0.3, 0.8, -0.4, 1.2, 0.2, -0.5, 0.1])
    plant = RigidBodyPlant(robot)
    plant.reset(q, np.zeros(7))
    k = np.full(7, 40.0)
    qd_ref = np.full(7, 0.5)
    g = robot.gravity(q)
    tau = g + k * qd_ref  # tau of (41) with r = qd_ref - 0 and gravity compensation
    plant.apply(command(tau, k, qd_ref), 1e-3)
    np.testing.assert_allclose(plant.applied_tau, tau - k * plant.qd, atol=1e-12)
    # dt K / M_77 = 100 >> 2, yet the wrist settles on the reference in one step.
    assert abs(plant.qd[6] - 0.5) < 0.05
    for _ in range(200):
        tau = robot.gravity(plant.q) + k * (qd_ref - plant.qd)
        plant.apply(command(tau, k, qd_ref), 1e-3)
    # A velocity loop with gravity compensation holds qd near qd_ref (up to the
    # uncompensated inertial coupling), with no sign of the explicit instability.
    assert np.all(np.isfinite(plant.qd))
    assert np.abs(plant.qd - qd_ref).max() < 0.1
