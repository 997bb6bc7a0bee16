"""The pose oracle's orientation error, a smooth form of the SO(3) logarithm's angle.

Success on a pose task (selfmotion.bench.metrics) asks for the final orientation
error theta = |log3(R_d R^T)| (rad, the angle of the rotation from the current
orientation R to the desired R_d, theta in [0, pi]) under the angle tolerance
theta_tol. The transcription needs that error as a smooth function of q, and the
angle itself is not smooth where the oracle wants to drive it, at 0 (|r| is a cone
there) nor near pi (the axis of log3 flips). It uses the chordal distance instead,

    psi(R, R_d) = |R - R_d|_F^2 / 2 = tr(I - R_d^T R) = 2 (1 - cos theta)
                = 4 sin^2(theta / 2)                          (rad^2, Frobenius norm),

a polynomial in the entries of R (smooth everywhere), with psi = theta^2 (1 +
O(theta^2)) at small angles, so it weighs like the squared log3. Its zero set is
exactly theta = 0, and since 4 sin^2(theta / 2) increases strictly on [0, pi],

    psi < 4 sin^2(theta_tol / 2)   <=>   theta < theta_tol      (theta_tol <= pi),

so a threshold on psi is the success criterion itself, not an approximation. The
oracle does not rely on that either: its verdict is the independent check's
(selfmotion.feasibility.trajectory_check), which computes theta = |log3(R_d R^T)|
with the same function success's log uses (selfmotion.tasks.so3.log3).

:func:`rotation_angle` recovers theta = 2 asin(|R - R_d|_F / (2 sqrt 2)) from the
same chordal form (accurate to ~1e-16 rad absolute at every angle, where the trace
form acos((tr - 1) / 2) loses half the digits near 0); it equals Pinocchio's
|log3(R_d R^T)| to 1e-9 (tests/feasibility/test_pose_oracle.py).

The weight of orientation against position in the cost: the error is normalised
by the tolerances, |e_p|^2 + L^2 psi with L = tol / theta_tol (m/rad; 0.01 m per
1 deg: 0.573 m/rad), so that an error at one tolerance counts as much as one at the
other (:func:`orientation_length`).
"""

from __future__ import annotations

import math
from typing import Any

from selfmotion.core.errors import SelfmotionError
from selfmotion.feasibility._casadi import require_casadi

__all__ = ["chordal_error", "chordal_threshold", "orientation_length", "rotation_angle"]


def chordal_error(rot: Any, rot_d: Any) -> Any:
    """psi = |R - R_d|_F^2 / 2 = 4 sin^2(theta / 2) (rad^2, module docstring), casadi."""
    ca = require_casadi()
    return 0.5 * ca.sumsqr(rot - rot_d)


def rotation_angle(rot: Any, rot_d: Any) -> Any:
    """theta = |log3(R_d R^T)| = 2 asin(|R - R_d|_F / (2 sqrt 2)) (rad, in [0, pi]), casadi."""
    ca = require_casadi()
    chord = ca.norm_fro(rot - rot_d) / (2.0 * math.sqrt(2.0))
    return 2.0 * ca.asin(ca.fmin(chord, 1.0))


def chordal_threshold(angle_tolerance_deg: float) -> float:
    """4 sin^2(theta_tol / 2): psi below it <=> theta below theta_tol (deg in, rad^2 out)."""
    if not 0.0 < angle_tolerance_deg <= 180.0:
        raise SelfmotionError(
            f"the orientation tolerance must be in (0, 180] deg, got {angle_tolerance_deg!r}"
        )
    return 4.0 * math.sin(0.5 * math.radians(angle_tolerance_deg)) ** 2


def orientation_length(tolerance: float, angle_tolerance_deg: float) -> float:
    """L = tol / theta_tol (m/rad): the length an orientation error is weighed at."""
    chordal_threshold(angle_tolerance_deg)  # validates the angle
    return float(tolerance) / math.radians(angle_tolerance_deg)
