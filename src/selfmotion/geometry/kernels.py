"""Allocation-free distance kernels with witness points, and the distance block.

Every arm geometry the fast path handles is a *swept sphere*: a segment
[a, b] (world frame, m) dilated by a radius r (a sphere is a segment of
length 0, a capsule one of length 2 halfLength along its local z). The other
shape of a pair is a swept sphere, a box or a cylinder. With S the segment,

    d(S (+) B_r, C) = sd(S, C) - r                                     (K1)

exactly, also in penetration (the signed distance of a convex set dilated by
a ball is the set's signed distance minus the radius: sd is 1-Lipschitz), so
each pair reduces to the signed distance of a segment to a convex shape C:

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

Witness points and normal, for every pair: n is the unit normal from shape 1
towards shape 2, p1 on shape 1 and p2 on shape 2 with

    d = n . (p2 - p1),   p1 = x1 + r1 n,   p2 = x1 + (sd) n        (K2)

where x1 is the segment point at the minimum (for two swept spheres p2 =
x2 - r2 n). Apart, p1 and p2 are the closest points. In penetration, n is the
direction in which moving shape 2 (or shape 1 by -n) separates them fastest,
p1 is the deepest point of shape 1 into shape 2 and p2 = p1 + d n (for a
segment whose depth comes from an edge axis D x e_i, the point facing that
box edge). This is coal's convention (tests/geometry/test_kernels.py compares distance, normal
and witness points with coal.distance on random poses).

Non-unique witnesses (parallel segments, a segment parallel to a face): the
distance is exact, the witness points are one valid pair (tests check the
distance and that p1, p2 lie on the shapes at distance d).

Shapes (``KIND_*``) are read from a flat table, one row of ``TABLE_STRIDE``
floats per geometry: [kind, joint, R (9, row-major), t (3), s0, s1, s2], the
geometry's placement in its joint's frame and its sizes (swept: radius,
half-length; box: half-extents; cylinder: radius, half-length). Kernels index
flat arrays (a reshape view costs numba ~35 ns, see robot/chain.py).
"""

from __future__ import annotations

import numpy as np
from numba import njit

KIND_SWEPT = 0
KIND_BOX = 1
KIND_CYLINDER = 2

TABLE_STRIDE = 17  # [kind, joint, R 9, t 3, s0, s1, s2]
WORLD_STRIDE = 16  # [R 9, c 3, s0, s1, s2, kind]
FRAME_STRIDE = 12  # [R 9, p 3] per joint, joint 0 = the world
PAIR_STRIDE = 10  # [d, p1 3, p2 3, n 3]

# distance block header (flat float vector, see distance_block_into)
B_G = 0  # geometries
B_K = 1  # geometry pairs
B_B = 2  # groups (betas)
B_NJ = 3  # joints including the world
B_N = 4  # degrees of freedom
B_D_SAFE = 5
B_SCALE = 6
BLOCK_HEADER = 8

_PARALLEL = 1e-14
_T_TOL = 1e-14
# a segment-box distance below this (m) is taken for contact and resolved by the
# separating axes (the minimiser of g sits on the surface up to round-off)
_TOUCH = 1e-12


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


@njit(cache=True, inline="always", error_model="numpy")
def _local(w: np.ndarray, o: int, x: float, y: float, z: float) -> tuple[float, float, float]:
    """R^T (p - c) for the world shape at w[o:] (R row-major at o, c at o + 9)."""
    px, py, pz = x - w[o + 9], y - w[o + 10], z - w[o + 11]
    return (
        w[o] * px + w[o + 3] * py + w[o + 6] * pz,
        w[o + 1] * px + w[o + 4] * py + w[o + 7] * pz,
        w[o + 2] * px + w[o + 5] * py + w[o + 8] * pz,
    )


@njit(cache=True, inline="always", error_model="numpy")
def _world_dir(w: np.ndarray, o: int, x: float, y: float, z: float) -> tuple[float, float, float]:
    """R v for the world shape at w[o:]."""
    return (
        w[o] * x + w[o + 1] * y + w[o + 2] * z,
        w[o + 3] * x + w[o + 4] * y + w[o + 5] * z,
        w[o + 6] * x + w[o + 7] * y + w[o + 8] * z,
    )


@njit(cache=True, inline="always", error_model="numpy")
def _segment(w: np.ndarray, o: int) -> tuple[float, float, float, float, float, float]:
    """End points c -+ hl z of a swept shape (z = R e_z, hl = w[o + 13])."""
    hl = w[o + 13]
    zx, zy, zz = w[o + 2] * hl, w[o + 5] * hl, w[o + 8] * hl
    cx, cy, cz = w[o + 9], w[o + 10], w[o + 11]
    return cx - zx, cy - zy, cz - zz, cx + zx, cy + zy, cz + zz


@njit(cache=True, inline="always", error_model="numpy")
def swept_pair(w: np.ndarray, o1: int, o2: int, out: np.ndarray, oo: int) -> None:
    """Pair (swept shape at w[o1:], any shape at w[o2:]): out[oo:oo+10] = [d, p1, p2, n]
    (module docstring, (K1)-(K2))."""
    ax, ay, az, bx, by, bz = _segment(w, o1)
    r1 = w[o1 + 12]
    kind2 = int(w[o2 + 15])
    if kind2 == KIND_SWEPT:
        cx, cy, cz, ex, ey, ez = _segment(w, o2)
        s, t = segment_segment(ax, ay, az, bx, by, bz, cx, cy, cz, ex, ey, ez)
        x1 = ax + s * (bx - ax)
        y1 = ay + s * (by - ay)
        z1 = az + s * (bz - az)
        x2 = cx + t * (ex - cx)
        y2 = cy + t * (ey - cy)
        z2 = cz + t * (ez - cz)
        vx, vy, vz = x2 - x1, y2 - y1, z2 - z1
        dist = np.sqrt(vx * vx + vy * vy + vz * vz)
        if dist > 0.0:
            nx, ny, nz = vx / dist, vy / dist, vz / dist
        else:
            # the axes meet: take the common perpendicular, else any normal to the axis
            ux, uy, uz = bx - ax, by - ay, bz - az
            gx, gy, gz = ex - cx, ey - cy, ez - cz
            nx, ny, nz = uy * gz - uz * gy, uz * gx - ux * gz, ux * gy - uy * gx
            nn = np.sqrt(nx * nx + ny * ny + nz * nz)
            if nn == 0.0:
                nx, ny, nz = (uy, -ux, 0.0) if abs(ux) + abs(uy) > 0.0 else (1.0, 0.0, 0.0)
                nn = np.sqrt(nx * nx + ny * ny + nz * nz)
            nx, ny, nz = nx / nn, ny / nn, nz / nn
        r2 = w[o2 + 12]
        out[oo] = dist - r1 - r2
        out[oo + 1] = x1 + r1 * nx
        out[oo + 2] = y1 + r1 * ny
        out[oo + 3] = z1 + r1 * nz
        out[oo + 4] = x2 - r2 * nx
        out[oo + 5] = y2 - r2 * ny
        out[oo + 6] = z2 - r2 * nz
        out[oo + 7] = nx
        out[oo + 8] = ny
        out[oo + 9] = nz
        return
    # box or cylinder: work in its coordinates
    a0, a1, a2 = _local(w, o2, ax, ay, az)
    b0, b1, b2 = _local(w, o2, bx, by, bz)
    d0, d1, d2 = b0 - a0, b1 - a1, b2 - a2
    if kind2 == KIND_BOX:
        h0, h1, h2 = w[o2 + 12], w[o2 + 13], w[o2 + 14]
        t = segment_box_t(a0, a1, a2, d0, d1, d2, h0, h1, h2)
        px, py, pz = a0 + t * d0, a1 + t * d1, a2 + t * d2
        qx = min(max(px, -h0), h0)
        qy = min(max(py, -h1), h1)
        qz = min(max(pz, -h2), h2)
        vx, vy, vz = qx - px, qy - py, qz - pz
        dist = np.sqrt(vx * vx + vy * vy + vz * vz)
        rho = -1.0
        lx, ly, lz, axis = 1.0, 0.0, 0.0, 0
        if dist <= _TOUCH:
            # the segment enters the box (then t sits on its surface, dist ~ round-off)
            rho, lx, ly, lz, axis = segment_box_depth(a0, a1, a2, b0, b1, b2, h0, h1, h2)
        if rho < 0.0:
            sd = dist
            lx, ly, lz = vx / dist, vy / dist, vz / dist
        else:
            sd = -rho
            t = _deepest_t(a0, a1, a2, d0, d1, d2, h0, h1, h2, lx, ly, lz, axis)
    else:
        rad, hh = w[o2 + 12], w[o2 + 13]
        t = segment_cylinder_t(a0, a1, a2, d0, d1, d2, rad, hh)
        px, py, pz = a0 + t * d0, a1 + t * d1, a2 + t * d2
        sd, gx, gy, gz = point_cylinder(px, py, pz, rad, hh)
        lx, ly, lz = -gx, -gy, -gz
    nx, ny, nz = _world_dir(w, o2, lx, ly, lz)
    x1 = ax + t * (bx - ax)
    y1 = ay + t * (by - ay)
    z1 = az + t * (bz - az)
    out[oo] = sd - r1
    out[oo + 1] = x1 + r1 * nx
    out[oo + 2] = y1 + r1 * ny
    out[oo + 3] = z1 + r1 * nz
    out[oo + 4] = x1 + sd * nx
    out[oo + 5] = y1 + sd * ny
    out[oo + 6] = z1 + sd * nz
    out[oo + 7] = nx
    out[oo + 8] = ny
    out[oo + 9] = nz


@njit(cache=True, inline="always", error_model="numpy")
def pair_into(w: np.ndarray, o1: int, o2: int, out: np.ndarray, oo: int) -> None:
    """[d, p1, p2, n] of the pair (shape at w[o1:], shape at w[o2:]), either order;
    one of them must be a swept shape (the packer checks)."""
    if int(w[o1 + 15]) == KIND_SWEPT:
        swept_pair(w, o1, o2, out, oo)
        return
    swept_pair(w, o2, o1, out, oo)
    for r in range(3):  # swap the roles: p1 <-> p2, n -> -n
        tmp = out[oo + 1 + r]
        out[oo + 1 + r] = out[oo + 4 + r]
        out[oo + 4 + r] = tmp
        out[oo + 7 + r] = -out[oo + 7 + r]


@njit(cache=True, error_model="numpy")
def world_shapes_into(
    blk: np.ndarray, off: int, frames: np.ndarray, fo: int, w: np.ndarray, wo: int
) -> None:
    """World placement oMg = oMi[joint] * placement of every geometry of the block at
    blk[off:] into w[wo:] (WORLD_STRIDE per geometry); frames[fo:] holds the joints'
    world frames, FRAME_STRIDE per joint (joint 0 = the world)."""
    ng = int(blk[off + B_G])
    to = off + BLOCK_HEADER
    for g in range(ng):
        r = to + TABLE_STRIDE * g
        o = wo + WORLD_STRIDE * g
        f = fo + FRAME_STRIDE * int(blk[r + 1])
        for i in range(3):
            for j in range(3):
                w[o + 3 * i + j] = (
                    frames[f + 3 * i] * blk[r + 2 + j]
                    + frames[f + 3 * i + 1] * blk[r + 5 + j]
                    + frames[f + 3 * i + 2] * blk[r + 8 + j]
                )
            w[o + 9 + i] = frames[f + 9 + i] + (
                frames[f + 3 * i] * blk[r + 11]
                + frames[f + 3 * i + 1] * blk[r + 12]
                + frames[f + 3 * i + 2] * blk[r + 13]
            )
        w[o + 12] = blk[r + 14]
        w[o + 13] = blk[r + 15]
        w[o + 14] = blk[r + 16]
        w[o + 15] = blk[r]


@njit(cache=True, inline="always", error_model="numpy")
def block_offsets(blk: np.ndarray, off: int) -> tuple[int, int, int, int]:
    """(table, pairs, group starts, mask) offsets in blk of the block at blk[off:]."""
    ng, nk, nbg = int(blk[off + B_G]), int(blk[off + B_K]), int(blk[off + B_B])
    to = off + BLOCK_HEADER
    po = to + TABLE_STRIDE * ng
    so = po + 2 * nk
    mo = so + nbg + 1
    return to, po, so, mo


@njit(cache=True, error_model="numpy")
def block_size(ng: int, nk: int, nbg: int, nj: int, n: int) -> int:
    """Floats of a packed distance block."""
    return BLOCK_HEADER + TABLE_STRIDE * ng + 2 * nk + nbg + 1 + nj * n


@njit(cache=True, error_model="numpy")
def block_scratch_size(ng: int, nk: int, nbg: int) -> int:
    """Scratch floats distance_block_into uses: world shapes, pair results, best pairs."""
    return WORLD_STRIDE * ng + PAIR_STRIDE * nk + nbg


@njit(cache=True, inline="always", error_model="numpy")
def pair_gradient_row(
    jac6: np.ndarray,
    jo: int,
    n: int,
    mask: np.ndarray,
    mo: int,
    j1: int,
    j2: int,
    res: np.ndarray,
    ro: int,
    scale: float,
    grad: np.ndarray,
    row: int,
) -> None:
    """grad[row] = n^T (J_p2 - J_p1) / scale for the pair result res[ro:] = [d, p1, p2, n].

    jac6[jo:] (flat, 6 x n row-major) holds the world-frame joint Jacobian columns
    [v_O; w] (velocity of the point at the world origin, angular velocity), so
    n^T J_p col c = n . v_O + (p x n) . w over the columns c with
    mask[mo + n j + c] = 1 (the joints that move joint j's body); joint 0 is
    the world (J_p = 0). The one copy of the gradient of docs/obstacles.md (1).
    """
    p1x, p1y, p1z = res[ro + 1], res[ro + 2], res[ro + 3]
    p2x, p2y, p2z = res[ro + 4], res[ro + 5], res[ro + 6]
    nx, ny, nz = res[ro + 7], res[ro + 8], res[ro + 9]
    a1 = p1y * nz - p1z * ny
    b1 = p1z * nx - p1x * nz
    c1 = p1x * ny - p1y * nx
    a2 = p2y * nz - p2z * ny
    b2 = p2z * nx - p2x * nz
    c2 = p2x * ny - p2y * nx
    for c in range(n):
        lin = nx * jac6[jo + c] + ny * jac6[jo + n + c] + nz * jac6[jo + 2 * n + c]
        wx, wy, wz = jac6[jo + 3 * n + c], jac6[jo + 4 * n + c], jac6[jo + 5 * n + c]
        g2 = lin + a2 * wx + b2 * wy + c2 * wz
        g1 = lin + a1 * wx + b1 * wy + c1 * wz
        grad[row, c] = (mask[mo + n * j2 + c] * g2 - mask[mo + n * j1 + c] * g1) / scale


@njit(cache=True, error_model="numpy")
def pair_distances_into(
    blk: np.ndarray, off: int, frames: np.ndarray, fo: int, ws: np.ndarray, wo: int
) -> None:
    """Every pair of the block at blk[off:]: world shapes at ws[wo:], then
    PAIR_STRIDE floats [d, p1, p2, n] per pair after them."""
    ng, nk = int(blk[off + B_G]), int(blk[off + B_K])
    world_shapes_into(blk, off, frames, fo, ws, wo)
    _, po, _, _ = block_offsets(blk, off)
    ro = wo + WORLD_STRIDE * ng
    for k in range(nk):
        a = int(blk[po + 2 * k])
        b = int(blk[po + 2 * k + 1])
        pair_into(ws, wo + WORLD_STRIDE * a, wo + WORLD_STRIDE * b, ws, ro + PAIR_STRIDE * k)


@njit(cache=True, error_model="numpy")
def distance_block_into(
    blk: np.ndarray,
    off: int,
    frames: np.ndarray,
    fo: int,
    jac6: np.ndarray,
    jo: int,
    beta: np.ndarray,
    grad: np.ndarray,
    row: int,
    ws: np.ndarray,
    wo: int,
) -> None:
    """beta_k = (d_k - d_safe) / scale and its gradient for every group k of the block
    (docs/obstacles.md section 2): d_k is the smallest distance over the group's
    geometry pairs (contiguous, starts in the block), the gradient is
    :func:`pair_gradient_row` at that pair. Scratch ws[wo:] (block_scratch_size):
    world shapes, the pairs' [d, p1, p2, n], then each group's minimising pair.
    """
    ng, nk, nbg = int(blk[off + B_G]), int(blk[off + B_K]), int(blk[off + B_B])
    n = int(blk[off + B_N])
    d_safe, scale = blk[off + B_D_SAFE], blk[off + B_SCALE]
    pair_distances_into(blk, off, frames, fo, ws, wo)
    _, po, so, mo = block_offsets(blk, off)
    ro = wo + WORLD_STRIDE * ng
    bo = ro + PAIR_STRIDE * nk
    to = off + BLOCK_HEADER
    for g in range(nbg):
        start, stop = int(blk[so + g]), int(blk[so + g + 1])
        best = start
        for k in range(start + 1, stop):
            if ws[ro + PAIR_STRIDE * k] < ws[ro + PAIR_STRIDE * best]:
                best = k
        ws[bo + g] = best
        beta[row + g] = (ws[ro + PAIR_STRIDE * best] - d_safe) / scale
        a = int(blk[po + 2 * best])
        b = int(blk[po + 2 * best + 1])
        j1 = int(blk[to + TABLE_STRIDE * a + 1])
        j2 = int(blk[to + TABLE_STRIDE * b + 1])
        pair_gradient_row(
            jac6, jo, n, blk, mo, j1, j2, ws, ro + PAIR_STRIDE * best, scale, grad, row + g
        )


@njit(cache=True, error_model="numpy")
def chain_frames_to_block(
    chain_ws: np.ndarray, n: int, frames: np.ndarray, fo: int, jac6: np.ndarray, jo: int
) -> None:
    """The world frames (FRAME_STRIDE per joint, joint 0 = identity) and the joint
    Jacobian columns [v_O = o x z; w = z] (flat 6 x n) from the frames that
    robot.chain.chain_frames_into leaves at the head of chain_ws (joint i + 1 =
    chain frame i)."""
    for i in range(FRAME_STRIDE):
        frames[fo + i] = 0.0
    frames[fo] = 1.0
    frames[fo + 4] = 1.0
    frames[fo + 8] = 1.0
    for i in range(n):
        f = fo + FRAME_STRIDE * (i + 1)
        for r in range(9):
            frames[f + r] = chain_ws[9 * i + r]
        po, zo = 9 * n + 3 * i, 12 * n + 3 * i
        ox, oy, oz = chain_ws[po], chain_ws[po + 1], chain_ws[po + 2]
        frames[f + 9] = ox
        frames[f + 10] = oy
        frames[f + 11] = oz
        zx, zy, zz = chain_ws[zo], chain_ws[zo + 1], chain_ws[zo + 2]
        jac6[jo + i] = oy * zz - oz * zy
        jac6[jo + n + i] = oz * zx - ox * zz
        jac6[jo + 2 * n + i] = ox * zy - oy * zx
        jac6[jo + 3 * n + i] = zx
        jac6[jo + 4 * n + i] = zy
        jac6[jo + 5 * n + i] = zz
