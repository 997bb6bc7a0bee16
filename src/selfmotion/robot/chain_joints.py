"""The model terms of a SerialChain with prismatic joints (allocation-free, from the frames).

selfmotion.robot.chain_dynamics calls these instead of its revolute-only
recursions when the chain has a prismatic joint (ChainArrays[11]), so an
all-revolute arm runs exactly the code it ran before. Same quantities, same
Christoffel Vm, same ``ws`` layout (selfmotion.robot.chain_kinematics); what
a prismatic joint i (unit axis z_i, coordinate q_i in m) changes:

* it turns nothing: w_i = w_{i-1}, wr_i = wr_{i-1}, al_i = al_{i-1};
* its origin slides along z_i, so the reference acceleration of o_i gains
  qdd_r_i z_i + qd_r_i (w_{i-1} x z_i) + qd_i (wr_{i-1} x z_i): the first two
  from d/dt of its own column z_i, the third because o_i moves relative to
  body i-1 at qd_i z_i, which the columns z_j x (o_i - o_j) of the revolute
  joints before it see (sum_j qd_r_j z_j x qd_i z_i = wr_{i-1} x qd_i z_i);
* its generalised force is z_i . F_i (the force, not the moment, of the
  bodies it carries), its column of M the momentum of a unit slide: linear
  (sum_{k>=i} m_k) z_i, angular about o_i (sum m_k r_k) x z_i.

Tested against Pinocchio (tests/robot/test_robot_kinds.py: FK, J, M, the
non-linear effects and M qdd_r + C(q, qd) qd_r + G with C Pinocchio's
computeCoriolisMatrix) to 1e-10. Units m, rad, kg, N m, N.
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.jit import njit
from selfmotion.robot.chain_kinematics import FRAMES_PER_JOINT, _cr, _mvf

__all__ = ["has_prismatic", "mixed_crba", "mixed_recursive_dynamics"]


@njit(cache=True, inline="always", error_model="numpy")
def has_prismatic(kind: np.ndarray) -> bool:
    """Whether any joint of the chain is prismatic (kind code != 0)."""
    for k in kind:
        if k != 0.0:
            return True
    return False


@njit(cache=True, fastmath={"contract"}, error_model="numpy")
def mixed_recursive_dynamics(
    mass: np.ndarray,
    armature: np.ndarray,
    gravity: np.ndarray,
    kind: np.ndarray,
    qd: np.ndarray,
    qd_r: np.ndarray,
    qdd_r: np.ndarray,
    with_acc: bool,
    out: np.ndarray,
    ws: np.ndarray,
) -> None:
    """chain_dynamics._recursive_dynamics for chains with prismatic joints (module docstring)."""
    n = mass.size
    p0, z0, c0, i0 = 9 * n, 12 * n, 15 * n, 18 * n
    f0 = FRAMES_PER_JOINT * n
    n0 = f0 + 3 * n
    wx = wy = wz = 0.0
    rx = ry = rz = 0.0
    lx = ly = lz = 0.0
    ax, ay, az = -gravity[0], -gravity[1], -gravity[2]
    for i in range(n):
        po = p0 + 3 * i
        zo = z0 + 3 * i
        zx, zy, zz = ws[zo], ws[zo + 1], ws[zo + 2]
        if i > 0:
            dx = ws[po] - ws[po - 3]
            dy = ws[po + 1] - ws[po - 2]
            dz = ws[po + 2] - ws[po - 1]
            px, py, pz = _cr(lx, ly, lz, dx, dy, dz)
            ux, uy, uz = _cr(wx, wy, wz, dx, dy, dz)
            sx, sy, sz = _cr(rx, ry, rz, ux, uy, uz)
            ax += px + sx
            ay += py + sy
            az += pz + sz
        ex, ey, ez = _cr(wx, wy, wz, zx, zy, zz)
        qr = qd_r[i]
        qv = qd[i]
        if kind[i] != 0.0:
            gx, gy, gz = _cr(rx, ry, rz, zx, zy, zz)
            ax += qr * ex + qv * gx
            ay += qr * ey + qv * gy
            az += qr * ez + qv * gz
            if with_acc:
                qa = qdd_r[i]
                ax += qa * zx
                ay += qa * zy
                az += qa * zz
        else:
            lx += qr * ex
            ly += qr * ey
            lz += qr * ez
            if with_acc:
                qa = qdd_r[i]
                lx += qa * zx
                ly += qa * zy
                lz += qa * zz
            wx += qv * zx
            wy += qv * zy
            wz += qv * zz
            rx += qr * zx
            ry += qr * zy
            rz += qr * zz
        co = c0 + 3 * i
        dx = ws[co] - ws[po]
        dy = ws[co + 1] - ws[po + 1]
        dz = ws[co + 2] - ws[po + 2]
        px, py, pz = _cr(lx, ly, lz, dx, dy, dz)
        ux, uy, uz = _cr(wx, wy, wz, dx, dy, dz)
        sx, sy, sz = _cr(rx, ry, rz, ux, uy, uz)
        mi = mass[i]
        fo = f0 + 3 * i
        ws[fo] = mi * (ax + px + sx)
        ws[fo + 1] = mi * (ay + py + sy)
        ws[fo + 2] = mi * (az + pz + sz)
        io = i0 + 9 * i
        mo = n0 + 3 * i
        if with_acc:
            hx, hy, hz = _mvf(ws, io, rx, ry, rz)
            gx, gy, gz = _mvf(ws, io, wx, wy, wz)
            ux, uy, uz = _cr(wx, wy, wz, rx, ry, rz)
            px, py, pz = _mvf(ws, io, lx - 0.5 * ux, ly - 0.5 * uy, lz - 0.5 * uz)
            sx, sy, sz = _cr(wx, wy, wz, hx, hy, hz)
            tx, ty, tz = _cr(gx, gy, gz, rx, ry, rz)
            ws[mo] = px + 0.5 * (sx - tx)
            ws[mo + 1] = py + 0.5 * (sy - ty)
            ws[mo + 2] = pz + 0.5 * (sz - tz)
        else:
            gx, gy, gz = _mvf(ws, io, wx, wy, wz)
            px, py, pz = _mvf(ws, io, lx, ly, lz)
            sx, sy, sz = _cr(wx, wy, wz, gx, gy, gz)
            ws[mo] = px + sx
            ws[mo + 1] = py + sy
            ws[mo + 2] = pz + sz
    fx = fy = fz = 0.0
    nx = ny = nz = 0.0
    for j in range(n - 1, -1, -1):
        po = p0 + 3 * j
        if j < n - 1:
            dx = ws[po + 3] - ws[po]
            dy = ws[po + 4] - ws[po + 1]
            dz = ws[po + 5] - ws[po + 2]
            px, py, pz = _cr(dx, dy, dz, fx, fy, fz)
            nx += px
            ny += py
            nz += pz
        co = c0 + 3 * j
        fo = f0 + 3 * j
        mo = n0 + 3 * j
        dx = ws[co] - ws[po]
        dy = ws[co + 1] - ws[po + 1]
        dz = ws[co + 2] - ws[po + 2]
        px, py, pz = _cr(dx, dy, dz, ws[fo], ws[fo + 1], ws[fo + 2])
        nx += px + ws[mo]
        ny += py + ws[mo + 1]
        nz += pz + ws[mo + 2]
        fx += ws[fo]
        fy += ws[fo + 1]
        fz += ws[fo + 2]
        zo = z0 + 3 * j
        if kind[j] != 0.0:
            tau = ws[zo] * fx + ws[zo + 1] * fy + ws[zo + 2] * fz
        else:
            tau = ws[zo] * nx + ws[zo + 1] * ny + ws[zo + 2] * nz
        if with_acc:
            tau += armature[j] * qdd_r[j]
        out[j] = tau


@njit(cache=True, fastmath={"contract"}, error_model="numpy")
def mixed_crba(
    body_mass: np.ndarray, armature: np.ndarray, kind: np.ndarray, mass: np.ndarray, ws: np.ndarray
) -> None:
    """chain_dynamics._crba for chains with prismatic joints (module docstring)."""
    n = body_mass.size
    p0, z0, c0, i0 = 9 * n, 12 * n, 15 * n, 18 * n
    for b in range(n):
        pb = p0 + 3 * b
        zb = z0 + 3 * b
        zx, zy, zz = ws[zb], ws[zb + 1], ws[zb + 2]
        obx, oby, obz = ws[pb], ws[pb + 1], ws[pb + 2]
        slide = kind[b] != 0.0
        ux = uy = uz = 0.0
        hx = hy = hz = 0.0
        msum = 0.0
        for i in range(b, n):
            mi = body_mass[i]
            co = c0 + 3 * i
            rx = ws[co] - obx
            ry = ws[co + 1] - oby
            rz = ws[co + 2] - obz
            if not slide:
                vx, vy, vz = _cr(zx, zy, zz, rx, ry, rz)
                sx, sy, sz = _cr(rx, ry, rz, vx, vy, vz)
                ix, iy, iz = _mvf(ws, i0 + 9 * i, zx, zy, zz)
                ux += ix + mi * sx
                uy += iy + mi * sy
                uz += iz + mi * sz
            hx += mi * rx
            hy += mi * ry
            hz += mi * rz
            msum += mi
        if slide:
            px, py, pz = msum * zx, msum * zy, msum * zz
            ux, uy, uz = _cr(hx, hy, hz, zx, zy, zz)
        else:
            px, py, pz = _cr(zx, zy, zz, hx, hy, hz)
        if slide:
            mass[b, b] = zx * px + zy * py + zz * pz + armature[b]
        else:
            mass[b, b] = zx * ux + zy * uy + zz * uz + armature[b]
        for a in range(b):
            pa = p0 + 3 * a
            za = z0 + 3 * a
            if kind[a] != 0.0:
                v = ws[za] * px + ws[za + 1] * py + ws[za + 2] * pz
            else:
                sx, sy, sz = _cr(obx - ws[pa], oby - ws[pa + 1], obz - ws[pa + 2], px, py, pz)
                v = ws[za] * (ux + sx) + ws[za + 1] * (uy + sy) + ws[za + 2] * (uz + sz)
            mass[a, b] = v
            mass[b, a] = v
