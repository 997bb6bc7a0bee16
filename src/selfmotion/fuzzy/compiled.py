"""Mamdani inference on the packed fuzzy engine, allocation-free: the fuzzy W of Section 4.1.

:func:`mamdani_at` / :func:`mamdani_into`: per joint, the membership of its
error input (the rows of the packed engine, interpolated as np.interp),
the rule levels (min of the two inputs' memberships, max over the rules of
each output set, Table I), and the crisp output, by the exact centroid
(selfmotion.fuzzy.centroid) or on a grid. ``MamdaniEngine.infer``
(selfmotion.fuzzy.engine), the APF kernel and the fuzzy-limits kernel call
them; the engine layout (``ENG_*``, ``pack_engine``) is
selfmotion.fuzzy.packed's. Compiled with numba (cached on disk after the
first call in a fresh install).
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.jit import njit
from selfmotion.fuzzy.centroid import exact_centroid_at
from selfmotion.fuzzy.packed import (
    ENG_ERR_LEN,
    ENG_ERR_XS,
    ENG_ERR_YS,
    ENG_GRID,
    ENG_N_ERR,
    ENG_N_GRID,
    ENG_N_OUT,
    ENG_N_RULES,
    ENG_N_TOT,
    ENG_OUT_MU,
    ENG_RULE_ERR,
    ENG_RULE_OUT,
    ENG_RULE_TOT,
    ENG_TOT_LEN,
    ENG_TOT_XS,
    ENG_TOT_YS,
    ENG_W_ERR,
    ENG_W_TOT,
)

__all__ = ["mamdani_at", "mamdani_into", "mamdani_scratch"]

# ---------------------------------------------------------------------------
# Allocation-free forms (step kernels, docs in selfmotion.methods.kernel).
# Outputs go into arguments, scratch comes from a ``ws`` vector; the values
# are those of the allocating kernels kept as the reference in
# tests/reference_kernels.py (tests/control/test_apf_kernel.py, tests/fuzzy/test_packed.py).


def mamdani_scratch(n_out: int, n_err: int = 2, n_tot: int = 3, n_grid: int = 0) -> int:
    """Entries of ``ws`` that :func:`mamdani_into` uses."""
    return n_err + n_tot + 3 * n_out + 2 + n_out * (n_out - 1) // 2 + n_err * (n_out + 1) + n_grid


@njit(cache=True, inline="always", error_model="numpy")
def _interp_packed(x: float, e: np.ndarray, xs0: int, ys0: int, k: int) -> float:
    """np.interp(x, e[xs0:xs0+k], e[ys0:ys0+k]) (numpy's arithmetic, no allocation)."""
    if np.isnan(x):
        return x
    if x > e[xs0 + k - 1]:
        return e[ys0 + k - 1]
    if x < e[xs0]:
        return e[ys0]
    lo = 0  # the largest j with xp[j] <= x, as numpy's search finds it
    hi = k
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if x >= e[xs0 + mid]:
            lo = mid
        else:
            hi = mid
    j = lo
    if j == k - 1:
        return e[ys0 + j]
    if e[xs0 + j] == x:
        return e[ys0 + j]
    slope = (e[ys0 + j + 1] - e[ys0 + j]) / (e[xs0 + j + 1] - e[xs0 + j])
    r = slope * (x - e[xs0 + j]) + e[ys0 + j]
    if np.isnan(r):
        r = slope * (x - e[xs0 + j + 1]) + e[ys0 + j + 1]
        if np.isnan(r) and e[ys0 + j] == e[ys0 + j + 1]:
            r = e[ys0 + j]
    return r


@njit(cache=True, error_model="numpy")
def _interp_two(
    x: float, x0: float, x1: float, y0: float, y1: float, slope: float
) -> float:  # fmt: skip
    """:func:`_interp_packed` for k = 2 breakpoints (x0, y0), (x1, y1), with the slope
    (y1 - y0) / (x1 - x0) given: the same branches and arithmetic, the division
    taken once per call of the inference and the four values held by the caller."""
    if np.isnan(x):
        return x
    if x > x1:
        return y1
    if x < x0:
        return y0
    if x >= x1:
        return y1
    if x0 == x:
        return y0
    r = slope * (x - x0) + y0
    if np.isnan(r):
        r = slope * (x - x1) + y1
        if np.isnan(r) and y0 == y1:
            r = y0
    return r


@njit(cache=True, error_model="numpy")
def mamdani_into(x1: np.ndarray, x2: float, e: np.ndarray, out: np.ndarray, ws: np.ndarray) -> bool:
    """``mamdani`` on the packed engine ``e`` (layout ENG_*): crisp outputs into out (n,).

    False if no rule fires for some joint (out is then undefined). mu of the
    shared input x2 is taken once; per joint only the error sets are
    interpolated. Uses :func:`mamdani_scratch` entries of ws (without the
    n_grid entries of the grid envelope the grid centroid is summed point by
    point, slower, same result).
    """
    # int(): numba types a bare 0 as a literal, which would compile the inference once
    # more for this caller
    zero = int(0)  # noqa: UP018, RUF046
    return mamdani_at(x1, zero, x1.size, x2, e, out, ws, zero)


# Not inlined: it is the largest stage of the APF kernel and called once per step
# (one call with four arrays costs ~40 ns; inlined it added ~7 s to every cold
# compile of a loop or step that holds it).
@njit(cache=True, error_model="numpy")
def mamdani_at(
    x: np.ndarray, xo: int, n: int, x2: float, e: np.ndarray, out: np.ndarray, ws: np.ndarray,
    so: int,
) -> bool:  # fmt: skip
    """:func:`mamdani_into` on the inputs x[xo : xo + n], scratch from ws[so:] (no views)."""
    n_err = int(e[ENG_N_ERR])
    w_err = int(e[ENG_W_ERR])
    n_tot = int(e[ENG_N_TOT])
    w_tot = int(e[ENG_W_TOT])
    n_out = int(e[ENG_N_OUT])
    n_grid = int(e[ENG_N_GRID])
    n_rules = int(e[ENG_N_RULES])
    err_xs = int(e[ENG_ERR_XS])
    err_ys = int(e[ENG_ERR_YS])
    err_len = int(e[ENG_ERR_LEN])
    tot_xs = int(e[ENG_TOT_XS])
    tot_ys = int(e[ENG_TOT_YS])
    tot_len = int(e[ENG_TOT_LEN])
    out_mu = int(e[ENG_OUT_MU])
    grid = int(e[ENG_GRID])
    r_err = int(e[ENG_RULE_ERR])
    r_tot = int(e[ENG_RULE_TOT])
    r_out = int(e[ENG_RULE_OUT])
    mu1 = so  # offsets in ws
    mu2 = mu1 + n_err
    level = mu2 + n_tot
    fa = level + n_out
    fb = fa + n_out
    cuts = fb + n_out
    cap = cuts + 2 + n_out * (n_out - 1) // 2
    slope = cap + n_err * n_out
    env = slope + n_err
    use_env = ws.size >= env + n_grid
    for s in range(n_tot):
        ws[mu2 + s] = _interp_packed(
            x2, e, tot_xs + s * w_tot, tot_ys + s * w_tot, int(e[tot_len + s])
        )
    # level_o = max_r min(mu1[err_r], mu2[tot_r]) over the rules r with output o
    # is max_s min(mu1[s], cap[s, o]) with cap[s, o] = max mu2[tot_r] over the
    # rules (s, ., o), since min(a, .) is monotone: the shared input x2 folds
    # into cap once per call. A NaN mu2 becomes +inf in cap, because min(mu1,
    # NaN) is mu1 under the per-rule min this replaces; the bits are the same.
    for k in range(n_err * n_out):
        ws[cap + k] = 0.0
    for r in range(n_rules):
        k = int(e[r_err + r]) * n_out + int(e[r_out + r])
        c = ws[mu2 + int(e[r_tot + r])]
        if np.isnan(c):
            c = np.inf
        if c > ws[cap + k]:
            ws[cap + k] = c
    for s in range(n_err):  # the slope of a two-point error set, as np.interp forms it
        if int(e[err_len + s]) == 2:
            xs0 = err_xs + s * w_err
            ys0 = err_ys + s * w_err
            ws[slope + s] = (e[ys0 + 1] - e[ys0]) / (e[xs0 + 1] - e[xs0])
    # two error sets of two breakpoints each (the paper's "small" and "large"):
    # their eight numbers and two slopes in locals, mu1 never stored
    two = n_err == 2 and int(e[err_len]) == 2 and int(e[err_len + 1]) == 2
    ax0 = ax1 = ay0 = ay1 = bx0 = bx1 = by0 = by1 = sa = sb = 0.0
    if two:
        ax0 = e[err_xs]
        ax1 = e[err_xs + 1]
        ay0 = e[err_ys]
        ay1 = e[err_ys + 1]
        bx0 = e[err_xs + w_err]
        bx1 = e[err_xs + w_err + 1]
        by0 = e[err_ys + w_err]
        by1 = e[err_ys + w_err + 1]
        sa = ws[slope]
        sb = ws[slope + 1]
    for i in range(n):
        xi = x[xo + i]
        if two:
            m0 = _interp_two(xi, ax0, ax1, ay0, ay1, sa)
            m1 = _interp_two(xi, bx0, bx1, by0, by1, sb)
            for o in range(n_out):
                lv = 0.0
                m = min(m0, ws[cap + o])
                if m > lv:
                    lv = m
                m = min(m1, ws[cap + n_out + o])
                if m > lv:
                    lv = m
                ws[level + o] = lv
        else:
            for s in range(n_err):
                k = int(e[err_len + s])
                xs0 = err_xs + s * w_err
                ys0 = err_ys + s * w_err
                if k == 2:
                    ws[mu1 + s] = _interp_two(
                        xi, e[xs0], e[xs0 + 1], e[ys0], e[ys0 + 1], ws[slope + s]
                    )
                else:
                    ws[mu1 + s] = _interp_packed(xi, e, xs0, ys0, k)
            for o in range(n_out):
                lv = 0.0
                for s in range(n_err):
                    m = min(ws[mu1 + s], ws[cap + s * n_out + o])
                    if m > lv:
                        lv = m
                ws[level + o] = lv
        if n_grid == 0:
            den, num = exact_centroid_at(ws, level, e, fa, fb, cuts)
        elif use_env:
            # the envelope max_o level_o mu_o(grid) one set at a time (max is
            # order-free), then the sums in grid order as tests.reference_kernels.mamdani
            for g in range(n_grid):
                ws[env + g] = 0.0
            for o in range(n_out):
                lv = ws[level + o]
                if lv == 0.0:
                    continue
                row = out_mu + o * n_grid
                for g in range(n_grid):
                    c = lv * e[row + g]
                    if c > ws[env + g]:
                        ws[env + g] = c
            num = 0.0
            den = 0.0
            for g in range(n_grid):
                num += ws[env + g] * e[grid + g]
                den += ws[env + g]
        else:  # ws too short for the envelope: the same sums point by point
            num = 0.0
            den = 0.0
            for g in range(n_grid):
                v = 0.0
                for o in range(n_out):
                    c = ws[level + o] * e[out_mu + o * n_grid + g]
                    if c > v:
                        v = c
                num += v * e[grid + g]
                den += v
        if not den > 0.0:
            return False
        out[i] = num / den
    return True

