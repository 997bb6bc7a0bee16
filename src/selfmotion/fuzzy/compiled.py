"""Compiled kernels for the per-step linear algebra of the APF controllers.

A 10 s run is 10,000 control steps, and tuning (uDEAS) and benchmarking run
thousands of them; in plain numpy each step spends most of its time in the
per-call overhead of ~60 small array operations. These functions are the
single implementation of the equations they state: the public functions in
``pinv``, ``apf``, ``subtasks.manipulability`` and ``fuzzy.engine`` call
them, and the APF resolver calls the fused ``apf_resolve`` which is built
from the same pieces. They are compiled with numba (cached on disk after the
first call in a fresh install).
"""

from __future__ import annotations

import numpy as np
from numba import njit

# ---------------------------------------------------------------------------
# Allocation-free forms (step kernels, docs in selfmotion.methods.kernel).
# Outputs go into arguments, scratch comes from a ``ws`` vector; the values
# are those of the allocating kernels kept as the reference in
# tests/reference_kernels.py (tests/control/test_apf_kernel.py, tests/fuzzy/test_packed.py).

# The fuzzy engine packed into one float64 vector (``MamdaniEngine.packed``).
# Header entries (counts as floats), then offsets of the blocks, relative to
# the start of the packed engine; 2-D blocks are row-major:
ENG_N_ERR = 0  # error-input sets
ENG_W_ERR = 1  # breakpoints per error set (padded row width)
ENG_N_TOT = 2  # total-input sets
ENG_W_TOT = 3  # breakpoints per total set (padded row width)
ENG_N_OUT = 4  # output sets
ENG_N_PTS = 5  # common output breakpoints
ENG_N_GRID = 6  # centroid grid points (0 = exact centroid)
ENG_N_RULES = 7
ENG_ERR_XS = 8  # (n_err, w_err) breakpoints
ENG_ERR_YS = 9  # (n_err, w_err) values
ENG_ERR_LEN = 10  # (n_err,) used length of each row
ENG_TOT_XS = 11  # (n_tot, w_tot)
ENG_TOT_YS = 12  # (n_tot, w_tot)
ENG_TOT_LEN = 13  # (n_tot,)
ENG_OUT_PTS = 14  # (n_pts,)
ENG_OUT_VALS = 15  # (n_out, n_pts)
ENG_OUT_MU = 16  # (n_out, n_grid)
ENG_GRID = 17  # (n_grid,)
ENG_RULE_ERR = 18  # (n_rules,) error-set index of each rule
ENG_RULE_TOT = 19  # (n_rules,)
ENG_RULE_OUT = 20  # (n_rules,)
ENG_HEADER = 21
def pack_engine(arrays: tuple) -> np.ndarray:
    """The 13 arrays of ``MamdaniEngine.arrays`` as one float64 vector (layout: ENG_*)."""
    (err_xs, err_ys, err_len, tot_xs, tot_ys, tot_len, out_pts, out_vals, out_mu, grid,
     rule_err, rule_tot, rule_out) = arrays  # fmt: skip
    blocks = (
        err_xs, err_ys, err_len, tot_xs, tot_ys, tot_len, out_pts, out_vals, out_mu, grid,
        rule_err, rule_tot, rule_out,
    )  # fmt: skip
    head = np.zeros(ENG_HEADER)
    head[ENG_N_ERR], head[ENG_W_ERR] = err_xs.shape
    head[ENG_N_TOT], head[ENG_W_TOT] = tot_xs.shape
    head[ENG_N_OUT], head[ENG_N_PTS] = out_vals.shape
    head[ENG_N_GRID] = grid.size
    head[ENG_N_RULES] = rule_err.size
    parts = [head]
    at = ENG_HEADER
    for k, b in enumerate(blocks):
        flat = np.ascontiguousarray(b, dtype=np.float64).reshape(-1)
        head[ENG_ERR_XS + k] = at
        parts.append(flat)
        at += flat.size
    return np.concatenate(parts)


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
def exact_centroid_into(
    level: np.ndarray, e: np.ndarray, fa: np.ndarray, fb: np.ndarray, cuts: np.ndarray
) -> tuple[float, float]:
    """``exact_centroid`` for the packed engine ``e``; fa, fb (n_out,), cuts scratch.

    The same pieces in the same order, so the same bits; sets that are 0 on
    an interval and intervals where every scaled set is 0 are skipped (they
    add exact zeros and no crossing). ``cuts`` needs 2 + n_out (n_out - 1) / 2
    entries. (A test entry point: it allocates the one scratch vector of
    :func:`exact_centroid_at`.)
    """
    n_out = level.size
    ws = np.empty(3 * n_out + cuts.size)
    ws[:n_out] = level
    return exact_centroid_at(ws, 0, e, n_out, 2 * n_out, 3 * n_out)


@njit(cache=True, error_model="numpy")
def _raise_envelope(
    g0: float, g1: float, f0: float, f1: float, t0: float, t1: float
) -> tuple[float, float]:  # fmt: skip
    """(g0, g1) raised to one scaled set's values at t0 and t1 of an interval on which it
    runs linearly from f0 to f1: the max of the aggregation, one set at a time."""
    df = f1 - f0
    v0 = f0 + t0 * df
    v1 = f0 + t1 * df
    if v0 > g0:
        g0 = v0
    if v1 > g1:
        g1 = v1
    return g0, g1


@njit(cache=True, error_model="numpy")
def _trapezoid(
    t0: float, t1: float, g0: float, g1: float, a: float, ba: float
) -> tuple[float, float]:  # fmt: skip
    """Area and moment about 0 of the piece [a + t0 ba, a + t1 ba] of the aggregated set,
    linear from g0 to g1 there (the exact centroid's (32) one formula)."""
    x0 = a + t0 * ba
    x1 = a + t1 * ba
    return (
        0.5 * (x1 - x0) * (g0 + g1),
        (x1 - x0) / 6.0 * (x0 * (2.0 * g0 + g1) + x1 * (g0 + 2.0 * g1)),
    )


@njit(cache=True, error_model="numpy")
def _piece2(
    t0: float, t1: float, p0: float, r0: float, p1: float, r1: float, a: float, ba: float
) -> tuple[float, float]:
    """Area and moment of max(0, set 0, set 1) on the piece [t0, t1] of [a, a + ba]
    (set k runs from pk to rk): the general loop for two sets."""
    g0, g1 = _raise_envelope(0.0, 0.0, p0, r0, t0, t1)
    g0, g1 = _raise_envelope(g0, g1, p1, r1, t0, t1)
    return _trapezoid(t0, t1, g0, g1, a, ba)


@njit(cache=True, inline="always", error_model="numpy")
def exact_centroid_at(
    ws: np.ndarray, lo: int, e: np.ndarray, fao: int, fbo: int, co: int
) -> tuple[float, float]:
    """:func:`exact_centroid_into` with level, fa, fb and cuts in ws at offsets lo, fao, fbo, co.

    One array for all four (not four arguments that alias it): numba then
    keeps the loop's loads and stores in registers, about 25 % faster.

    An interval on which one scaled set is nonzero has no crossing: its one
    piece is summed directly, with the expressions of the general case (t0 = 0,
    t1 = 1), so the bits are the same.
    """
    n_out = int(e[ENG_N_OUT])
    n_pts = int(e[ENG_N_PTS])
    pts0 = int(e[ENG_OUT_PTS])
    vals0 = int(e[ENG_OUT_VALS])
    area = 0.0
    moment = 0.0
    for p in range(n_pts - 1):
        a = e[pts0 + p]
        b = e[pts0 + p + 1]
        if not b > a:
            continue
        # fa, fb hold only the sets not identically 0 on [a, b], in order: a
        # zero line crosses no other (all are >= 0) and never tops the max.
        # The first two stay in locals (p0, p1, r0, r1) and reach ws only when
        # a third comes: with triangular sets an interval rarely has more.
        na = 0
        p0 = 0.0
        r0 = 0.0
        p1 = 0.0
        r1 = 0.0
        for o in range(n_out):
            lv = ws[lo + o]
            if lv == 0.0:
                continue
            va = lv * e[vals0 + o * n_pts + p]
            vb = lv * e[vals0 + o * n_pts + p + 1]
            if va != 0.0 or vb != 0.0:
                if na == 0:
                    p0 = va
                    r0 = vb
                elif na == 1:
                    p1 = va
                    r1 = vb
                else:
                    if na == 2:
                        ws[fao] = p0
                        ws[fbo] = r0
                        ws[fao + 1] = p1
                        ws[fbo + 1] = r1
                    ws[fao + na] = va
                    ws[fbo + na] = vb
                na += 1
        if na == 0:
            continue
        ba = b - a
        if na == 1:  # the general piece with t0 = 0, t1 = 1 and one set
            g0, g1 = _raise_envelope(0.0, 0.0, p0, r0, 0.0, 1.0)
            da_, dm_ = _trapezoid(0.0, 1.0, g0, g1, a, ba)
            area += da_
            moment += dm_
            continue
        if na == 2:
            # the general case below for two sets: cuts [0, 1] and, if the
            # lines cross, t inserted where the insertion sort puts it
            da = p1 - p0
            db = r1 - r0
            if (da > 0.0 and db < 0.0) or (da < 0.0 and db > 0.0):
                t = da / (da - db)
                if 1.0 > t:
                    if 0.0 > t:
                        c0, c1, c2 = t, 0.0, 1.0
                    else:
                        c0, c1, c2 = 0.0, t, 1.0
                else:
                    c0, c1, c2 = 0.0, 1.0, t
                if c1 > c0:
                    da_, dm_ = _piece2(c0, c1, p0, r0, p1, r1, a, ba)
                    area += da_
                    moment += dm_
                if c2 > c1:
                    da_, dm_ = _piece2(c1, c2, p0, r0, p1, r1, a, ba)
                    area += da_
                    moment += dm_
            else:
                da_, dm_ = _piece2(0.0, 1.0, p0, r0, p1, r1, a, ba)
                area += da_
                moment += dm_
            continue
        ws[co + 0] = 0.0
        ws[co + 1] = 1.0
        nc = 2
        for o in range(na):
            for q in range(o + 1, na):
                da = ws[fao + q] - ws[fao + o]
                db = ws[fbo + q] - ws[fbo + o]
                if (da > 0.0 and db < 0.0) or (da < 0.0 and db > 0.0):
                    t = da / (da - db)
                    c = nc  # insertion sort: ws[co : co + nc] stays ordered
                    while c > 0 and ws[co + c - 1] > t:
                        ws[co + c] = ws[co + c - 1]
                        c -= 1
                    ws[co + c] = t
                    nc += 1
        for c in range(nc - 1):
            t0 = ws[co + c]
            t1 = ws[co + c + 1]
            if not t1 > t0:
                continue
            g0 = 0.0
            g1 = 0.0
            for o in range(na):
                g0, g1 = _raise_envelope(g0, g1, ws[fao + o], ws[fbo + o], t0, t1)
            da_, dm_ = _trapezoid(t0, t1, g0, g1, a, ba)
            area += da_
            moment += dm_
    return area, moment


@njit(cache=True, error_model="numpy")
def mamdani_into(x1: np.ndarray, x2: float, e: np.ndarray, out: np.ndarray, ws: np.ndarray) -> bool:
    """``mamdani`` on the packed engine ``e`` (layout ENG_*): crisp outputs into out (n,).

    False if no rule fires for some joint (out is then undefined). mu of the
    shared input x2 is taken once; per joint only the error sets are
    interpolated. Uses :func:`mamdani_scratch` entries of ws (without the
    n_grid entries of the grid envelope the grid centroid is summed point by
    point, slower, same result).
    """
    return mamdani_at(x1, 0, x1.size, x2, e, out, ws, 0)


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







