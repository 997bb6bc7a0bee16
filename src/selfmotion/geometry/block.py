"""The distance block: the packed geometry of a distance subtask and its kernels.

One flat float64 vector per obstacle or self-collision subtask (packed by
selfmotion.geometry.distance): a header (``B_*``, ``BLOCK_HEADER`` floats),
the geometry table, the geometry pairs (two table rows each), the start of
each group's pairs (one beta per group), and the joint mask (which joints
move each joint's body). :func:`distance_block_into` evaluates it at the
joints' world frames: every pair's distance (selfmotion.geometry.pairs), per
group the smallest, beta_k = (d_k - d_safe) / scale, and its gradient row
(:func:`pair_gradient_row`, docs/obstacles.md (1)).

Shapes (``KIND_*``) are read from a flat table, one row of ``TABLE_STRIDE``
floats per geometry: [kind, joint, R (9, row-major), t (3), s0, s1, s2], the
geometry's placement in its joint's frame and its sizes (swept: radius,
half-length; box: half-extents; cylinder: radius, half-length). Kernels index
flat arrays (a reshape view costs numba ~35 ns, see robot/chain_kinematics.py).
Joint frames are ``FRAME_STRIDE`` floats [R (9), p (3)] per joint, joint 0
the world; :func:`chain_frames_to_block` forms them, and the joint Jacobian
columns, from the frames of robot.chain_kinematics.chain_frames_into.
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.jit import njit
from selfmotion.geometry.pairs import PAIR_STRIDE, WORLD_STRIDE, pair_into

__all__ = [
    "BLOCK_HEADER",
    "B_B",
    "B_D_SAFE",
    "B_G",
    "B_K",
    "B_N",
    "B_NJ",
    "B_SCALE",
    "FRAME_STRIDE",
    "TABLE_STRIDE",
    "block_offsets",
    "block_scratch_size",
    "block_size",
    "chain_frames_to_block",
    "distance_block_into",
    "pair_distances_into",
    "pair_gradient_row",
    "world_shapes_into",
]

TABLE_STRIDE = 17  # [kind, joint, R 9, t 3, s0, s1, s2]
FRAME_STRIDE = 12  # [R 9, p 3] per joint, joint 0 = the world

# distance block header (flat float vector, see distance_block_into)
B_G = 0  # geometries
B_K = 1  # geometry pairs
B_B = 2  # groups (betas)
B_NJ = 3  # joints including the world
B_N = 4  # degrees of freedom
B_D_SAFE = 5
B_SCALE = 6
BLOCK_HEADER = 8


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
    robot.chain_kinematics.chain_frames_into leaves at the head of chain_ws
    (joint i + 1 = chain frame i)."""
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
