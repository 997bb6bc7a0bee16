"""The oracle's independent check of an optimised trajectory (docs/feasibility.md).

The controls u_k alone are integrated again in numpy from (q0, qd0), exactly,

    q_{k+1} = q_k + h qd_k + h^2 u_k / 2,    qd_{k+1} = qd_k + h u_k

(:func:`integrate`), sampled every ``scenario.dt``, and the samples judged with
Pinocchio's FK (:func:`check_trajectory`): every position within ``check_tol`` of
the margin box, |qd| <= v, |qdd| <= a, and a final error below the tolerance.

Under the ``limits`` criterion the check is the success criterion's, with no
slack: every sample inside [lower, upper] (no margin, no ``check_tol``),
|qd_i| <= v_i, and |tau_i| <= tau_i^max for the torque of model (3) that the
plant needs to follow the trajectory, tau = rnea(q, qd, qdd) + F(qd) (Pinocchio's
``rnea``, an implementation independent of the transcription's casadi one, plus
the viscous and Coulomb friction of selfmotion.robot.friction).

On a pose task (``scenario.task.has_orientation``) the check also asks success's
orientation criterion: the final |log3(R_d R^T)| (deg, :func:`orientation_errors`,
the function success's log uses) below ``settings.orientation_tolerance``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from selfmotion.core.validation import FloatArray
from selfmotion.feasibility.oracle_settings import OracleSettings
from selfmotion.robot.model import RobotModel
from selfmotion.tasks.so3 import log3, quaternion_to_matrix

if TYPE_CHECKING:
    from selfmotion.scenarios.paper import Scenario

__all__ = [
    "TrajectoryCheck",
    "check_trajectory",
    "integrate",
    "orientation_errors",
    "peak_torque_ratio",
]


@dataclass(frozen=True)
class TrajectoryCheck:
    """The independent numpy/Pinocchio check of an optimised trajectory.

    final_error, rms_error (m, Pinocchio FK at every sample); min_margin (rad,
    smallest distance to a joint limit); peak_velocity_ratio, peak_acceleration_ratio
    (max_i |qd_i| / v_i, |qdd_i| / a_i); peak_torque_ratio (max_i |tau_i| / tau_i^max
    over the joints with a finite effort limit, NaN if none or legacy); ok: every bound
    held and final_error < tol; on a pose task final_orientation_error and
    rms_orientation_error (deg, |log3(R_d R^T)| at every sample, NaN on a position task)
    and ok also needs final_orientation_error < the orientation tolerance.
    """

    final_error: float
    rms_error: float
    min_margin: float
    peak_velocity_ratio: float
    peak_acceleration_ratio: float
    ok: bool
    peak_torque_ratio: float = float("nan")
    final_orientation_error: float = float("nan")
    rms_orientation_error: float = float("nan")


def peak_torque_ratio(
    robot: RobotModel, q: FloatArray, qd: FloatArray, qdd: FloatArray, tau_max: FloatArray
) -> float:
    """max over samples (rows) and joints with a finite tau_max of |tau_i| / tau_i^max,
    tau = rnea(q, qd, qdd) + F(qd) (N m; NaN when no joint has a finite limit)."""
    finite = np.isfinite(tau_max)
    if not finite.any():
        return float("nan")
    data = robot.model.createData()
    peak = 0.0
    for qi, vi, ai in zip(q, qd, qdd, strict=True):
        tau = pin.rnea(robot.model, data, qi, vi, ai) + robot.friction(vi)
        peak = max(peak, float(np.max(np.abs(tau[finite]) / tau_max[finite])))
    return peak


def integrate(
    q0: FloatArray, qd0: FloatArray, u: FloatArray, h: float, t: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(q, qd, qdd) at times t (rows) of the double integrator driven by the
    piecewise-constant u (n, N) on knots h apart, integrated exactly from (q0, qd0)."""
    n, big_n = u.shape
    qk = np.empty((n, big_n + 1))
    vk = np.empty((n, big_n + 1))
    qk[:, 0], vk[:, 0] = q0, qd0
    for k in range(big_n):
        qk[:, k + 1] = qk[:, k] + h * vk[:, k] + 0.5 * h**2 * u[:, k]
        vk[:, k + 1] = vk[:, k] + h * u[:, k]
    idx = np.minimum((t / h).astype(int), big_n - 1)
    tau = t - idx * h
    acc = u[:, idx]
    q = qk[:, idx] + tau * vk[:, idx] + 0.5 * tau**2 * acc
    qd = vk[:, idx] + tau * acc
    return q.T, qd.T, acc.T


def check_trajectory(
    scenario: Scenario,
    u: FloatArray,
    h: float,
    v_max: FloatArray,
    a_max: FloatArray,
    settings: OracleSettings,
    tau_max: FloatArray | None = None,
) -> TrajectoryCheck:
    """Re-check controls u independently: integrate, sample every scenario.dt, Pinocchio FK
    (and, under the ``limits`` criterion, Pinocchio's inverse dynamics against tau_max)."""
    robot = scenario.robot
    t_final = scenario.t_final
    steps = round(t_final / scenario.dt)
    t = np.linspace(0.0, t_final, steps + 1)
    q, qd, qdd = integrate(scenario.q0, scenario.qd0, u, h, t)
    pose = scenario.task.has_orientation
    if pose:
        rot_err = orientation_errors(scenario, q, t)
        x_d = np.array([scenario.trajectory(float(ti))[0][:3] for ti in t])
        oriented = bool(rot_err[-1] < settings.orientation_tolerance)
        rot_fields = {
            "final_orientation_error": float(rot_err[-1]),
            "rms_orientation_error": float(np.sqrt(np.mean(rot_err**2))),
        }
    else:
        x_d = np.array([scenario.trajectory(float(ti))[0] for ti in t])
        oriented, rot_fields = True, {}
    x = np.array([robot.forward_kinematics(qi) for qi in q])
    err = np.linalg.norm(x - x_d, axis=1)
    margin = np.minimum(q - robot.lower, robot.upper - q)
    min_margin = float(np.min(margin))
    v_ratio = float(np.max(np.abs(qd) / v_max))
    a_ratio = float(np.max(np.abs(qdd) / a_max))
    if not settings.legacy:
        limits = np.full(robot.n, np.inf) if tau_max is None else np.asarray(tau_max, dtype=float)
        t_ratio = peak_torque_ratio(robot, q, qd, qdd, limits)
        return TrajectoryCheck(
            final_error=float(err[-1]),
            rms_error=float(np.sqrt(np.mean(err**2))),
            min_margin=min_margin,
            peak_velocity_ratio=v_ratio,
            peak_acceleration_ratio=a_ratio,
            ok=bool(
                min_margin >= settings.box_margin
                and v_ratio <= 1.0
                and a_ratio <= 1.0
                and not t_ratio > 1.0
                and err[-1] < settings.tolerance
                and oriented
            ),
            peak_torque_ratio=t_ratio,
            **rot_fields,
        )
    slack = 1e-9
    ok = bool(
        min_margin >= settings.box_margin - settings.check_tol
        and v_ratio <= 1.0 + slack
        and a_ratio <= 1.0 + slack
        and err[-1] < settings.tolerance
        and oriented
    )
    return TrajectoryCheck(
        final_error=float(err[-1]),
        rms_error=float(np.sqrt(np.mean(err**2))),
        min_margin=min_margin,
        peak_velocity_ratio=v_ratio,
        peak_acceleration_ratio=a_ratio,
        ok=ok,
        **rot_fields,
    )


def orientation_errors(scenario: Scenario, q: FloatArray, t: FloatArray) -> FloatArray:
    """|log3(R_d(t) R(q)^T)| (deg) at each sample (rows of q at the times t): success's
    orientation error (selfmotion.bench.metrics: the norm of the logged e_rot, the same
    log3), from Pinocchio's FK and the scenario's desired quaternion (w, x, y, z)."""
    robot = scenario.robot
    out = np.empty(len(t))
    for k, (qi, ti) in enumerate(zip(q, t, strict=True)):
        rot = robot.kinematics(qi).rotation
        assert rot is not None
        rot_d = quaternion_to_matrix(np.asarray(scenario.trajectory(float(ti))[0])[3:7])
        out[k] = np.degrees(np.linalg.norm(log3(rot_d @ rot.T)))
    return out
