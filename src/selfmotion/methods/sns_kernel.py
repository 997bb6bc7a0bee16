"""The compiled form of SNS (methods/sns.py): the safe box, the increment form and the
saturation loop with task scaling in one kernel.

:func:`resolve_sns` computes what ``SnsResolver.resolve`` computes (its module
docstring has the algorithm and the changes against the paper): the box
lb(q) <= qd <= ub(q) of ``joint_bounds.joint_box_into`` (bit for bit
``JointBounds.box``) with the rate window around the previous command in
memory (the measured qd after ``reset``); with the rate limit, SNS on the
increment delta = qd - qd_p (task v - J qd_p, box [lb - qd_p, ub - qd_p],
secondary velocity clip(qd_0 - qd_p)); qd_0 = k0 grad H (Liegeois'
joint-range criterion, ``common.range_gradient_into``) or 0.

The one numerical difference: (J W)^# and the rank test use a one-sided
Jacobi SVD (Hestenes) of (J W)^T, n x m, here (:func:`masked_pinv_into`)
instead of LAPACK's SVD (np.linalg.svd in the Python form). Both are
backward stable (the pseudo-inverses agree to about eps cond(J W)), and the
rank test sigma_min < rank_tol (1e-5 m/rad) can only decide differently when
sigma_min is within rounding of rank_tol.

p = [rate_limit (0/1), margin (rad), a (rad/s^2), rate (rad/s^2), k0 (rad^2/s),
rank_tol (m/rad), q_min (n), q_max (n), qd_max (n)]; memory = [has_previous,
previous command (n), task scale s of the last step, iterations, feasible
(0/1)]. w = ones, e_n = zeros. SINGULAR (qd_ref = 0, the window keeps the
last command) when J itself is rank deficient, as the Python form's
no_reference.
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.jit import njit
from selfmotion.core.status import OK, SINGULAR
from selfmotion.methods.common import range_gradient_into
from selfmotion.methods.joint_bounds import joint_box_into

__all__ = ["HEAD", "JACOBI_SWEEPS", "masked_pinv_into", "memory_size", "resolve_sns"]

# Length of the scalar head of p.
HEAD = 6
# Sweeps of the one-sided Jacobi SVD: m <= 6 columns converge in 5-8 sweeps to
# rounding; the sweep stops early once every pair is orthogonal to eps.
JACOBI_SWEEPS = 30

_BOX_TOL = 1e-12  # rad/s: sns.BOX_TOL
_A_TOL = 1e-12  # sns.A_TOL


def memory_size(n: int) -> int:
    """[has_previous, previous command (n), scale, iterations, feasible]."""
    return n + 4


@njit(cache=True, error_model="numpy")
def masked_pinv_into(
    jac: np.ndarray, enabled: np.ndarray, rank_tol: float, pinv: np.ndarray, ws: np.ndarray
) -> bool:
    """pinv (n, m) = (J W)^#, W = diag(enabled != 0), by a one-sided Jacobi SVD of
    (J W)^T; False (pinv undefined) if its smallest singular value is below
    rank_tol (m/rad), i.e. rank(J W) < m. Uses (n + 1) m + m m entries of ws."""
    m, n = jac.shape
    b = ws[0 : n * m].reshape((n, m))  # (J W)^T, its columns orthogonalised in place
    v = ws[n * m : n * m + m * m].reshape((m, m))
    sig = ws[n * m + m * m : n * m + m * m + m]
    for i in range(n):
        on = enabled[i] != 0.0
        for k in range(m):
            b[i, k] = jac[k, i] if on else 0.0
    for k in range(m):
        for j in range(m):
            v[k, j] = 1.0 if k == j else 0.0
    for _ in range(JACOBI_SWEEPS):
        rotated = False
        for p in range(m - 1):
            for q in range(p + 1, m):
                alpha = 0.0
                beta = 0.0
                gamma = 0.0
                for i in range(n):
                    alpha += b[i, p] * b[i, p]
                    beta += b[i, q] * b[i, q]
                    gamma += b[i, p] * b[i, q]
                if gamma == 0.0 or abs(gamma) <= 1e-15 * np.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = np.sign(zeta) / (abs(zeta) + np.sqrt(1.0 + zeta * zeta))
                if zeta == 0.0:
                    t = 1.0
                c = 1.0 / np.sqrt(1.0 + t * t)
                s = c * t
                for i in range(n):
                    bp = b[i, p]
                    bq = b[i, q]
                    b[i, p] = c * bp - s * bq
                    b[i, q] = s * bp + c * bq
                for i in range(m):
                    vp = v[i, p]
                    vq = v[i, q]
                    v[i, p] = c * vp - s * vq
                    v[i, q] = s * vp + c * vq
        if not rotated:
            break
    smallest = np.inf
    for k in range(m):
        s2 = 0.0
        for i in range(n):
            s2 += b[i, k] * b[i, k]
        sig[k] = np.sqrt(s2)
        smallest = min(smallest, sig[k])
    if not smallest >= rank_tol:
        return False
    # (J W)^T = U S V^T with B = U S, so (J W)^# = U S^-1 V^T = B S^-2 V^T
    for i in range(n):
        for j in range(m):
            acc = 0.0
            for k in range(m):
                acc += b[i, k] * v[j, k] / (sig[k] * sig[k])
            pinv[i, j] = acc
    return True


@njit(cache=True, error_model="numpy")
def _pinv_apply(pinv: np.ndarray, jac: np.ndarray, v: np.ndarray, qd_n: np.ndarray,
                a: np.ndarray, b: np.ndarray, tmp: np.ndarray) -> None:  # fmt: skip
    """a = pinv v, b = qd_n - pinv (J qd_n) (sns.sns's iterate)."""
    n, m = pinv.shape
    for k in range(m):
        s = 0.0
        for j in range(n):
            s += jac[k, j] * qd_n[j]
        tmp[k] = s
    for i in range(n):
        sa = 0.0
        sb = 0.0
        for k in range(m):
            sa += pinv[i, k] * v[k]
            sb += pinv[i, k] * tmp[k]
        a[i] = sa
        b[i] = qd_n[i] - sb


@njit(cache=True, error_model="numpy")
def resolve_sns(
    p: np.ndarray,
    mem: np.ndarray,
    ws: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    jac: np.ndarray,
    axes: np.ndarray,
    beta: np.ndarray,
    grad: np.ndarray,
    v: np.ndarray,
    dt: float,
    qd_ref: np.ndarray,
    w: np.ndarray,
    e_n: np.ndarray,
) -> int:
    """qd_ref (rad/s) = SNS with task scaling in the safe box (module docstring)."""
    m, n = jac.shape
    for i in range(n):
        w[i] = 1.0
        e_n[i] = 0.0
        qd_ref[i] = 0.0
    rate_limit = p[0] != 0.0
    k0 = p[4]
    rank_tol = p[5]
    lower = p[HEAD : HEAD + n]
    upper = p[HEAD + n : HEAD + 2 * n]
    vmax = p[HEAD + 2 * n : HEAD + 3 * n]
    previous = mem[1 : 1 + n] if mem[0] != 0.0 else qd
    o = 0
    lb = ws[o : o + n]
    o += n
    ub = ws[o : o + n]
    o += n
    base = ws[o : o + n]
    o += n
    lo = ws[o : o + n]
    o += n
    hi = ws[o : o + n]
    o += n
    qd_n = ws[o : o + n]
    o += n
    a = ws[o : o + n]
    o += n
    b = ws[o : o + n]
    o += n
    cur = ws[o : o + n]
    o += n
    best_a = ws[o : o + n]
    o += n
    best_b = ws[o : o + n]
    o += n
    enabled = ws[o : o + n]
    o += n
    vv = ws[o : o + m]
    o += m
    tmp = ws[o : o + m]
    o += m
    pinv = ws[o : o + n * m].reshape((n, m))
    o += n * m
    rest = ws[o:]
    joint_box_into(q, lower, upper, vmax, p[1], p[2], dt, rate_limit, p[3], previous, lb, ub)
    # the secondary task qd_0 (in qd_n for now)
    if k0 != 0.0:
        range_gradient_into(q, lower, upper, qd_n)
        for i in range(n):
            qd_n[i] = k0 * qd_n[i]
    else:
        for i in range(n):
            qd_n[i] = 0.0
    for i in range(n):
        base[i] = previous[i] if rate_limit else 0.0
        lo[i] = lb[i] - base[i]
        hi[i] = ub[i] - base[i]
        c = qd_n[i] - base[i]  # np.clip(qd0 - base, lo, hi)
        if c < lo[i]:
            c = lo[i]
        if c > hi[i]:
            c = hi[i]
        qd_n[i] = c
        enabled[i] = 1.0
    for k in range(m):
        s = 0.0
        for j in range(n):
            s += jac[k, j] * base[j]
        vv[k] = v[k] - s
    if not masked_pinv_into(jac, enabled, rank_tol, pinv, rest):
        return SINGULAR
    best_s = -1.0  # no feasible scaling yet
    done = False
    iters = 0
    for _ in range(n + 1):
        iters += 1
        _pinv_apply(pinv, jac, vv, qd_n, a, b, tmp)
        inside = True
        for i in range(n):
            cur[i] = a[i] + b[i]
            if not (cur[i] >= lo[i] - _BOX_TOL and cur[i] <= hi[i] + _BOX_TOL):
                inside = False
        if inside:
            done = True
            best_s = 1.0
            break
        # sns.scaling_factor
        s_max = np.inf
        s_min = -np.inf
        j = 0  # np.argmin over every joint (a disabled one counts as inf): the first minimum
        for i in range(n):
            if enabled[i] == 0.0:
                smin_i = -np.inf
                smax_i = np.inf
            elif abs(a[i]) > _A_TOL:
                r1 = (lo[i] - b[i]) / a[i]
                r2 = (hi[i] - b[i]) / a[i]
                smin_i = min(r1, r2)
                smax_i = max(r1, r2)
            else:
                smin_i = -np.inf
                stuck = b[i] < lo[i] - _BOX_TOL or b[i] > hi[i] + _BOX_TOL
                smax_i = -np.inf if stuck else np.inf
            if i == 0 or smax_i < s_max:
                s_max = smax_i
                j = i
            if smin_i > s_min:
                s_min = smin_i
        feasible = s_min <= s_max and s_max >= 0.0 and s_min <= 1.0
        s = min(1.0, s_max) if feasible else 0.0
        if feasible and s > best_s:
            best_s = s
            for i in range(n):
                best_a[i] = a[i]
                best_b[i] = b[i]
        enabled[j] = 0.0
        up = a[j] > _A_TOL or (abs(a[j]) <= _A_TOL and b[j] > hi[j])
        qd_n[j] = hi[j] if up else lo[j]
        any_on = False
        for i in range(n):
            if enabled[i] != 0.0:
                any_on = True
        if not any_on or not masked_pinv_into(jac, enabled, rank_tol, pinv, rest):
            break
    if not done:
        if best_s >= 0.0:  # the best scaled task found
            for i in range(n):
                cur[i] = best_s * best_a[i] + best_b[i]
    for i in range(n):
        c = cur[i]  # np.clip(out, lo, hi), then np.clip(base + out, lb, ub)
        if c < lo[i]:
            c = lo[i]
        if c > hi[i]:
            c = hi[i]
        c = base[i] + c
        if c < lb[i]:
            c = lb[i]
        if c > ub[i]:
            c = ub[i]
        qd_ref[i] = c
    mem[0] = 1.0
    for i in range(n):
        mem[1 + i] = qd_ref[i]
    mem[1 + n] = best_s if best_s >= 0.0 else 0.0
    mem[2 + n] = iters
    mem[3 + n] = 1.0 if (done or best_s >= 0.0) else 0.0
    return OK
