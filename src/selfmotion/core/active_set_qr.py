"""The linear algebra of core.qp_dense's active set, allocation-free.

The constraints n_i^T x >= b_i of :mod:`selfmotion.core.qp_dense` (its
docstring: lower bounds, upper bounds, then the rows of G), the Householder
QR of L^-1 N for the active normals N (H = L L^T), and the minimum of the QP
with the active constraints as equalities, solved from that QR. Split from
qp_dense, which keeps the Goldfarb-Idnani iteration itself.
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.jit import njit

__all__ = ["constraint_normal", "constraint_slack", "qr_active", "solve_active"]


@njit(cache=True, inline="always", error_model="numpy")
def constraint_normal(p: int, n: int, g: np.ndarray, out: np.ndarray, oo: int) -> None:
    """out[oo:oo+n] = n_p (core.qp_dense's docstring)."""
    for j in range(n):
        out[oo + j] = 0.0
    if p < n:
        out[oo + p] = 1.0
    elif p < 2 * n:
        out[oo + p - n] = -1.0
    else:
        k = p - 2 * n
        for j in range(n):
            out[oo + j] = -g[k, j]


@njit(cache=True, inline="always", error_model="numpy")
def constraint_slack(
    p: int, n: int, lb: np.ndarray, ub: np.ndarray, g: np.ndarray, gh: np.ndarray, x: np.ndarray
) -> tuple[float, float, float]:
    """(s_p(x), |n_p|, b_p) (core.qp_dense's docstring)."""
    if p < n:
        return x[p] - lb[p], 1.0, lb[p]
    if p < 2 * n:
        return ub[p - n] - x[p - n], 1.0, -ub[p - n]
    k = p - 2 * n
    s = gh[k]
    nn = 0.0
    for j in range(n):
        s -= g[k, j] * x[j]
        nn += g[k, j] * g[k, j]
    return s, np.sqrt(nn), -gh[k]


@njit(cache=True, error_model="numpy")
def qr_active(
    n: int,
    q: int,
    g: np.ndarray,
    act: np.ndarray,
    low: np.ndarray,
    m: np.ndarray,
    beta: np.ndarray,
    rdiag: np.ndarray,
) -> None:
    """Householder QR of L^-1 N (N the q active normals): the reflectors in the
    columns of m (n, n, row-major flat) at and below the diagonal, R's strict
    upper part above it, R's diagonal in rdiag, the reflectors' 2 / v^T v in beta."""
    for c in range(q):
        p = int(act[c])
        # column c = L^-1 n_p (forward substitution on the flat column)
        for i in range(n):
            if p < n:
                t = 1.0 if i == p else 0.0
            elif p < 2 * n:
                t = -1.0 if i == p - n else 0.0
            else:
                t = -g[p - 2 * n, i]
            for k in range(i):
                t -= low[i * n + k] * m[k * n + c]
            m[i * n + c] = t / low[i * n + i]
    for c in range(q):
        # reflector on m[c:, c]
        s = 0.0
        for i in range(c, n):
            s += m[i * n + c] * m[i * n + c]
        norm = np.sqrt(s)
        alpha = -norm if m[c * n + c] >= 0.0 else norm
        m[c * n + c] -= alpha  # v = x - alpha e1, no cancellation (alpha has x_0's opposite sign)
        vv = 0.0
        for i in range(c, n):
            vv += m[i * n + c] * m[i * n + c]
        b = 2.0 / vv if vv > 0.0 else 0.0
        beta[c] = b
        rdiag[c] = alpha
        for j in range(c + 1, q):
            t = 0.0
            for i in range(c, n):
                t += m[i * n + c] * m[i * n + j]
            t *= b
            for i in range(c, n):
                m[i * n + j] -= t * m[i * n + c]


@njit(cache=True, error_model="numpy")
def solve_active(
    n: int,
    q: int,
    lb: np.ndarray,
    ub: np.ndarray,
    g: np.ndarray,
    gh: np.ndarray,
    act: np.ndarray,
    low: np.ndarray,
    m: np.ndarray,
    beta: np.ndarray,
    rdiag: np.ndarray,
    c: np.ndarray,
    x: np.ndarray,
    u: np.ndarray,
    y: np.ndarray,
) -> None:
    """x, u = the minimum and multipliers of the QP with the active constraints as
    equalities, from the QR of L^-1 N: with y = L^T x, c = L^-1 f and Q^T y = (y1, y2),
    R^T y1 = b_A, y2 = -(Q^T c)_2, R u = y1 + (Q^T c)_1.

    After a full step this is where the iterate is in exact arithmetic; solving
    it afresh drops the rounding the steps x += t z accumulate (about eps
    cond(H) per step, 1e-9 for H = J^T J + 1e-6 I), so the active rows hold to
    rounding and x depends on the active set only.
    """
    for i in range(n):
        y[i] = c[i]
    for k in range(q):  # y = Q^T c
        t = 0.0
        for i in range(k, n):
            t += m[i * n + k] * y[i]
        t *= beta[k]
        for i in range(k, n):
            y[i] -= t * m[i * n + k]
    for i in range(q):  # keep (Q^T c)_1 in u for now
        u[i] = y[i]
    for i in range(q, n):
        y[i] = -y[i]
    for i in range(q):  # y1 = R^-T b_A
        _, _, b = constraint_slack(int(act[i]), n, lb, ub, g, gh, x)
        t = b
        for j in range(i):
            t -= m[j * n + i] * y[j]
        y[i] = t / rdiag[i]
    for i in range(q):
        u[i] += y[i]
    for i in range(q - 1, -1, -1):  # u = R^-1 (y1 + (Q^T c)_1)
        t = u[i]
        for j in range(i + 1, q):
            t -= m[i * n + j] * u[j]
        u[i] = t / rdiag[i]
        if u[i] < 0.0:  # a zero multiplier, negative by rounding
            u[i] = 0.0
    for k in range(q - 1, -1, -1):  # y = Q y
        t = 0.0
        for i in range(k, n):
            t += m[i * n + k] * y[i]
        t *= beta[k]
        for i in range(k, n):
            y[i] -= t * m[i * n + k]
    for i in range(n - 1, -1, -1):  # x = L^-T y
        t = y[i]
        for k in range(i + 1, n):
            t -= low[k * n + i] * x[k]
        x[i] = t / low[i * n + i]
