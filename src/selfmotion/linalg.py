"""Small dense linear algebra on the hot path.

numpy.linalg.solve spends ~4 us per call on argument handling for 3x3 and
7x7 systems; the LAPACK Cholesky driver (dposv) called directly takes ~1 us.
Every system solved per control step here is symmetric positive definite
(J W^-1 J^T, J J^T, M + h D), so dposv is also the right algorithm, and its
failure flag doubles as the singularity test.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack

from selfmotion.validation import FloatArray


class NotPositiveDefiniteError(ArithmeticError):
    """The matrix is not (numerically) symmetric positive definite."""


def spd_solve(a: FloatArray, b: FloatArray) -> FloatArray:
    """x with a x = b for symmetric positive definite ``a`` (Cholesky, dposv).

    Raises:
        NotPositiveDefiniteError: when the factorisation fails (a singular or
            indefinite matrix) or the result is not finite.
    """
    _, x, info = lapack.dposv(a, b)
    if info != 0 or not np.isfinite(x).all():
        raise NotPositiveDefiniteError(f"Cholesky factorisation failed (LAPACK info {info})")
    result: FloatArray = x
    return result
