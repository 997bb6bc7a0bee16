"""Distance, witness points and normal of one pair of shapes, allocation-free.

Every arm geometry the fast path handles is a *swept sphere*: a segment
[a, b] (world frame, m) dilated by a radius r (a sphere is a segment of
length 0, a capsule one of length 2 halfLength along its local z). The other
shape of a pair is a swept sphere, a box or a cylinder. With S the segment,

    d(S (+) B_r, C) = sd(S, C) - r                                     (K1)

exactly, also in penetration (the signed distance of a convex set dilated by
a ball is the set's signed distance minus the radius: sd is 1-Lipschitz), so
each pair reduces to the signed distance of a segment to a convex shape C
(selfmotion.geometry.primitives, which gives each of those distances).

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

World shapes (``KIND_*``) are rows of ``WORLD_STRIDE`` floats, [R (9,
row-major), c (3), s0, s1, s2, kind]: the shape's world placement and its
sizes (swept: radius, half-length; box: half-extents; cylinder: radius,
half-length); a pair's result is ``PAIR_STRIDE`` floats [d, p1, p2, n].
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.jit import njit
from selfmotion.geometry.primitives import (
    _deepest_t,
    point_cylinder,
    segment_box_depth,
    segment_box_t,
    segment_cylinder_t,
    segment_segment,
)

__all__ = [
    "KIND_BOX",
    "KIND_CYLINDER",
    "KIND_SWEPT",
    "PAIR_STRIDE",
    "WORLD_STRIDE",
    "pair_into",
    "swept_pair",
]

KIND_SWEPT = 0
KIND_BOX = 1
KIND_CYLINDER = 2

WORLD_STRIDE = 16  # [R 9, c 3, s0, s1, s2, kind]
PAIR_STRIDE = 10  # [d, p1 3, p2 3, n 3]

# a segment-box distance below this (m) is taken for contact and resolved by the
# separating axes (the minimiser of g sits on the surface up to round-off)
_TOUCH = 1e-12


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
