"""Matrix-vector products on row-major blocks, allocation-free, for the step kernels.

out = A x and out = A^T x by loops (no BLAS call, no array view): the
``*_at`` forms on flat arrays at given offsets, which the hot step kernels
call, and the array forms :func:`matvec` / :func:`matvec_t`, thin wrappers
over them. (The products that must be numpy's to the last bit go through
BLAS: selfmotion.core.lapack.dot_into.)
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.jit import njit

__all__ = ["matvec", "matvec_at", "matvec_t", "matvec_t_at"]


@njit(cache=True, inline="always", error_model="numpy")
def matvec_at(
    a: np.ndarray, ao: int, rows: int, cols: int, x: np.ndarray, xo: int, out: np.ndarray, oo: int
) -> None:
    """out[oo : oo + rows] = A x, A the row-major (rows, cols) block a[ao:], x = x[xo:]."""
    for i in range(rows):
        s = 0.0
        for j in range(cols):
            s += a[ao + i * cols + j] * x[xo + j]
        out[oo + i] = s


@njit(cache=True, inline="always", error_model="numpy")
def matvec_t_at(
    a: np.ndarray, ao: int, rows: int, cols: int, x: np.ndarray, xo: int, out: np.ndarray, oo: int
) -> None:
    """out[oo : oo + cols] = A^T x, A the row-major (rows, cols) block a[ao:], x = x[xo:]."""
    for j in range(cols):
        out[oo + j] = 0.0
    for i in range(rows):
        xi = x[xo + i]
        for j in range(cols):
            out[oo + j] += a[ao + i * cols + j] * xi


@njit(cache=True, error_model="numpy")
def matvec(a: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """out = a x (a C-contiguous)."""
    r, c = a.shape
    matvec_at(a.reshape(r * c), 0, r, c, x, 0, out, 0)


@njit(cache=True, error_model="numpy")
def matvec_t(a: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """out = a^T x (a C-contiguous)."""
    r, c = a.shape
    matvec_t_at(a.reshape(r * c), 0, r, c, x, 0, out, 0)
