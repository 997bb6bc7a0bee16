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
from numba import njit

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray


class SingularJacobianError(SelfmotionError):
    """J W^-1 J^T is singular (or numerically so): J has lost rank."""


@dataclass(frozen=True)
class WeightedPinv:
    """J_w+ (6), shape (n, m), and N = I - J_w+ J, shape (n, n)."""

    pinv: FloatArray
    projector: FloatArray


def weighted_pinv(jacobian: FloatArray, w: FloatArray) -> WeightedPinv:
    """J_w+ = W^-1 J^T (J W^-1 J^T)^-1 (6) and N = I_n - J_w+ J (16).

    A = J W^-1 J^T is factorised by Cholesky (``cholesky_solve``); a
    pivot below 1e-12 trace(A)/m means J has lost rank.

    Args:
        jacobian: J, shape (m, n) with m <= n.
        w: the diagonal of W, shape (n,), every entry > 0.

    Raises:
        SingularJacobianError: when J W^-1 J^T is singular.
        SelfmotionError: when J is not a finite (m, n) matrix with 1 <= m <= n, or
            w not n positive finite numbers.
    """
    jac, wv = _checked(jacobian, w)
    pinv, projector, ok = weighted_pinv_compiled(jac, wv)
    if not ok:
        raise SingularJacobianError("the Jacobian is singular: J W^-1 J^T is not positive definite")
    return WeightedPinv(pinv=pinv, projector=projector)


def _checked(jacobian: object, w: object) -> tuple[FloatArray, FloatArray]:
    """J and w as contiguous float64 arrays of matching shapes, finite, w > 0; else raise."""
    try:
        jac = np.ascontiguousarray(jacobian, dtype=float)
        wv = np.ascontiguousarray(w, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise SelfmotionError(f"J and w must be arrays of numbers: {exc}") from None
    if jac.ndim != 2 or not 1 <= jac.shape[0] <= jac.shape[1]:
        raise SelfmotionError(
            f"J must be an (m, n) matrix with 1 <= m <= n, got shape {jac.shape}"
        )
    if wv.shape != (jac.shape[1],):
        raise SelfmotionError(
            f"w must have one weight per column of J ({jac.shape[1]}), got shape {wv.shape}"
        )
    if not np.isfinite(jac).all():
        raise SelfmotionError("J contains NaN or infinite entries")
    if not (wv.min() > 0.0 and np.isfinite(wv).all()):
        raise SelfmotionError(f"every weight w_i must be positive and finite, got {wv}")
    return jac, wv


# Reciprocal pivot bound below which J W^-1 J^T is treated as singular.
SINGULAR_RCOND = 1e-12


@njit(cache=True, error_model="numpy")
def cholesky_solve(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, bool]:
    """x with a x = b for symmetric positive definite a (Cholesky); ok=False if a is not.

    A pivot below SINGULAR_RCOND * trace(a)/m counts as a failure, so a
    numerically singular matrix is reported rather than solved.
    """
    m = a.shape[0]
    low = np.zeros((m, m))
    scale = 0.0
    for i in range(m):
        scale += a[i, i]
    tol = SINGULAR_RCOND * scale / m
    for j in range(m):
        s = a[j, j]
        for k in range(j):
            s -= low[j, k] * low[j, k]
        if not s > tol:
            return np.zeros_like(b), False
        low[j, j] = np.sqrt(s)
        for i in range(j + 1, m):
            t = a[i, j]
            for k in range(j):
                t -= low[i, k] * low[j, k]
            low[i, j] = t / low[j, j]
    x = b.copy()
    ncol = x.shape[1]
    for c in range(ncol):
        for i in range(m):  # forward: L z = b
            t = x[i, c]
            for k in range(i):
                t -= low[i, k] * x[k, c]
            x[i, c] = t / low[i, i]
        for i in range(m - 1, -1, -1):  # backward: L^T x = z
            t = x[i, c]
            for k in range(i + 1, m):
                t -= low[k, i] * x[k, c]
            x[i, c] = t / low[i, i]
    return x, True


@njit(cache=True, error_model="numpy")
def weighted_pinv_compiled(jac: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """J_w+ = W^-1 J^T (J W^-1 J^T)^-1 (6) and N = I - J_w+ J; ok=False if singular."""
    n = jac.shape[1]
    jw = jac / w  # J W^-1 (broadcast over rows)
    a = jw @ jac.T
    x, ok = cholesky_solve(a, jw)  # A^-1 J W^-1 = (J_w+)^T
    pinv = x.T.copy()
    proj = -(pinv @ jac)
    for i in range(n):
        proj[i, i] += 1.0
    return pinv, proj, ok
