"""numpy's own BLAS and LAPACK calls from numba, without allocation.

Where a kernel must reproduce an existing numpy formula to the last bit (the
baselines against their golden logs), it makes the very BLAS / LAPACK call
numpy (or numba's ``@``) made, writing into ``ws`` instead of allocating:
:func:`dot_into` (gemm / gemv), :func:`gram_into` (syrk),
:func:`damped_solve` (gesv), :func:`determinant` (getrf), and the SVD-based
:func:`smallest_singular_value` and :func:`pinv_projector` (gesdd).

The bindings: numba's own getrf/gesv wrappers, scipy's dgesdd and dsyrk
bound by name (so that kernels calling them can be cached), numpy's own
dgesv where its OpenBLAS can be found (``NUMPY_GESV``), and C pow
(:func:`py_pow`, CPython's float ** float).
"""

from __future__ import annotations

import ctypes
import glob
import os
from typing import Any

import llvmlite.binding as llvm
import numpy as np
from numba import types
from numba.core.extending import get_cython_function_address
from numba.np.linalg import _LAPACK, F_INT_nbtype, F_INT_nptype

from selfmotion.core.jit import njit

__all__ = [
    "NUMPY_GESV",
    "damped_solve",
    "determinant",
    "dot_into",
    "gram_into",
    "pinv_projector",
    "py_pow",
    "smallest_singular_value",
]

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
