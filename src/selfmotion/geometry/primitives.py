"""Signed distance of a segment to a convex shape, allocation-free: the distance primitives.

Each pair of the distance kernels (selfmotion.geometry.pairs, (K1)) reduces
to the signed distance of a segment S = [A, B] (m) to a convex shape C: a
swept sphere, a box or a cylinder, C in its own coordinates. These kernels
compute it:

* **segment-segment** (C a swept sphere: sd(S, S2 (+) B_r2) = |c1 - c2| - r2):
  closest points of two segments by the clamped 2 x 2 normal equations
  (s, t), with t re-solved for the clamped s and s re-clamped for a clamped t;
  a (nearly) parallel pair (a e - b^2 <= 1e-14 a e) takes s = 0 and the
  optimal t, which is a minimiser because every s is then. Exact.
* **segment-box, apart**: in box coordinates g(t) = dist^2(A + t D, box)
  = sum_i max(0, |A_i + t D_i| - h_i)^2 is a convex piecewise quadratic in t
  with at most 6 breakpoints (|A_i + t D_i| = h_i). The breakpoints bracket
  the zero of the monotone g'(t); on the bracket g' is affine and its zero is
  t = sum_active (s_i h_i - A_i) D_i / sum_active D_i^2. Exact (closed form,
  no iteration, no sorting).
* **segment-box, penetrating** (g = 0 somewhere: the segment enters the
  box): the penetration depth of the segment, by the separating axis
  theorem over the box's 3 face normals and the 3 products D x e_i. The
  Minkowski difference of a segment and a box is a polytope whose facet
  normals are exactly these axes, so the smallest overlap is the exact
  translational depth rho; sd = -rho. Exact.
* **segment-cylinder**: f(t) = sd(A + t D, cylinder), the signed point-
  cylinder distance (closed form: radial and axial excess), is convex in t;
  its minimum over [0, 1] is found by safeguarded regula falsi (Illinois) on
  the monotone f'(t), to |t| < 1e-14. Apart this is the exact segment-cylinder
  distance. In penetration, -min_t f(t) is the depth of the segment's deepest
  point, a lower bound of the translational depth: **exact whenever the
  capsule's axis segment stays outside the cylinder** (every contact and
  every penetration shallower than the capsule radius), otherwise a
  documented under-estimate of the depth with the exact sign (d < 0 exactly
  when the shapes overlap, and d is continuous through 0).

The witness points and the normal of a pair are formed from these in
selfmotion.geometry.pairs ((K2)).
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.jit import njit

__all__ = [
    "point_cylinder",
    "segment_box_depth",
    "segment_box_t",
    "segment_cylinder_t",
    "segment_segment",
]

_PARALLEL = 1e-14
_T_TOL = 1e-14


@njit(cache=True, inline="always", error_model="numpy")
def _clamp01(x: float) -> float:
    return 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)


@njit(cache=True, error_model="numpy")
def segment_segment(
    ax: float,
    ay: float,
    az: float,
    bx: float,
    by: float,
    bz: float,
    cx: float,
    cy: float,
    cz: float,
    ex: float,
    ey: float,
    ez: float,
) -> tuple[float, float]:
    """(s, t) of the closest points a + s (b - a), c + t (e - c) of two segments (module
    docstring); a segment of length 0 is a point."""  # fmt: skip
    d1x, d1y, d1z = bx - ax, by - ay, bz - az
    d2x, d2y, d2z = ex - cx, ey - cy, ez - cz
    rx, ry, rz = ax - cx, ay - cy, az - cz
    a = d1x * d1x + d1y * d1y + d1z * d1z
    e = d2x * d2x + d2y * d2y + d2z * d2z
    f = d2x * rx + d2y * ry + d2z * rz
    if a <= 1e-30 and e <= 1e-30:
        return 0.0, 0.0
    if a <= 1e-30:
        return 0.0, _clamp01(f / e)
    c = d1x * rx + d1y * ry + d1z * rz
    if e <= 1e-30:
        return _clamp01(-c / a), 0.0
    b = d1x * d2x + d1y * d2y + d1z * d2z
    denom = a * e - b * b
    s = _clamp01((b * f - c * e) / denom) if denom > _PARALLEL * a * e else 0.0
    t = (b * s + f) / e
    if t < 0.0:
        t = 0.0
        s = _clamp01(-c / a)
    elif t > 1.0:
        t = 1.0
        s = _clamp01((b - c) / a)
    return s, t


@njit(cache=True, inline="always", error_model="numpy")
def _box_gp(
    a0: float,
    a1: float,
    a2: float,
    d0: float,
    d1: float,
    d2: float,
    h0: float,
    h1: float,
    h2: float,
    t: float,
) -> float:
    """g'(t) / 2 for g(t) = dist^2(A + t D, box of half-extents h)."""  # fmt: skip
    s = 0.0
    x = a0 + t * d0
    if x > h0:
        s += (x - h0) * d0
    elif x < -h0:
        s += (x + h0) * d0
    x = a1 + t * d1
    if x > h1:
        s += (x - h1) * d1
    elif x < -h1:
        s += (x + h1) * d1
    x = a2 + t * d2
    if x > h2:
        s += (x - h2) * d2
    elif x < -h2:
        s += (x + h2) * d2
    return s


@njit(cache=True, inline="always", error_model="numpy")
def _bracket(t: float, lo: float, hi: float, g: float) -> tuple[float, float]:
    if lo < t < hi:
        if g < 0.0:
            return t, hi
        return lo, t
    return lo, hi


@njit(cache=True, error_model="numpy")
def segment_box_t(
    a0: float,
    a1: float,
    a2: float,
    d0: float,
    d1: float,
    d2: float,
    h0: float,
    h1: float,
    h2: float,
) -> float:
    """argmin over t in [0, 1] of dist(A + t D, box), box coordinates (module docstring)."""
    if _box_gp(a0, a1, a2, d0, d1, d2, h0, h1, h2, 0.0) >= 0.0:
        return 0.0
    if _box_gp(a0, a1, a2, d0, d1, d2, h0, h1, h2, 1.0) <= 0.0:
        return 1.0
    lo, hi = 0.0, 1.0
    for i in range(3):
        ai = a0 if i == 0 else (a1 if i == 1 else a2)
        di = d0 if i == 0 else (d1 if i == 1 else d2)
        hi_ = h0 if i == 0 else (h1 if i == 1 else h2)
        if di != 0.0:
            for sgn in (1.0, -1.0):
                tb = (sgn * hi_ - ai) / di
                if lo < tb < hi:
                    lo, hi = _bracket(tb, lo, hi, _box_gp(a0, a1, a2, d0, d1, d2, h0, h1, h2, tb))
    mid = 0.5 * (lo + hi)
    num = 0.0
    den = 0.0
    for i in range(3):
        ai = a0 if i == 0 else (a1 if i == 1 else a2)
        di = d0 if i == 0 else (d1 if i == 1 else d2)
        hi_ = h0 if i == 0 else (h1 if i == 1 else h2)
        x = ai + mid * di
        if x > hi_:
            num += (hi_ - ai) * di
            den += di * di
        elif x < -hi_:
            num += (-hi_ - ai) * di
            den += di * di
    if den <= 0.0:
        return mid  # inside the box or g constant on the bracket
    t = num / den
    return lo if t < lo else (hi if t > hi else t)


@njit(cache=True, inline="always", error_model="numpy")
def _sat_axis(
    ux: float,
    uy: float,
    uz: float,
    axis: int,
    a0: float,
    a1: float,
    a2: float,
    b0: float,
    b1: float,
    b2: float,
    h0: float,
    h1: float,
    h2: float,
    best: float,
    nx: float,
    ny: float,
    nz: float,
    which: int,
) -> tuple[float, float, float, float, int]:
    """Overlap of the segment [A, B] and the box along the unit axis u (both signs);
    keeps the smaller of (best, n, which) and the new one (which = axis)."""  # fmt: skip
    ext = h0 * abs(ux) + h1 * abs(uy) + h2 * abs(uz)
    pa = ux * a0 + uy * a1 + uz * a2
    pb = ux * b0 + uy * b1 + uz * b2
    smax = pa if pa > pb else pb
    smin = pb if pa > pb else pa
    plus = smax + ext  # move the segment along -u by this to separate
    minus = ext - smin  # ... along +u
    if plus < best:
        best, nx, ny, nz, which = plus, ux, uy, uz, axis
    if minus < best:
        best, nx, ny, nz, which = minus, -ux, -uy, -uz, axis
    return best, nx, ny, nz, which


@njit(cache=True, error_model="numpy")
def segment_box_depth(
    a0: float,
    a1: float,
    a2: float,
    b0: float,
    b1: float,
    b2: float,
    h0: float,
    h1: float,
    h2: float,
) -> tuple[float, float, float, float, int]:
    """(rho, n, axis) in box coordinates: penetration depth of the segment [A, B] into
    the box, the unit normal n (from the segment towards the box) by the separating
    axis theorem (module docstring), and which axis gave it (0-2: the face normal
    e_i, 3-5: D x e_(axis-3))."""  # fmt: skip
    best, nx, ny, nz, w = np.inf, 1.0, 0.0, 0.0, 0
    best, nx, ny, nz, w = _sat_axis(
        1.0, 0.0, 0.0, 0, a0, a1, a2, b0, b1, b2, h0, h1, h2, best, nx, ny, nz, w
    )
    best, nx, ny, nz, w = _sat_axis(
        0.0, 1.0, 0.0, 1, a0, a1, a2, b0, b1, b2, h0, h1, h2, best, nx, ny, nz, w
    )
    best, nx, ny, nz, w = _sat_axis(
        0.0, 0.0, 1.0, 2, a0, a1, a2, b0, b1, b2, h0, h1, h2, best, nx, ny, nz, w
    )
    d0, d1, d2 = b0 - a0, b1 - a1, b2 - a2
    dd = d0 * d0 + d1 * d1 + d2 * d2
    for i in range(3):
        # D x e_i
        if i == 0:
            ux, uy, uz = 0.0, d2, -d1
        elif i == 1:
            ux, uy, uz = -d2, 0.0, d0
        else:
            ux, uy, uz = d1, -d0, 0.0
        nn = ux * ux + uy * uy + uz * uz
        if nn > 1e-20 * dd and nn > 0.0:
            inv = 1.0 / np.sqrt(nn)
            best, nx, ny, nz, w = _sat_axis(
                ux * inv, uy * inv, uz * inv, 3 + i, a0, a1, a2, b0, b1, b2, h0, h1, h2,
                best, nx, ny, nz, w,
            )  # fmt: skip
    return best, nx, ny, nz, w


@njit(cache=True, error_model="numpy")
def _deepest_t(
    a0: float,
    a1: float,
    a2: float,
    d0: float,
    d1: float,
    d2: float,
    h0: float,
    h1: float,
    h2: float,
    nx: float,
    ny: float,
    nz: float,
    axis: int,
) -> float:
    """The segment parameter of the deepest point along n of a penetrating segment.

    A face axis: the end point deeper along n (the middle if the segment lies
    parallel to the face: then every point of it is as deep). An edge axis
    D x e_i (n is normal to the segment, so all its points are as deep along
    n): the point facing the box edge along e_i that is the box's support in
    -n, i.e. the closest points of the segment and that edge, as coal reports.
    """  # fmt: skip
    if axis < 3:
        pa = nx * a0 + ny * a1 + nz * a2
        pb = pa + nx * d0 + ny * d1 + nz * d2
        if abs(pa - pb) <= 1e-12 * (abs(pa) + abs(pb) + 1e-300):
            return 0.5
        return 0.0 if pa > pb else 1.0
    i = axis - 3
    # the edge: x_j = -h_j sign(n_j) for j != i, x_i from -h_i to h_i
    e0 = -h0 if nx > 0.0 else h0
    e1 = -h1 if ny > 0.0 else h1
    e2 = -h2 if nz > 0.0 else h2
    if i == 0:
        s, _ = segment_segment(a0, a1, a2, a0 + d0, a1 + d1, a2 + d2, -h0, e1, e2, h0, e1, e2)
    elif i == 1:
        s, _ = segment_segment(a0, a1, a2, a0 + d0, a1 + d1, a2 + d2, e0, -h1, e2, e0, h1, e2)
    else:
        s, _ = segment_segment(a0, a1, a2, a0 + d0, a1 + d1, a2 + d2, e0, e1, -h2, e0, e1, h2)
    return s


@njit(cache=True, inline="always", error_model="numpy")
def point_cylinder(
    x: float, y: float, z: float, rad: float, hh: float
) -> tuple[float, float, float, float]:
    """(sd, grad sd) of the point (x, y, z) to the cylinder |z| <= hh, x^2 + y^2 <= rad^2
    (signed: negative inside; grad is the unit outward direction)."""
    rxy = np.sqrt(x * x + y * y)
    if rxy > 0.0:
        ux, uy = x / rxy, y / rxy
    else:
        ux, uy = 1.0, 0.0  # on the axis: any radial direction
    er = rxy - rad
    sz = 1.0 if z >= 0.0 else -1.0
    ez = abs(z) - hh
    if er > 0.0 and ez > 0.0:
        dist = np.sqrt(er * er + ez * ez)
        return dist, er / dist * ux, er / dist * uy, ez / dist * sz
    if er >= ez:
        return er, ux, uy, 0.0
    return ez, 0.0, 0.0, sz


@njit(cache=True, error_model="numpy")
def segment_cylinder_t(
    a0: float, a1: float, a2: float, d0: float, d1: float, d2: float, rad: float, hh: float
) -> float:
    """argmin over t in [0, 1] of sd(A + t D, cylinder), cylinder coordinates: regula
    falsi (Illinois) on the monotone derivative, bisection when it stalls."""

    def fp(t: float) -> float:
        _, gx, gy, gz = point_cylinder(a0 + t * d0, a1 + t * d1, a2 + t * d2, rad, hh)
        return gx * d0 + gy * d1 + gz * d2

    glo = fp(0.0)
    if glo >= 0.0:
        return 0.0
    ghi = fp(1.0)
    if ghi <= 0.0:
        return 1.0
    lo, hi = 0.0, 1.0
    side = 0
    for it in range(200):
        width = hi - lo
        if width < _T_TOL:
            break
        t = (lo * ghi - hi * glo) / (ghi - glo)
        if not (lo < t < hi) or it % 4 == 3:
            t = 0.5 * (lo + hi)  # a bisection every 4 steps bounds the iterations
        g = fp(t)
        if g == 0.0:
            return t
        if g < 0.0:
            lo, glo = t, g
            if side == -1:
                ghi *= 0.5
            side = -1
        else:
            hi, ghi = t, g
            if side == 1:
                glo *= 0.5
            side = 1
    # g' jumps at kinks: return the better end of the final bracket
    return 0.5 * (lo + hi)
