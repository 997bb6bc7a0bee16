"""What the oracle tracks on a pose task (docs/feasibility.md, "Pose tasks"): the knot
targets of the transcription and the damped-least-squares first guess.

A pose scenario's trajectory gives x_d = (p, quaternion (w, x, y, z)) (7,) and
xd_d = (v, w) (6,) (selfmotion.scenarios.orientation). The transcription of a pose
task (selfmotion.feasibility.transcription, ``orientation_length`` L) takes 12 rows
per knot: p_d (m), then R_d column by column (:func:`knot_targets`). The first
guess is the kinematic DLS run of the position oracle on all six rows, the
orientation rows scaled by L (m/rad) so both weigh as in the cost:

    qd = J6'^T (J6' J6'^T + lambda^2 I)^-1 v',
    J6' = [J_p ; L J_w],   v' = [v_d + alpha (p_d - p) ; L (w_d + alpha log3(R_d R^T))]

(J_w the LOCAL_WORLD_ALIGNED angular rows, selfmotion.tasks.pose), clipped to the
velocity bounds and the box (:func:`pose_dls_guess`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from selfmotion.core.validation import FloatArray
from selfmotion.tasks.so3 import log3, quaternion_to_matrix

if TYPE_CHECKING:
    from selfmotion.feasibility.oracle_settings import OracleSettings
    from selfmotion.scenarios.paper import Scenario

__all__ = ["knot_targets", "pose_at", "pose_dls_guess"]


def pose_at(scenario: Scenario, t: float) -> tuple[FloatArray, FloatArray]:
    """(p_d (3,) m, R_d (3, 3)) of a pose scenario at time t."""
    x = np.asarray(scenario.trajectory(float(t))[0], dtype=float)
    return x[:3].copy(), quaternion_to_matrix(x[3:7], "x_d's quaternion")


def knot_targets(scenario: Scenario, t_knots: FloatArray) -> FloatArray:
    """The transcription's targets at the knots: (3, N+1) positions for a position task
    (exactly the position oracle's), (12, N+1) p_d and R_d (column-major) for a pose task."""
    if not scenario.task.has_orientation:
        return np.array([scenario.trajectory(float(t))[0] for t in t_knots]).T
    cols = []
    for t in t_knots:
        p, rot = pose_at(scenario, float(t))
        cols.append(np.concatenate([p, rot.ravel(order="F")]))
    return np.array(cols).T


def pose_dls_guess(
    scenario: Scenario,
    t: FloatArray,
    box: tuple[FloatArray, FloatArray],
    v_max: FloatArray,
    settings: OracleSettings,
    length: float,
    substeps: int = 4,
) -> FloatArray:
    """q at the times ``t`` of the six-row kinematic DLS run of the module docstring."""
    robot = scenario.robot
    lam2 = settings.dls_damping**2
    q = np.clip(scenario.q0.copy(), *box)
    out = np.empty((robot.n, t.size))
    out[:, 0] = scenario.q0
    for k in range(1, t.size):
        dt = (t[k] - t[k - 1]) / substeps
        for j in range(substeps):
            tj = float(t[k - 1] + j * dt)
            p_d, rot_d = pose_at(scenario, tj)
            xd_d = np.asarray(scenario.trajectory(tj)[1], dtype=float)
            kin = robot.kinematics(q)
            assert kin.rotation is not None and kin.angular is not None
            jac = np.vstack([kin.jacobian, length * kin.angular])
            e_o = log3(rot_d @ kin.rotation.T)
            v = np.concatenate([
                xd_d[:3] + settings.dls_gain * (p_d - kin.x),
                length * (xd_d[3:6] + settings.dls_gain * e_o),
            ])  # fmt: skip
            qd = jac.T @ np.linalg.solve(jac @ jac.T + lam2 * np.eye(6), v)
            q = np.clip(q + dt * np.clip(qd, -v_max, v_max), *box)
        out[:, k] = q
    return out
