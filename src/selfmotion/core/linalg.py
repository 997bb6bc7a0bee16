"""Allocation-free dense linear algebra for the step kernels.

Small matrices (3 x 3 task space, 7 x 7 joint space): loops are faster than
BLAS calls at this size and allocate nothing. Outputs are written into
arguments; scratch comes from a ``ws`` vector (see core.workspace).

Where a kernel must reproduce an existing numpy formula to the last bit (the
baselines against their golden logs), the ``*_blas`` / LAPACK-backed
functions below make the very BLAS / LAPACK calls numpy (or numba's ``@``)
made, writing into ``ws`` instead of allocating: dot_into (gemm / gemv),
gram_into (syrk), damped_solve (gesv), determinant (getrf), the SVD-based
smallest_singular_value and pinv_projector (gesdd), weighted_pinv_blas and
manipulability_gradient (bitwise kernels.weighted_pinv / manipulability).
"""

from __future__ import annotations

import ctypes
import glob
import os
from typing import Any

import llvmlite.binding as llvm  # type: ignore[import-untyped]
import numpy as np
from numba import njit, types
from numba.core.extending import get_cython_function_address
from numba.np.linalg import _LAPACK, F_INT_nbtype, F_INT_nptype

from selfmotion.core.status import INVALID_STATE, OK, SOLVER_FAILED

# LAPACK without allocation: numba's own getrf/gesv wrappers (they take the
# pivots from the caller), and scipy's dgesdd bound by name so that kernels
# calling it can be cached. These are the routines numpy.linalg calls, so
# the results are bitwise numpy's (tests/baselines/test_kernels.py).
_GETRF = _LAPACK().numba_xxgetrf(types.float64)
_GESV = _LAPACK().numba_xgesv(types.float64)
llvm.add_symbol(
    "selfmotion_dgesdd", get_cython_function_address("scipy.linalg.cython_lapack", "dgesdd")
)
_IP = types.CPointer(F_INT_nbtype)
_DP = types.CPointer(types.float64)
_GESDD: Any = types.ExternalFunction(
    "selfmotion_dgesdd",
    types.void(_IP, _IP, _IP, _DP, _IP, _DP, _DP, _IP, _DP, _IP, _DP, _IP, _IP, _IP),
)
llvm.add_symbol(
    "selfmotion_dsyrk", get_cython_function_address("scipy.linalg.cython_blas", "dsyrk")
)
_SYRK: Any = types.ExternalFunction(
    "selfmotion_dsyrk", types.void(_IP, _IP, _IP, _IP, _DP, _DP, _IP, _DP, _DP, _IP)
)
_KIND = ord("d")

# C pow, which CPython's float ** float calls: bound by an opaque name so that
# LLVM does not rewrite pow(x, 2.0) as x * x (they differ in the last bit now
# and then, and the old Python formulas wrote damping**2).
llvm.add_symbol(
    "selfmotion_pow", int(ctypes.cast(ctypes.CDLL(None).pow, ctypes.c_void_p).value or 0)
)
_POW: Any = types.ExternalFunction("selfmotion_pow", types.float64(types.float64, types.float64))


@njit(cache=True, error_model="numpy")
def py_pow(x: float, y: float) -> float:
    """x ** y for floats exactly as CPython computes it (C pow)."""
    return _POW(x, y)


def _numpy_lapack(name: str) -> int:
    """Address of ``name`` in numpy's own OpenBLAS (ILP64, the pip wheels), or 0 if absent."""
    pattern = os.path.join(
        os.path.dirname(np.__file__), os.pardir, "numpy.libs", "libscipy_openblas64_*"
    )
    try:
        lib = ctypes.CDLL(sorted(glob.glob(pattern))[0])
        return int(ctypes.cast(getattr(lib, name), ctypes.c_void_p).value or 0)
    except (IndexError, OSError, AttributeError):
        return 0


# dgesv: numpy.linalg.solve's own routine where it can be found (scipy's
# OpenBLAS build pivots the same but rounds an 8 x 8 solve differently in
# about 2 of 3 cases), else numba's wrapper of scipy's.
_NUMPY_GESV_ADDRESS = _numpy_lapack("scipy_dgesv_64_")
NUMPY_GESV = _NUMPY_GESV_ADDRESS != 0
llvm.add_symbol(
    "selfmotion_dgesv_numpy",
    _NUMPY_GESV_ADDRESS or get_cython_function_address("scipy.linalg.cython_lapack", "dgesv"),
)
_LP = types.CPointer(types.int64)
_GESV_NUMPY: Any = types.ExternalFunction(
    "selfmotion_dgesv_numpy", types.void(_LP, _LP, _DP, _LP, _LP, _DP, _LP, _LP)
)

# Reciprocal pivot bound below which a matrix counts as singular (kernels.SINGULAR_RCOND).
SINGULAR_RCOND = 1e-12


# The kernels below come in two forms: ``*_at`` on flat arrays at given
# offsets (row-major blocks), which the hot step kernels call so that they
# create no array views (numba spends ~35 ns of reference counting and layout
# checks on each), and the array forms, thin wrappers over them. Each
# formula is written once, in the ``*_at`` form.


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
    pinv[po:]; out may be x (same offset)."""
    n = jac.shape[1]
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


@njit(cache=True, error_model="numpy")
def weighted_pinv(
    jac: np.ndarray, w: np.ndarray, pinv: np.ndarray, proj: np.ndarray, ws: np.ndarray
) -> bool:
    """:func:`weighted_pinv_at` into pinv (n, m) and proj (n, n) (C-contiguous)."""
    m, n = jac.shape
    return weighted_pinv_at(jac, w, pinv.reshape(n * m), 0, proj.reshape(n * n), 0, ws, 0)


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


@njit(cache=True, error_model="numpy")
def dot_into(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """out = a b by BLAS (gemm / gemv), bitwise numpy's ``a @ b``; allocates nothing.

    Used where a kernel must reproduce a numpy expression to the last bit.
    """
    np.dot(a, b, out)


@njit(cache=True, error_model="numpy")
def gram_into(jac: np.ndarray, a: np.ndarray, ws: np.ndarray) -> None:
    """a = J J^T (m, m) for a C-ordered J (m, n), bitwise numpy's ``J @ J.T``.

    numpy computes a matrix times its own transpose with BLAS syrk (upper
    triangle, then mirrored), which rounds differently from gemm; so does
    this. Uses 8 entries of ws.
    """
    m, n = jac.shape
    ints = ws[0:4].view(F_INT_nptype)
    coef = ws[4:6]
    ints[0] = 76  # uplo 'L' (column-major lower = row-major upper)
    ints[1] = 84  # trans 'T'
    ints[2] = m
    ints[3] = n
    ints[4] = n  # lda
    ints[5] = m  # ldc
    coef[0] = 1.0
    coef[1] = 0.0
    _SYRK(
        ints[0:].ctypes, ints[1:].ctypes, ints[2:].ctypes, ints[3:].ctypes, coef[0:].ctypes,
        jac.ctypes, ints[4:].ctypes, coef[1:].ctypes, a.ctypes, ints[5:].ctypes,
    )  # fmt: skip
    for i in range(m):
        for j in range(i + 1, m):
            a[j, i] = a[i, j]


@njit(cache=True, error_model="numpy")
def damped_solve(
    jac: np.ndarray, damping: float, v: np.ndarray, out: np.ndarray, ws: np.ndarray
) -> bool:
    """out = J^T (J J^T + damping^2 I)^-1 v (n,), the damped least-squares inverse applied to v.

    J is (m, n), v (m,); damping = 0 gives the Moore-Penrose inverse of a
    full-row-rank J. Computed as numpy's ``solve(J J^T + damping**2 I, J).T @ v``
    (LAPACK gesv, LU with partial pivoting), bitwise. False (out undefined)
    if the matrix is exactly singular or the result is not finite. Uses
    2 m^2 + 2 m n + m + 16 entries of ws.
    """
    m, n = jac.shape
    a = ws[0 : m * m].reshape((m, m))
    lu = ws[m * m : 2 * m * m]
    bf = ws[2 * m * m : 2 * m * m + m * n]
    o = 2 * m * m + m * n
    x = ws[o : o + m * n].reshape((m, n))
    o += m * n
    ints = ws[o : o + m + 8]
    o += m + 8
    gram_into(jac, a, ws[o : o + 8])
    d2 = py_pow(damping, 2.0)  # numpy's formula: damping**2 * eye(m)
    for i in range(m):
        a[i, i] += d2
    for i in range(m):
        for j in range(m):
            lu[i + j * m] = a[i, j]  # Fortran order
        for j in range(n):
            bf[i + j * m] = jac[i, j]
    if NUMPY_GESV:
        iv = ints.view(np.int64)  # [m, n, info, pivots (m)]
        iv[0] = m
        iv[1] = n
        iv[2] = 0
        _GESV_NUMPY(
            iv[0:].ctypes, iv[1:].ctypes, lu.ctypes, iv[0:].ctypes, iv[3:].ctypes,
            bf.ctypes, iv[0:].ctypes, iv[2:].ctypes,
        )  # fmt: skip
        info = iv[2]
    else:
        info = _GESV(_KIND, m, n, lu.ctypes, m, ints.view(F_INT_nptype).ctypes, bf.ctypes, m)
    if info != 0:
        return False
    for i in range(m):
        for j in range(n):
            x[i, j] = bf[i + j * m]
    np.dot(x.T, v, out)
    for j in range(n):
        if not np.isfinite(out[j]):
            return False
    return True


@njit(cache=True, error_model="numpy")
def _gesdd(
    jobz: int,
    jac: np.ndarray,
    s: np.ndarray,
    u: np.ndarray,
    vt: np.ndarray,
    ws: np.ndarray,
) -> int:
    """LAPACK dgesdd on a Fortran copy of J (m, n): s, and with jobz 'S' U (m, k), V^T (k, n).

    u and vt are Fortran-ordered flat buffers (ignored for jobz 'N'). Returns
    LAPACK's info. Uses m n + 12 + 4 min(m, n) + the optimal work of ws.
    """
    m, n = jac.shape
    k = min(m, n)
    af = ws[0 : m * n]
    for i in range(m):
        for j in range(n):
            af[i + j * m] = jac[i, j]
    o = m * n
    nints = 8 + 8 * k
    ints = ws[o : o + (nints + 1) // 2 + 1].view(F_INT_nptype)
    o += (nints + 1) // 2 + 1
    work = ws[o:]
    ints[0] = m
    ints[1] = n
    ints[2] = m  # lda
    ints[3] = m if jobz == 83 else 1  # ldu
    ints[4] = k if jobz == 83 else 1  # ldvt
    ints[5] = -1  # lwork: query
    ints[6] = 0  # info
    ints[7] = jobz  # the character, in the first byte (little endian)
    iwork = ints[8 : 8 + 8 * k]
    _GESDD(
        ints[7:].ctypes, ints[0:].ctypes, ints[1:].ctypes, af.ctypes, ints[2:].ctypes,
        s.ctypes, u.ctypes, ints[3:].ctypes, vt.ctypes, ints[4:].ctypes,
        work.ctypes, ints[5:].ctypes, iwork.ctypes, ints[6:].ctypes,
    )  # fmt: skip
    lwork = int(work[0])
    if ints[6] != 0 or lwork > work.size:
        return -1000
    ints[5] = lwork
    _GESDD(
        ints[7:].ctypes, ints[0:].ctypes, ints[1:].ctypes, af.ctypes, ints[2:].ctypes,
        s.ctypes, u.ctypes, ints[3:].ctypes, vt.ctypes, ints[4:].ctypes,
        work.ctypes, ints[5:].ctypes, iwork.ctypes, ints[6:].ctypes,
    )  # fmt: skip
    return int(ints[6])


@njit(cache=True, error_model="numpy")
def smallest_singular_value(jac: np.ndarray, ws: np.ndarray) -> float:
    """sigma_min of J (m, n), m <= n, by LAPACK dgesdd: bitwise ``svd(J, compute_uv=False)[-1]``.

    An SVD of J itself (not the eigenvalues of J J^T) keeps an absolute
    accuracy of about eps sigma_max for small sigma_min, where J J^T would
    give eps sigma_max^2 / sigma_min. NaN for a non-finite J or a failed SVD.
    Uses about 2 m n + 10 m + 200 entries of ws (dgesdd's optimal work).
    """
    m, n = jac.shape
    k = min(m, n)
    for i in range(m):
        for j in range(n):
            if not np.isfinite(jac[i, j]):
                return np.nan
    s = ws[0:k]
    dummy = ws[k : k + 2]
    if _gesdd(78, jac, s, dummy, dummy, ws[k + 2 :]) != 0:
        return np.nan
    return s[k - 1]


@njit(cache=True, error_model="numpy")
def pinv_projector(jac: np.ndarray, proj: np.ndarray, ws: np.ndarray) -> bool:
    """proj = I - J+ J (n, n), J+ the Moore-Penrose inverse of J (m, n) by SVD.

    Bitwise numpy's ``eye(n) - pinv(J) @ J`` (singular values below 1e-15
    sigma_max are dropped, so it is the projector onto null(J) also when J
    has lost rank). False for a non-finite J or a failed SVD. Uses
    2 m n + n m + m^2 + 2 k + the SVD's work entries of ws.
    """
    m, n = jac.shape
    k = min(m, n)
    for i in range(m):
        for j in range(n):
            if not np.isfinite(jac[i, j]):
                return False
    s = ws[0:k]
    uf = ws[k : k + m * k]
    vf = ws[k + m * k : k + m * k + k * n]
    o = k + m * k + k * n
    vt = ws[o : o + k * n].reshape((k, n))
    o += k * n
    su = ws[o : o + k * m].reshape((k, m))
    o += k * m
    pinv = ws[o : o + n * m].reshape((n, m))
    o += n * m
    if _gesdd(83, jac, s, uf, vf, ws[o:]) != 0:
        return False
    cutoff = 1e-15 * s[0]
    for i in range(k):
        s[i] = 1.0 / s[i] if s[i] > cutoff else 0.0
        for j in range(n):
            vt[i, j] = vf[i + j * k]
        for j in range(m):
            su[i, j] = s[i] * uf[j + i * m]  # s_i U^T
    np.dot(vt.T, su, pinv)
    np.dot(pinv, jac, proj)
    for r in range(n):
        for c in range(n):
            proj[r, c] = (1.0 if r == c else 0.0) - proj[r, c]
    return True


@njit(cache=True, error_model="numpy")
def weighted_pinv_blas(
    jac: np.ndarray, w: np.ndarray, pinv: np.ndarray, proj: np.ndarray, ws: np.ndarray
) -> bool:
    """weighted_pinv with its two products by BLAS: bitwise ``kernels.weighted_pinv``.

    J_w+ = W^-1 J^T (J W^-1 J^T)^-1 (6) into pinv (n, m), N = I - J_w+ J into
    proj (n, n); the same Cholesky test and solve as weighted_pinv. False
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


@njit(cache=True, error_model="numpy")
def determinant(a: np.ndarray, ws: np.ndarray) -> float:
    """det(a) of a square a (m, m): LAPACK getrf, then sgn exp(sum log |u_kk|).

    Bitwise numpy's and numba's ``np.linalg.det`` (both go through slogdet).
    0 for an exactly singular a. Uses m^2 + m entries of ws.
    """
    m = a.shape[0]
    lu = ws[0 : m * m]
    for i in range(m):
        for j in range(m):
            lu[i + j * m] = a[i, j]
    ipiv = ws[m * m : m * m + m].view(F_INT_nptype)
    info = _GETRF(_KIND, m, m, lu.ctypes, m, ipiv.ctypes)
    if info > 0:
        return 0.0
    if info < 0:
        return np.nan
    sgn = 1
    for k in range(m):
        sgn = sgn + (ipiv[k] != (k + 1))
    sgn = sgn & 1
    if sgn == 0:
        sgn = -1
    acc = 0.0
    for k in range(m):
        v = lu[k + k * m]
        if v < 0.0:
            sgn = -sgn
            v = -v
        acc = acc + np.log(v)
    return (sgn + 0.0) * np.exp(acc)


@njit(cache=True, error_model="numpy")
def manipulability_gradient(
    jac: np.ndarray, axes: np.ndarray, grad: np.ndarray, ws: np.ndarray
) -> float:
    """beta_8 = sqrt(det J J^T) (63), m^3, returned; its gradient (m^3/rad) into grad (n,).

    The allocation-free form of ``kernels.manipulability``, bitwise (revolute joints,
    J (3, n), axes (3, n) the joint axes in the world frame):
    d beta/d q_k = beta (z_k . S_k + J_k . P_k), S_k = sum_{j>=k} J_j x B_j,
    P_k = sum_{j<k} B_j x z_j, B = (J J^T)^-1 J. NaN (and a NaN gradient) for
    a non-finite J; 0 and a zero gradient if det J J^T <= 0; beta and a zero
    gradient if J J^T fails cholesky_factor. Uses 28 + 6 n entries of ws.
    """
    n = jac.shape[1]
    for i in range(3):
        for j in range(n):
            if not np.isfinite(jac[i, j]):
                for k in range(n):
                    grad[k] = np.nan
                return np.nan
    a = ws[0:9].reshape((3, 3))
    low = ws[9:18].reshape((3, 3))
    b = ws[18 : 18 + 3 * n].reshape((3, n))
    s_k = ws[18 + 3 * n : 18 + 6 * n].reshape((3, n))
    np.dot(jac, jac.T, a)
    det = determinant(a, ws[18 + 6 * n :])
    for k in range(n):
        grad[k] = 0.0
    if not det > 0.0:
        return 0.0
    beta = np.sqrt(det)
    if not cholesky_factor(a, low):
        return beta
    for i in range(3):
        for j in range(n):
            b[i, j] = jac[i, j]
    cholesky_solve_factored(low, b)
    s0 = s1 = s2 = 0.0
    for k in range(n - 1, -1, -1):  # suffix sums of J_j x B_j
        s0 += jac[1, k] * b[2, k] - jac[2, k] * b[1, k]
        s1 += jac[2, k] * b[0, k] - jac[0, k] * b[2, k]
        s2 += jac[0, k] * b[1, k] - jac[1, k] * b[0, k]
        s_k[0, k], s_k[1, k], s_k[2, k] = s0, s1, s2
    p0 = p1 = p2 = 0.0  # prefix sums of B_j x z_j
    for k in range(n):
        zs = axes[0, k] * s_k[0, k] + axes[1, k] * s_k[1, k] + axes[2, k] * s_k[2, k]
        jp = jac[0, k] * p0 + jac[1, k] * p1 + jac[2, k] * p2
        grad[k] = beta * (zs + jp)
        p0 += b[1, k] * axes[2, k] - b[2, k] * axes[1, k]
        p1 += b[2, k] * axes[0, k] - b[0, k] * axes[2, k]
        p2 += b[0, k] * axes[1, k] - b[1, k] * axes[0, k]
    return beta


@njit(cache=True, error_model="numpy")
def box_qp(
    h: np.ndarray,
    f: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
    x: np.ndarray,
    state: np.ndarray,
    warm: bool,
    ws: np.ndarray,
    max_iter: int,
) -> tuple[int, int]:
    """min 1/2 x^T H x + f^T x s.t. lb <= x <= ub, H (n, n) symmetric positive definite.

    Primal active-set method (Nocedal and Wright, Algorithm 16.3, for bounds):
    the working set fixes some variables at a bound (state_i = -1 at lb_i,
    +1 at ub_i, 0 free). Each iteration solves the equality-constrained
    problem on the free set exactly (Cholesky of H_FF); if that point leaves
    the box, it steps to the first bound it meets and fixes that variable,
    else it frees the fixed variable whose multiplier (H x + f)_i has the
    wrong sign by the most, or stops when none has (KKT holds). The final x
    is the free-set solve of the final working set, so it does not depend on
    the path (or on a warm start).

    warm: start from the working set in ``state`` (the previous step's; its
    free variables start at clip(0, lb, ub)), else from x = clip(0, lb, ub)
    with the clipped variables fixed. On exit
    x (n,) is the solution and state its active set. Returns (status,
    iterations): OK; INVALID_STATE (before solving) if some lb_i > ub_i or a
    bound is NaN; SOLVER_FAILED if H_FF is not positive definite or after
    max_iter iterations. Uses 2 n^2 + 3 n entries of ws.
    """
    n = f.size
    for i in range(n):
        if not lb[i] <= ub[i]:
            return INVALID_STATE, 0
    hff = ws[0 : n * n]
    lff = ws[n * n : 2 * n * n]
    rhs = ws[2 * n * n : 2 * n * n + n]
    xs = ws[2 * n * n + n : 2 * n * n + 2 * n]
    idx = ws[2 * n * n + 2 * n : 2 * n * n + 3 * n]
    for i in range(n):
        if warm and state[i] < 0.0:
            x[i] = lb[i]
        elif warm and state[i] > 0.0:
            x[i] = ub[i]
        elif warm:  # free: any point of the box will do as the start
            x[i] = min(max(0.0, lb[i]), ub[i])
        else:
            state[i] = 0.0
            if lb[i] > 0.0 or lb[i] == ub[i]:
                x[i] = lb[i]
                state[i] = -1.0
            elif ub[i] < 0.0:
                x[i] = ub[i]
                state[i] = 1.0
            else:
                x[i] = 0.0
    eps = 2.220446049250313e-16
    for it in range(1, max_iter + 1):
        nf = 0
        for i in range(n):
            if state[i] == 0.0:
                idx[nf] = i
                nf += 1
        if nf > 0:
            a = hff[0 : nf * nf].reshape((nf, nf))
            low = lff[0 : nf * nf].reshape((nf, nf))
            for r in range(nf):
                i = int(idx[r])
                s = -f[i]
                for j in range(n):
                    if state[j] != 0.0:
                        s -= h[i, j] * x[j]
                rhs[r] = s
                for c in range(nf):
                    a[r, c] = h[i, int(idx[c])]
            if not cholesky_factor(a, low):
                return SOLVER_FAILED, it
            cholesky_solve_vec(low, rhs[0:nf])
        # Largest step t in (0, 1] toward the free-set solution that stays in the box.
        t = 1.0
        block = -1
        side = 0.0
        for r in range(nf):
            i = int(idx[r])
            xs[i] = rhs[r]
            if xs[i] < lb[i]:
                ti = (lb[i] - x[i]) / (xs[i] - x[i])
                if ti < t:
                    t, block, side = ti, i, -1.0
            elif xs[i] > ub[i]:
                ti = (ub[i] - x[i]) / (xs[i] - x[i])
                if ti < t:
                    t, block, side = ti, i, 1.0
        if block >= 0:
            if t < 0.0:
                t = 0.0
            for r in range(nf):
                i = int(idx[r])
                xi = x[i] + t * (xs[i] - x[i])
                x[i] = min(max(xi, lb[i]), ub[i])
            x[block] = lb[block] if side < 0.0 else ub[block]
            state[block] = side
            continue
        for r in range(nf):
            i = int(idx[r])
            x[i] = xs[i]
        # Multipliers of the fixed variables: g_i = (H x + f)_i must be >= 0 at lb, <= 0 at ub.
        worst = -1
        viol = 0.0
        for i in range(n):
            if state[i] == 0.0:
                continue
            g = f[i]
            scale = abs(f[i])
            for j in range(n):
                g += h[i, j] * x[j]
                scale += abs(h[i, j] * x[j])
            d = g * state[i] - 8.0 * n * eps * scale
            if d > viol:
                viol = d
                worst = i
        if worst < 0:
            return OK, it
        state[worst] = 0.0
    return SOLVER_FAILED, max_iter
