"""Weighted pseudo-inverse (6) and null-space projector of (16).

J_w+ = W^-1 J^T (J W^-1 J^T)^-1 solves min 1/2 qd^T W qd s.t. xd = J qd (7).
It is computed by a linear solve with A = J W^-1 J^T, never by inverting A.

Identities that hold for any W = diag(w) > 0 (tests check them):
J J_w+ = I (8), J J_w+ J = J and J_w+ J J_w+ = J_w+ (9), N^2 = N (11),
J N = 0 (12), N J_w+ = 0 (14), and W N symmetric. The paper's (10) and (13)
(symmetry of J_w+ J and of N) hold only for W = I.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from selfmotion.errors import SelfmotionError
from selfmotion.linalg import NotPositiveDefiniteError, spd_solve
from selfmotion.validation import FloatArray

# Reciprocal condition of A = J W^-1 J^T below which J is treated as singular.
SINGULAR_RCOND = 1e-12


class SingularJacobianError(SelfmotionError):
    """J W^-1 J^T is singular (or numerically so): J has lost rank."""


@dataclass(frozen=True)
class WeightedPinv:
    """J_w+ (6), shape (n, m), and N = I - J_w+ J, shape (n, n)."""

    pinv: FloatArray
    projector: FloatArray


def weighted_pinv(jacobian: FloatArray, w: FloatArray) -> WeightedPinv:
    """J_w+ = W^-1 J^T (J W^-1 J^T)^-1 (6) and N = I_n - J_w+ J (16).

    Args:
        jacobian: J, shape (m, n) with m <= n.
        w: the diagonal of W, shape (n,), every entry > 0.

    Raises:
        SingularJacobianError: when J W^-1 J^T is singular.
    """
    if not (w.min() > 0.0 and np.isfinite(w).all()):
        raise SelfmotionError(f"every weight w_i must be positive and finite, got {w}")
    jw = jacobian / w  # J W^-1
    a = jw @ jacobian.T
    scale = float(a.trace())
    if not np.isfinite(scale) or det_small(a) <= SINGULAR_RCOND * scale ** a.shape[0]:
        raise SingularJacobianError(
            "the Jacobian is singular: det(J W^-1 J^T) is zero to working precision"
        )
    # A is symmetric, so (A^-1 J W^-1)^T = W^-1 J^T A^-1 = J_w+.
    try:
        pinv: FloatArray = spd_solve(a, jw).T
    except NotPositiveDefiniteError:
        raise SingularJacobianError(
            "the Jacobian is singular: J W^-1 J^T is not positive definite"
        ) from None
    projector = -(pinv @ jacobian)
    projector.flat[:: jacobian.shape[1] + 1] += 1.0
    return WeightedPinv(pinv=pinv, projector=projector)


def det_small(a: FloatArray) -> float:
    """det(a) by the rule of Sarrus for 3x3 (the common case), else LAPACK."""
    if a.shape == (3, 3):
        (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = a.tolist()
        return (
            a00 * (a11 * a22 - a12 * a21)
            - a01 * (a10 * a22 - a12 * a20)
            + a02 * (a10 * a21 - a11 * a20)
        )
    return float(np.linalg.det(a))
