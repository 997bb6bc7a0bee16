"""The exact centroid of the aggregated output set, on the packed engine (32).

:func:`exact_centroid_at` / :func:`exact_centroid_into`: (integral of mu,
integral of w mu) for mu(w) = max_o level_o mu_o(w), the output sets scaled
(multiplied) by their rule levels and aggregated by max.
Between consecutive breakpoints of the output sets each scaled set is a
line and the envelope changes only where two of them cross, so the
integrals are sums of trapezoids (:func:`_trapezoid`), exact; the crisp
output is their ratio. The same pieces in the same order as the allocating
``tests.reference_kernels.exact_centroid``, so the same bits. The engine
layout (``ENG_*``) is selfmotion.fuzzy.packed's; the inference that calls it
is selfmotion.fuzzy.compiled.mamdani_at.
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.jit import njit
from selfmotion.fuzzy.packed import ENG_N_OUT, ENG_N_PTS, ENG_OUT_PTS, ENG_OUT_VALS

__all__ = ["exact_centroid_at", "exact_centroid_into"]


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
