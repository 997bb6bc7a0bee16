"""The allocating APF and fuzzy kernels as they were before issue 9, kept as the
reference the allocation-free kernels are tested against (bit for bit on the
BLAS path). Not part of the library: each equation lives once in src/.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from selfmotion.core.pinv import weighted_pinv_compiled as weighted_pinv
from selfmotion.subtasks.apf import subtask_input_compiled as subtask_input


@njit(cache=True)
def _interp_rows(
    x: float, xs: np.ndarray, ys: np.ndarray, lens: np.ndarray, out: np.ndarray
) -> None:
    for s in range(xs.shape[0]):
        k = lens[s]
        out[s] = np.interp(x, xs[s, :k], ys[s, :k])


@njit(cache=True)
def exact_centroid(level: np.ndarray, pts: np.ndarray, vals: np.ndarray) -> tuple[float, float]:
    """(integral of mu, integral of w mu) for mu(w) = max_o level_o mu_o(w).

    ``pts`` are the sorted breakpoints of all output sets over the universe and
    ``vals[o, p]`` = mu_o(pts[p]). Between consecutive breakpoints each scaled
    set is a line, and the upper envelope of those lines changes only where two
    of them cross; on each resulting piece mu is linear and the integrals of mu
    and of w mu are exact (trapezoid and its first moment). So (32) is
    evaluated without a grid.
    """
    n_out = vals.shape[0]
    area = 0.0
    moment = 0.0
    fa = np.zeros(n_out)
    fb = np.zeros(n_out)
    cuts = np.empty(2 + n_out * (n_out - 1) // 2)
    for p in range(pts.size - 1):
        a, b = pts[p], pts[p + 1]
        if not b > a:
            continue
        for o in range(n_out):
            fa[o] = level[o] * vals[o, p]
            fb[o] = level[o] * vals[o, p + 1]
        cuts[0], cuts[1] = 0.0, 1.0
        nc = 2
        for o in range(n_out):
            for q in range(o + 1, n_out):
                da = fa[q] - fa[o]
                db = fb[q] - fb[o]
                if (da > 0.0 and db < 0.0) or (da < 0.0 and db > 0.0):
                    t = da / (da - db)
                    c = nc  # insertion sort: cuts[:nc] stays ordered
                    while c > 0 and cuts[c - 1] > t:
                        cuts[c] = cuts[c - 1]
                        c -= 1
                    cuts[c] = t
                    nc += 1
        for c in range(nc - 1):
            t0, t1 = cuts[c], cuts[c + 1]
            if not t1 > t0:
                continue
            g0 = 0.0
            g1 = 0.0
            for o in range(n_out):
                v0 = fa[o] + t0 * (fb[o] - fa[o])
                v1 = fa[o] + t1 * (fb[o] - fa[o])
                if v0 > g0:
                    g0 = v0
                if v1 > g1:
                    g1 = v1
            x0 = a + t0 * (b - a)
            x1 = a + t1 * (b - a)
            area += 0.5 * (x1 - x0) * (g0 + g1)
            moment += (x1 - x0) / 6.0 * (x0 * (2.0 * g0 + g1) + x1 * (g0 + 2.0 * g1))
    return area, moment


@njit(cache=True)
def mamdani(
    x1: np.ndarray,
    x2: float,
    err_xs: np.ndarray,
    err_ys: np.ndarray,
    err_len: np.ndarray,
    tot_xs: np.ndarray,
    tot_ys: np.ndarray,
    tot_len: np.ndarray,
    out_pts: np.ndarray,
    out_vals: np.ndarray,
    out_mu: np.ndarray,
    grid: np.ndarray,
    rule_err: np.ndarray,
    rule_tot: np.ndarray,
    rule_out: np.ndarray,
) -> tuple[np.ndarray, bool]:
    """Min / product / max / centroid (Table II, (31), (32)) for every x1[i] with shared x2.

    Sets are piecewise linear (input sets as padded rows of breakpoints; output
    sets as their values ``out_vals`` at the common breakpoints ``out_pts``).
    The centroid (32) is exact (``exact_centroid``) when ``grid`` is empty,
    else it is taken on ``grid`` with the output sets sampled there (out_mu).
    ok=False if no rule fires.
    """
    n = x1.size
    n_out = out_vals.shape[0]
    n_grid = grid.size
    mu2 = np.zeros(tot_xs.shape[0])
    _interp_rows(x2, tot_xs, tot_ys, tot_len, mu2)
    mu1 = np.zeros(err_xs.shape[0])
    result = np.zeros(n)
    level = np.zeros(n_out)
    for i in range(n):
        _interp_rows(x1[i], err_xs, err_ys, err_len, mu1)
        level[:] = 0.0
        for r in range(rule_err.size):
            s = min(mu1[rule_err[r]], mu2[rule_tot[r]])
            if s > level[rule_out[r]]:
                level[rule_out[r]] = s
        if n_grid == 0:
            den, num = exact_centroid(level, out_pts, out_vals)
        else:
            num = 0.0
            den = 0.0
            for g in range(n_grid):
                v = 0.0
                for o in range(n_out):
                    c = level[o] * out_mu[o, g]
                    if c > v:
                        v = c
                num += v * grid[g]
                den += v
        if not den > 0.0:
            return result, False
        result[i] = num / den
    return result, True


@njit(cache=True)
def apf_resolve(
    jac: np.ndarray,
    beta_gradient: np.ndarray,
    y: np.ndarray,
    qd: np.ndarray,
    task_velocity: np.ndarray,
    ks: float,
    transpose: bool,
    w_start: np.ndarray,
    iterations: int,
    input_scale: float,
    fuzzy: tuple,  # the engine's arrays, or an empty tuple-like marker when not adaptive
    adaptive: bool,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """q_r = J_w+ v + N g (16)/(37) with g of (45), and W from the fuzzy rules.

    v = xd_d + alpha e. With ``adaptive``, each of ``iterations`` passes sets
    W = fuzzy(e_N) with e_N = N (g - qd) (20) evaluated with the previous W.
    Returns (q_r, w, e_N, status) with status 0 = ok, 1 = singular J, 2 = no
    fuzzy rule fired.
    """
    js = -ks * (y.reshape(-1, 1) * beta_gradient)  # (27)
    w = w_start.copy()
    pinv, proj, ok = weighted_pinv(jac, w)
    if not ok:
        return np.zeros(qd.size), w, np.zeros(qd.size), 1
    g = subtask_input(y, js, proj, ks, transpose)
    if adaptive:
        for _ in range(iterations):
            e_n = proj @ (g - qd)
            a = np.abs(e_n) * input_scale
            w, fired = mamdani(a, a.sum(), *fuzzy)
            if not fired:
                return np.zeros(qd.size), w_start, e_n, 2
            pinv, proj, ok = weighted_pinv(jac, w)
            if not ok:
                return np.zeros(qd.size), w, np.zeros(qd.size), 1
            g = subtask_input(y, js, proj, ks, transpose)
    qd_ref = pinv @ task_velocity + proj @ g
    e_n = proj @ (g - qd)
    return qd_ref, w, e_n, 0
