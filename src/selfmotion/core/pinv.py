"""Weighted pseudo-inverse (6) and null-space projector of (16).

J_w+ = W^-1 J^T (J W^-1 J^T)^-1 solves min 1/2 qd^T W qd s.t. xd = J qd (7).
It is computed by a linear solve with A = J W^-1 J^T, never by inverting A.

Identities that hold for any W = diag(w) > 0 (tests check them):
J J_w+ = I (8), J J_w+ J = J and J_w+ J J_w+ = J_w+ (9), N^2 = N (11),
J N = 0 (12), N J_w+ = 0 (14), and W N symmetric. The paper's (10) and (13)
(symmetry of J_w+ J and of N) hold only for W = I.

The one home of (6): :func:`weighted_pinv` (the public form: checked input, a
WeightedPinv or SingularJacobianError) over :func:`weighted_pinv_compiled`,
and the step kernels' allocation-free forms, outputs into arguments and
scratch from a ``ws`` vector, each tested against the reference:

* loops: :func:`weighted_pinv_at` (J_w+ and N), :func:`weighted_pinv_only_at`
  (J_w+ only; the 3-row position task takes the scalar form
  ``_weighted_pinv3_at``), :func:`null_apply_at` (N x and N^T x without
  forming N) and the array form :func:`weighted_pinv_into`;
* :func:`weighted_pinv_blas`: the same Cholesky test and solve with its two
  products by BLAS, bitwise :func:`weighted_pinv_compiled` (tests/baselines).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from selfmotion.core.cholesky import (
    SINGULAR_RCOND,
    _cholesky3,
    _solve3,
    cholesky_factor,
    cholesky_factor_at,
    cholesky_solve_factored,
    cholesky_solve_factored_at,
)
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.jit import njit
from selfmotion.core.validation import FloatArray

__all__ = [
    "SingularJacobianError",
    "WeightedPinv",
    "cholesky_solve",
    "null_apply_at",
    "weighted_pinv",
    "weighted_pinv_at",
    "weighted_pinv_blas",
    "weighted_pinv_compiled",
    "weighted_pinv_into",
    "weighted_pinv_only_at",
]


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


@njit(cache=True, inline="always", error_model="numpy")
def weighted_pinv_at(
    jac: np.ndarray,
    w: np.ndarray,
    pinv: np.ndarray,
    po: int,
    proj: np.ndarray,
    no: int,
    ws: np.ndarray,
    so: int,
) -> bool:
    """J_w+ = W^-1 J^T (J W^-1 J^T)^-1 (6) into pinv[po:] (n, m), N = I - J_w+ J into proj[no:]
    (n, n), both row-major.

    False (outputs undefined) if J W^-1 J^T is not positive definite.
    Uses 2 m^2 + m n entries of ws from so.
    """
    m, n = jac.shape
    if not weighted_pinv_only_at(jac, w, pinv, po, ws, so):
        return False
    for r in range(n):
        for c in range(n):
            s = 0.0
            for i in range(m):
                s += pinv[po + r * m + i] * jac[i, c]
            proj[no + r * n + c] = -s
        proj[no + r * n + r] += 1.0
    return True


@njit(cache=True, inline="always", error_model="numpy")
def weighted_pinv_only_at(
    jac: np.ndarray, w: np.ndarray, pinv: np.ndarray, po: int, ws: np.ndarray, so: int
) -> bool:
    """J_w+ of (6) into pinv[po:] (n, m), row-major, without N (apply N with :func:`null_apply_at`).

    False (output undefined) if J W^-1 J^T is not positive definite.
    Uses 2 m^2 + m n entries of ws from so.
    """
    m, n = jac.shape
    if m == 3:
        return _weighted_pinv3_at(jac, w, pinv, po, ws, so)
    a = so
    low = so + m * m
    x = so + 2 * m * m
    for i in range(m):
        for j in range(n):
            ws[x + i * n + j] = jac[i, j] / w[j]  # J W^-1
    for i in range(m):
        for k in range(m):
            s = 0.0
            for j in range(n):
                s += ws[x + i * n + j] * jac[k, j]
            ws[a + i * m + k] = s
    if not cholesky_factor_at(ws, a, ws, low, m):
        return False
    cholesky_solve_factored_at(ws, low, m, ws, x, n)  # A^-1 J W^-1 = (J_w+)^T
    for j in range(n):
        for i in range(m):
            pinv[po + j * m + i] = ws[x + i * n + j]
    return True


@njit(cache=True, inline="always", error_model="numpy")
def _weighted_pinv3_at(
    jac: np.ndarray, w: np.ndarray, pinv: np.ndarray, po: int, ws: np.ndarray, so: int
) -> bool:
    """:func:`weighted_pinv_only_at` for a 3-row J (the position task), bit for bit.

    The same operations in the same order as the general form (J W^-1, the
    lower triangle of A = J W^-1 J^T, cholesky_factor_at,
    cholesky_solve_factored_at column by column), but with A, its factor and
    each column's solve held in scalars: the general form's loops of trip
    count 0..2 keep every entry in ws, and each store there may alias J and
    the factor (the same buffer in the real-time step), so every operand was
    reloaded and the columns' division chains could not overlap (one in-numba
    timing, WAM, n = 7: 410 ns a call before, 230 ns with this form). Only
    the lower triangle of A is formed, the part the factorisation reads.
    J W^-1 (3, n) goes to ws[so:].
    """
    n = jac.shape[1]
    x = so
    a00 = 0.0
    a10 = 0.0
    a11 = 0.0
    a20 = 0.0
    a21 = 0.0
    a22 = 0.0
    for j in range(n):
        wj = w[j]
        j0 = jac[0, j]
        j1 = jac[1, j]
        j2 = jac[2, j]
        x0 = j0 / wj  # J W^-1
        x1 = j1 / wj
        x2 = j2 / wj
        ws[x + j] = x0
        ws[x + n + j] = x1
        ws[x + 2 * n + j] = x2
        a00 += x0 * j0
        a10 += x1 * j0
        a11 += x1 * j1
        a20 += x2 * j0
        a21 += x2 * j1
        a22 += x2 * j2
    # cholesky_factor_at with m = 3, written out
    ok, l00, l10, l11, l20, l21, l22 = _cholesky3(a00, a10, a11, a20, a21, a22)
    if not ok:
        return False
    # cholesky_solve_factored_at per column of J W^-1: (J_w+)^T = A^-1 J W^-1
    for j in range(n):
        y0, y1, y2 = _solve3(
            l00, l10, l11, l20, l21, l22, ws[x + j], ws[x + n + j], ws[x + 2 * n + j]
        )
        pinv[po + j * 3] = y0
        pinv[po + j * 3 + 1] = y1
        pinv[po + j * 3 + 2] = y2
    return True


@njit(cache=True, inline="always", error_model="numpy")
def null_apply_at(
    jac: np.ndarray, pinv: np.ndarray, po: int, x: np.ndarray, xo: int, out: np.ndarray, oo: int,
    transpose: bool,
) -> None:  # fmt: skip
    """out = N x = x - J_w+ (J x), or N^T x = x - J^T (J_w+^T x) if transpose, with N = I -
    J_w+ J (6) never formed: 4 m n products instead of the n^2 (m + 1) of forming N and
    applying it. For the position task, m = 3: J (3, n), J_w+ (n, 3) row-major at
    pinv[po:]; out may be x (same offset). Other m <= 6 (a pose task): _null_apply6_at."""
    n = jac.shape[1]
    if jac.shape[0] != 3:
        _null_apply6_at(jac, pinv, po, x, xo, out, oo, transpose)
        return
    u0 = 0.0
    u1 = 0.0
    u2 = 0.0
    if transpose:
        for j in range(n):
            xj = x[xo + j]
            u0 += pinv[po + j * 3] * xj
            u1 += pinv[po + j * 3 + 1] * xj
            u2 += pinv[po + j * 3 + 2] * xj
        for j in range(n):
            out[oo + j] = x[xo + j] - (jac[0, j] * u0 + jac[1, j] * u1 + jac[2, j] * u2)
    else:
        for j in range(n):
            xj = x[xo + j]
            u0 += jac[0, j] * xj
            u1 += jac[1, j] * xj
            u2 += jac[2, j] * xj
        for j in range(n):
            out[oo + j] = x[xo + j] - (
                pinv[po + j * 3] * u0 + pinv[po + j * 3 + 1] * u1 + pinv[po + j * 3 + 2] * u2
            )


@njit(cache=True, inline="always", error_model="numpy")
def _v6(u: tuple[float, float, float, float, float, float], i: int) -> float:
    return u[0] if i == 0 else u[1] if i == 1 else u[2] if i == 2 else u[3] if i == 3 \
        else u[4] if i == 4 else u[5]  # fmt: skip


@njit(cache=True, error_model="numpy")
def _null_apply6_at(
    jac: np.ndarray, pinv: np.ndarray, po: int, x: np.ndarray, xo: int, out: np.ndarray, oo: int,
    transpose: bool,
) -> None:  # fmt: skip
    """:func:`null_apply_at` for J of m <= 6 rows, J_w+ (n, m) row-major at pinv[po:]: the
    m intermediate products in scalars (no scratch, no allocation), so out may be x."""
    m, n = jac.shape
    t = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for i in range(m):
        s = 0.0
        for j in range(n):
            s += (pinv[po + j * m + i] if transpose else jac[i, j]) * x[xo + j]
        t = (s if i == 0 else t[0], s if i == 1 else t[1], s if i == 2 else t[2],
             s if i == 3 else t[3], s if i == 4 else t[4], s if i == 5 else t[5])  # fmt: skip
    for j in range(n):
        acc = 0.0
        for i in range(m):
            acc += (jac[i, j] if transpose else pinv[po + j * m + i]) * _v6(t, i)
        out[oo + j] = x[xo + j] - acc


@njit(cache=True, error_model="numpy")
def weighted_pinv_into(
    jac: np.ndarray, w: np.ndarray, pinv: np.ndarray, proj: np.ndarray, ws: np.ndarray
) -> bool:
    """:func:`weighted_pinv_at` into pinv (n, m) and proj (n, n) (C-contiguous)."""
    m, n = jac.shape
    return weighted_pinv_at(jac, w, pinv.reshape(n * m), 0, proj.reshape(n * n), 0, ws, 0)


@njit(cache=True, error_model="numpy")
def weighted_pinv_blas(
    jac: np.ndarray, w: np.ndarray, pinv: np.ndarray, proj: np.ndarray, ws: np.ndarray
) -> bool:
    """weighted_pinv_into with its two products by BLAS: bitwise :func:`weighted_pinv_compiled`.

    J_w+ = W^-1 J^T (J W^-1 J^T)^-1 (6) into pinv (n, m), N = I - J_w+ J into
    proj (n, n); the same Cholesky test and solve as weighted_pinv_into. False
    (outputs undefined) if J W^-1 J^T is not positive definite. Uses
    2 m^2 + m n entries of ws.
    """
    m, n = jac.shape
    a = ws[0 : m * m].reshape((m, m))
    low = ws[m * m : 2 * m * m].reshape((m, m))
    x = ws[2 * m * m : 2 * m * m + m * n].reshape((m, n))
    for i in range(m):
        for j in range(n):
            x[i, j] = jac[i, j] / w[j]  # J W^-1
    np.dot(x, jac.T, a)
    if not cholesky_factor(a, low):
        return False
    cholesky_solve_factored(low, x)  # A^-1 J W^-1 = (J_w+)^T
    for j in range(n):
        for i in range(m):
            pinv[j, i] = x[i, j]
    np.dot(pinv, jac, proj)
    for r in range(n):
        for c in range(n):
            proj[r, c] = -proj[r, c]
        proj[r, r] += 1.0
    return True
