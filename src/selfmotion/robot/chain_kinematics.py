"""The allocation-free joint frames and kinematics of a SerialChain, for the control step.

``chain_frames_into`` leaves the per-joint frames at q at the head of a
``ws`` vector of ``chain_workspace_size(n)`` (layout below),
``chain_kinematics_from_frames`` reads x (1), J (2) and the joint axes from
them, ``chain_kinematics_into`` does both. x, J and the axes are bit for bit
those of selfmotion.robot.chain_reference.chain_kinematics; the model terms
that reuse the frames are in selfmotion.robot.chain_dynamics.

Joint kinds (ChainArrays[11]): a revolute joint turns its frame by q about
the axis (Rodrigues); a prismatic joint (kind 1) leaves the rotation and
moves the origin by q z_i (m), so its Jacobian column is z_i and its entry in
``axes`` (the angular Jacobian column) is zero. An all-revolute chain runs
the same floating-point operations as before the kinds existed.
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.jit import njit
from selfmotion.robot.chain import ChainArrays

__all__ = [
    "FRAMES_PER_JOINT",
    "chain_frames_into",
    "chain_kinematics_from_frames",
    "chain_kinematics_into",
    "chain_workspace_size",
]

# ----------------------------------------------------------------------------
# Allocation-free kernels for the control step.
#
# The kernels below write their outputs into arguments and take their scratch
# from a float64 vector ``ws`` (at least ``chain_workspace_size(n)`` long),
# so they make no heap allocation (tests.alloc). They share a forward pass:
# ``chain_frames_into`` (and ``chain_kinematics_into``, which calls it)
# leaves the per-joint frames at q at the head of ws, row-major,
#
#   ws[0      : 9 n ]  rot (n, 3, 3)  world rotation of joint frame i
#   ws[9 n    : 12 n]  pos (n, 3)     origin o_i of joint frame i
#   ws[12 n   : 15 n]  z   (n, 3)     world joint axis z_i
#   ws[15 n   : 18 n]  com (n, 3)     world centre of mass c_i of body i
#   ws[18 n   : 27 n]  ic  (n, 3, 3)  inertia of body i about c_i, world axes
#
# (FRAMES_PER_JOINT = 27 entries per joint), and every ``*_from_frames``
# kernel reads them there and uses ws[27 n:] as its own scratch, leaving the
# frames intact. So at one q: call chain_kinematics_into (or
# chain_frames_into) once, then any number of chain_inverse_dynamics_/
# chain_mass_/chain_bias_from_frames (robot.chain_dynamics) at that q, with the same ws. The
# ``*_into`` forms recompute the frames first (for a new q, e.g. a plant
# substep). Their results equal those of chain_kinematics / chain_dynamics
# to round-off (tests/robot/test_chain.py); x, J and the axes are the same
# floating-point operations in the same order, so bit for bit. The O(n)
# and CRBA kernels allow FMA contraction (fastmath={"contract"}, nothing
# else); the frames do not, to stay bit-identical to chain_frames.
#
# The kernels index ws flat (ws[9 n + 3 i + r]) rather than through
# ``ws[a:b].reshape(...)`` views: each view costs numba about 35 ns of
# reference counting and layout checks, which made the first version of
# these kernels (views throughout) no faster than chain_dynamics; flat
# indexing is about 10 times faster on the same arithmetic. Like the step's
# other kernels (selfmotion.core), these do not check the length of ws: numba
# does not bounds-check, so a ws shorter than chain_workspace_size(n) is
# silently overrun. (A length test that raises cost about 37 % of the
# four-kernel step time in an interleaved A/B, so the caller owns it.)
# ----------------------------------------------------------------------------

FRAMES_PER_JOINT = 27


@njit(cache=True, error_model="numpy")
def chain_workspace_size(n: int) -> int:
    """Length of ``ws`` the allocation-free chain kernels need for n joints."""
    return FRAMES_PER_JOINT * n + 6 * n + 32


@njit(cache=True, inline="always", error_model="numpy")
def _cr(
    ax: float, ay: float, az: float, bx: float, by: float, bz: float
) -> tuple[float, float, float]:
    """a x b on scalars (no array temporaries)."""
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@njit(cache=True, inline="always", error_model="numpy")
def _mvf(ws: np.ndarray, o: int, x: float, y: float, z: float) -> tuple[float, float, float]:
    """The row-major 3 x 3 matrix ws[o : o + 9] times the vector (x, y, z)."""
    return (
        ws[o] * x + ws[o + 1] * y + ws[o + 2] * z,
        ws[o + 3] * x + ws[o + 4] * y + ws[o + 5] * z,
        ws[o + 6] * x + ws[o + 7] * y + ws[o + 8] * z,
    )


@njit(cache=True, inline="always", error_model="numpy")
def chain_frames_into(chain: ChainArrays, q: np.ndarray, ws: np.ndarray) -> None:
    """The per-joint frames at q into ws[:27 n] (layout above); ws[27 n : 27 n + 18] is scratch.

    The operations of chain_frames (and, for c_i, of chain_dynamics) in their
    order, so rot, pos, z and c are the same bits; I_i = R_i I R_i^T is formed
    from its upper triangle, so it is exactly symmetric.
    """
    _frames_into(chain[0], chain[1], chain[2], chain[4], chain[5], chain[11], q, ws)


# A function of its own, not inlined: inlined, it made up half of the compile time of
# every variant of the real-time step (8.6 of 16.4 s) and of the compiled loop, and it
# takes the six arrays it reads rather than the chain tuple, which a call would pass
# whole (the step is 1-3 % slower than with it inlined, paired A/B, docs/simulation.md).
@njit(cache=True, error_model="numpy")
def _frames_into(
    prot: np.ndarray, ppos: np.ndarray, axis: np.ndarray, com: np.ndarray,
    inertia: np.ndarray, kind: np.ndarray, q: np.ndarray, ws: np.ndarray,
) -> None:  # fmt: skip
    """:func:`chain_frames_into` on the chain arrays it reads (kind: 1 for a prismatic joint)."""
    n = q.size
    p0, z0, c0, i0 = 9 * n, 12 * n, 15 * n, 18 * n
    rf = FRAMES_PER_JOINT * n  # R_parent P_i (3 x 3), then the joint rotation at rf + 9
    rj = rf + 9
    for i in range(n):
        ro = 9 * i  # this joint's rotation
        po = p0 + 3 * i
        if i == 0:
            for r in range(3):
                ws[po + r] = ppos[0, r]
                for s in range(3):
                    ws[rf + 3 * r + s] = prot[0, r, s]
        else:
            pr = ro - 9  # the parent's rotation
            for r in range(3):
                t = (
                    ws[pr + 3 * r] * ppos[i, 0]
                    + ws[pr + 3 * r + 1] * ppos[i, 1]
                    + ws[pr + 3 * r + 2] * ppos[i, 2]
                )
                ws[po + r] = ws[po - 3 + r] + t
            for r in range(3):
                for s in range(3):
                    ws[rf + 3 * r + s] = (
                        ws[pr + 3 * r] * prot[i, 0, s]
                        + ws[pr + 3 * r + 1] * prot[i, 1, s]
                        + ws[pr + 3 * r + 2] * prot[i, 2, s]
                    )
        zx, zy, zz = _mvf(ws, rf, axis[i, 0], axis[i, 1], axis[i, 2])
        ws[z0 + 3 * i] = zx
        ws[z0 + 3 * i + 1] = zy
        ws[z0 + 3 * i + 2] = zz
        if kind[i] != 0.0:  # prismatic: the rotation is rf, the origin slides along z_i
            for r in range(9):
                ws[ro + r] = ws[rf + r]
            ws[po] += q[i] * zx
            ws[po + 1] += q[i] * zy
            ws[po + 2] += q[i] * zz
            _body_terms(com, inertia, ws, i, ro, po, c0 + 3 * i, i0 + 9 * i, rf)
            continue
        # Rodrigues, as _axis_rotation
        angle = q[i]
        c = np.cos(angle)
        s_ = np.sin(angle)
        v = 1.0 - c
        x, y, z = axis[i, 0], axis[i, 1], axis[i, 2]
        ws[rj] = c + x * x * v
        ws[rj + 1] = x * y * v - z * s_
        ws[rj + 2] = x * z * v + y * s_
        ws[rj + 3] = y * x * v + z * s_
        ws[rj + 4] = c + y * y * v
        ws[rj + 5] = y * z * v - x * s_
        ws[rj + 6] = z * x * v - y * s_
        ws[rj + 7] = z * y * v + x * s_
        ws[rj + 8] = c + z * z * v
        for r in range(3):
            for s in range(3):
                ws[ro + 3 * r + s] = (
                    ws[rf + 3 * r] * ws[rj + s]
                    + ws[rf + 3 * r + 1] * ws[rj + 3 + s]
                    + ws[rf + 3 * r + 2] * ws[rj + 6 + s]
                )
        _body_terms(com, inertia, ws, i, ro, po, c0 + 3 * i, i0 + 9 * i, rf)


@njit(cache=True, inline="always", error_model="numpy")
def _body_terms(
    com: np.ndarray,
    inertia: np.ndarray,
    ws: np.ndarray,
    i: int,
    ro: int,
    po: int,
    co: int,
    io: int,
    rf: int,
) -> None:
    """Body i's centre of mass and inertia in world axes, from its frame at ws[ro], ws[po];
    ws[rf : rf + 9] is scratch (R I)."""
    for r in range(3):
        t = (
            ws[ro + 3 * r] * com[i, 0]
            + ws[ro + 3 * r + 1] * com[i, 1]
            + ws[ro + 3 * r + 2] * com[i, 2]
        )
        ws[co + r] = t + ws[po + r]
    for r in range(3):
        for s in range(3):
            ws[rf + 3 * r + s] = (
                ws[ro + 3 * r] * inertia[i, 0, s]
                + ws[ro + 3 * r + 1] * inertia[i, 1, s]
                + ws[ro + 3 * r + 2] * inertia[i, 2, s]
            )
    for r in range(3):  # R I R^T is symmetric: the upper triangle, mirrored
        for s in range(r, 3):
            t = (
                ws[rf + 3 * r] * ws[ro + 3 * s]
                + ws[rf + 3 * r + 1] * ws[ro + 3 * s + 1]
                + ws[rf + 3 * r + 2] * ws[ro + 3 * s + 2]
            )
            ws[io + 3 * r + s] = t
            ws[io + 3 * s + r] = t


@njit(cache=True, inline="always", error_model="numpy")
def chain_kinematics_from_frames(
    chain: ChainArrays, x: np.ndarray, jac: np.ndarray, axes: np.ndarray, ws: np.ndarray
) -> None:
    """x (3,), J (3, n) and the axes (3, n) of chain_kinematics, from the frames in ws."""
    n = chain[3].size
    k = chain[8]
    ee = chain[10]
    ro = 9 * k
    pk = 9 * n + 3 * k
    for r in range(3):
        t = ws[ro + 3 * r] * ee[0] + ws[ro + 3 * r + 1] * ee[1] + ws[ro + 3 * r + 2] * ee[2]
        x[r] = t + ws[pk + r]
    kind = chain[11]
    for j in range(n):
        if j <= k and kind[j] != 0.0:  # prismatic: J_j = z_j, no angular column
            zo = 12 * n + 3 * j
            for r in range(3):
                jac[r, j] = ws[zo + r]
                axes[r, j] = 0.0
        elif j <= k:
            po = 9 * n + 3 * j
            zo = 12 * n + 3 * j
            cx, cy, cz = _cr(
                ws[zo],
                ws[zo + 1],
                ws[zo + 2],
                x[0] - ws[po],
                x[1] - ws[po + 1],
                x[2] - ws[po + 2],
            )
            jac[0, j] = cx
            jac[1, j] = cy
            jac[2, j] = cz
            for r in range(3):
                axes[r, j] = ws[zo + r]
        else:
            for r in range(3):
                jac[r, j] = 0.0
                axes[r, j] = 0.0


@njit(cache=True, inline="always", error_model="numpy")
def chain_kinematics_into(
    chain: ChainArrays,
    q: np.ndarray,
    x: np.ndarray,
    jac: np.ndarray,
    axes: np.ndarray,
    ws: np.ndarray,
) -> None:
    """chain_kinematics into x, jac, axes; leaves the frames at q in ws for the dynamics."""
    chain_frames_into(chain, q, ws)
    chain_kinematics_from_frames(chain, x, jac, axes, ws)
