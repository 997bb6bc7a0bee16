"""Cholesky factorisation and solves, allocation-free, for the step kernels.

A = L L^T for a symmetric positive definite A (the A = J W^-1 J^T of the
weighted pseudo-inverse (6), the J J^T of the manipulability gradient (63),
the free block H_FF of the box QP); the factor and the solves write into
their arguments, scratch comes from a ``ws`` vector. A pivot below
SINGULAR_RCOND * trace(A) / m counts as a failure, so a numerically singular
matrix is reported (False) rather than factored. The 3 x 3 scalar forms
(:func:`cholesky3_solve_at`, and the ``_cholesky3`` / ``_solve3`` pieces
selfmotion.core.pinv builds the position-task pseudo-inverse from)
make the same operations in the same order as the general loops, so the
same bits.

The kernels come in two forms: ``*_at`` on flat arrays at given offsets
(row-major blocks), which the hot step kernels call so that they create no
array views (numba spends ~35 ns of reference counting and layout checks on
each), and the array forms, thin wrappers over them. Each formula is written
once, in the ``*_at`` form.
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.jit import njit

__all__ = [
    "SINGULAR_RCOND",
    "cholesky3_solve_at",
    "cholesky_factor",
    "cholesky_factor_at",
    "cholesky_solve_factored",
    "cholesky_solve_factored_at",
    "cholesky_solve_vec",
]

# Reciprocal pivot bound below which a matrix counts as singular: the one definition.
SINGULAR_RCOND = 1e-12


@njit(cache=True, inline="always", error_model="numpy")
def cholesky_factor_at(a: np.ndarray, ao: int, low: np.ndarray, lo: int, m: int) -> bool:
    """:func:`cholesky_factor` of the row-major (m, m) block a[ao:] into low[lo:]."""
    scale = 0.0
    for i in range(m):
        scale += a[ao + i * m + i]
    tol = SINGULAR_RCOND * scale / m
    for j in range(m):
        s = a[ao + j * m + j]
        for k in range(j):
            s -= low[lo + j * m + k] * low[lo + j * m + k]
        if not s > tol:
            return False
        low[lo + j * m + j] = np.sqrt(s)
        for i in range(j + 1, m):
            t = a[ao + i * m + j]
            for k in range(j):
                t -= low[lo + i * m + k] * low[lo + j * m + k]
            low[lo + i * m + j] = t / low[lo + j * m + j]
    return True


@njit(cache=True, error_model="numpy")
def cholesky_factor(a: np.ndarray, low: np.ndarray) -> bool:
    """Lower-triangular L with L L^T = a (a symmetric positive definite); False if it is not.

    A pivot below SINGULAR_RCOND * trace(a) / m counts as a failure, so a
    numerically singular matrix is reported rather than factored. Only the
    lower triangle of ``low`` is written. a and low must be C-contiguous.
    """
    m = a.shape[0]
    return cholesky_factor_at(a.reshape(m * m), 0, low.reshape(m * m), 0, m)


@njit(cache=True, inline="always", error_model="numpy")
def cholesky_solve_factored_at(
    low: np.ndarray, lo: int, m: int, x: np.ndarray, xo: int, c: int
) -> None:
    """:func:`cholesky_solve_factored` on the row-major blocks low[lo:] (m, m), x[xo:] (m, c)."""
    for col in range(c):
        for i in range(m):
            t = x[xo + i * c + col]
            for k in range(i):
                t -= low[lo + i * m + k] * x[xo + k * c + col]
            x[xo + i * c + col] = t / low[lo + i * m + i]
        for i in range(m - 1, -1, -1):
            t = x[xo + i * c + col]
            for k in range(i + 1, m):
                t -= low[lo + k * m + i] * x[xo + k * c + col]
            x[xo + i * c + col] = t / low[lo + i * m + i]


@njit(cache=True, error_model="numpy")
def cholesky_solve_factored(low: np.ndarray, x: np.ndarray) -> None:
    """Overwrite the columns of x (m, c) with a^-1 x, a = L L^T (C-contiguous arrays)."""
    m = low.shape[0]
    c = x.shape[1]
    cholesky_solve_factored_at(low.reshape(m * m), 0, m, x.reshape(m * c), 0, c)


@njit(cache=True, error_model="numpy")
def cholesky_solve_vec(low: np.ndarray, x: np.ndarray) -> None:
    """Overwrite the vector x (m,) with a^-1 x, a = L L^T (low C-contiguous)."""
    m = low.shape[0]
    cholesky_solve_factored_at(low.reshape(m * m), 0, m, x, 0, 1)


@njit(cache=True, inline="always", error_model="numpy")
def _cholesky3(
    a00: float, a10: float, a11: float, a20: float, a21: float, a22: float
) -> tuple[bool, float, float, float, float, float, float]:
    """:func:`cholesky_factor_at` with m = 3 on scalars (the lower triangle of A):
    (positive definite, l00, l10, l11, l20, l21, l22), the same operations in the
    same order, so bit for bit."""
    scale = 0.0
    scale += a00
    scale += a11
    scale += a22
    tol = SINGULAR_RCOND * scale / 3
    if not a00 > tol:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    l00 = np.sqrt(a00)
    l10 = a10 / l00
    l20 = a20 / l00
    s = a11 - l10 * l10
    if not s > tol:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    l11 = np.sqrt(s)
    l21 = (a21 - l20 * l10) / l11
    s = a22 - l20 * l20 - l21 * l21
    if not s > tol:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    return True, l00, l10, l11, l20, l21, np.sqrt(s)


@njit(cache=True, inline="always", error_model="numpy")
def _solve3(
    l00: float, l10: float, l11: float, l20: float, l21: float, l22: float,
    b0: float, b1: float, b2: float,
) -> tuple[float, float, float]:  # fmt: skip
    """L L^T y = b for the factor of :func:`_cholesky3` (forward, then back
    substitution, as :func:`cholesky_solve_factored_at` does one column)."""
    z0 = b0 / l00
    z1 = (b1 - l10 * z0) / l11
    z2 = (b2 - l20 * z0 - l21 * z1) / l22
    y2 = z2 / l22
    y1 = (z1 - l21 * y2) / l11
    y0 = (z0 - l10 * y1 - l20 * y2) / l00
    return y0, y1, y2


@njit(cache=True, inline="always", error_model="numpy")
def cholesky3_solve_at(a: np.ndarray, ao: int, x: np.ndarray, xo: int, c: int) -> bool:
    """:func:`cholesky_factor_at` of the row-major 3 x 3 block a[ao:], then
    :func:`cholesky_solve_factored_at` of the (3, c) block x[xo:] in place; False
    (x untouched) if a is not positive definite. Bit for bit those two with m = 3,
    the factor and each column held in scalars instead of ws (whose every store
    may alias the operands, so the general loops reload them); the factor is
    not stored."""
    a00 = a[ao]
    a10 = a[ao + 3]
    a11 = a[ao + 4]
    a20 = a[ao + 6]
    a21 = a[ao + 7]
    a22 = a[ao + 8]
    ok, l00, l10, l11, l20, l21, l22 = _cholesky3(a00, a10, a11, a20, a21, a22)
    if not ok:
        return False
    for j in range(c):
        y0, y1, y2 = _solve3(
            l00, l10, l11, l20, l21, l22, x[xo + j], x[xo + c + j], x[xo + 2 * c + j]
        )
        x[xo + j] = y0
        x[xo + c + j] = y1
        x[xo + 2 * c + j] = y2
    return True
