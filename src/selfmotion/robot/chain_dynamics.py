"""The allocation-free model terms of a SerialChain, for the control step and the plant.

From the joint frames that selfmotion.robot.chain_kinematics.chain_frames_into
leaves in ``ws`` (the ``*_from_frames`` forms), or recomputing them at a new
q first (the ``*_into`` forms, e.g. for a plant substep):

* ``chain_inverse_dynamics_*``: M qdd_r + Vm(q, qd) qd_r + G, the model terms
  of the torque law (41), by an O(n) recursion that never forms Vm;
* ``chain_bias_*``: Vm(q, qd) qd + G, Pinocchio's non-linear effects;
* ``chain_mass_*``: M(q) (3), composite rigid body (CRBA).

Vm is the Christoffel-symbol Coriolis matrix of (3) (the one Pinocchio's
computeCoriolisMatrix returns), Vm = sum_i m_i Jv_i^T dJv_i + Jw_i^T (I_i
dJw_i + B_i Jw_i), B_i = (S(w_i) I_i - S(I_i w_i) - I_i S(w_i)) / 2
(selfmotion.robot.chain_reference, whose chain_dynamics these equal to
round-off). The O(n) and CRBA kernels allow FMA contraction
(fastmath={"contract"}, nothing else). Units m, rad, kg, N m.

A chain with a prismatic joint (ChainArrays[11]) runs the recursions of
selfmotion.robot.chain_joints instead; an all-revolute chain runs the
revolute-only ones below, unchanged.
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.jit import njit
from selfmotion.robot.chain import ChainArrays
from selfmotion.robot.chain_joints import has_prismatic, mixed_crba, mixed_recursive_dynamics
from selfmotion.robot.chain_kinematics import FRAMES_PER_JOINT, _cr, _mvf, chain_frames_into

__all__ = [
    "chain_bias_from_frames",
    "chain_bias_into",
    "chain_inverse_dynamics_from_frames",
    "chain_inverse_dynamics_into",
    "chain_mass_from_frames",
    "chain_mass_into",
    "revolute_bias_from_frames",
    "revolute_inverse_dynamics_from_frames",
    "revolute_mass_from_frames",
    "revolute_mass_into",
]


@njit(cache=True, fastmath={"contract"}, error_model="numpy")
def _recursive_dynamics(
    mass: np.ndarray,
    armature: np.ndarray,
    gravity: np.ndarray,
    qd: np.ndarray,
    qd_r: np.ndarray,
    qdd_r: np.ndarray,
    with_acc: bool,
    out: np.ndarray,
    ws: np.ndarray,
) -> None:
    """out = M qdd_r + Vm(q, qd) qd_r + G, from the frames; with_acc False: the bias, out =
    Vm(q, qd) qd + G (qd_r must then be qd, qdd_r is not read).

    Vm is the Christoffel matrix of the module docstring, Vm = sum_i m_i
    Jv_i^T dJv_i + Jw_i^T (I_i dJw_i + B_i Jw_i), so out = sum_i Jv_i^T f_i +
    Jw_i^T n_i + armature qdd_r with, for body i,

      f_i = m_i (Jv_i qdd_r + dJv_i qd_r - g),
      n_i = I_i (Jw_i qdd_r + dJw_i qd_r) + B_i wr_i,  wr_i = Jw_i qd_r,
      B_i wr_i = (w_i x I_i wr_i - (I_i w_i) x wr_i - I_i (w_i x wr_i)) / 2.

    Forward pass (Slotine-Li style, w the actual, wr the reference angular
    velocity): since dz_j/dt = w_j x z_j and the velocity of a point p of
    body i relative to o_j is w_i x (p - o_j) summed over the joints between,
    the reference angular acceleration al_i = Jw_i qdd_r + dJw_i qd_r obeys
    al_i = al_{i-1} + qdd_r_i z_i + qd_r_i (w_{i-1} x z_i), and the reference
    linear acceleration of a point p of body i, Jv_i(p) qdd_r + dJv_i(p) qd_r,
    is affine in p: a(p') = a(p) + al_i x d + wr_i x (w_i x d), d = p' - p.
    So a(o_{i+1}) follows from a(o_i) (o_{i+1} is fixed in body i, and joint
    i+1 adds nothing at its own origin), a(c_i) from a(o_i), starting from
    a(o_0) = -g for gravity. Backward pass: with F_j = sum_{i>=j} f_i and
    N_j = sum_{i>=j} (c_i - o_j) x f_i + n_i (moment about o_j),
    tau_j = z_j . N_j + armature_j qdd_r_j, since Jv_i column j is
    z_j x (c_i - o_j) and Jw_i column j is z_j (j <= i).

    Scratch: ws[27 n : 33 n] holds f_i (3 i + r) and n_i (3 n + 3 i + r).

    It takes the three chain arrays it reads (chain[3], chain[6], chain[7]), not
    the chain tuple: numba passes and reference-counts every array of a
    tuple argument at a call, about 10 arrays here, ~0.1 us a call.
    """
    n = mass.size
    p0, z0, c0, i0 = 9 * n, 12 * n, 15 * n, 18 * n
    f0 = FRAMES_PER_JOINT * n
    n0 = f0 + 3 * n
    wx = wy = wz = 0.0  # w_i: actual angular velocity
    rx = ry = rz = 0.0  # wr_i: reference angular velocity
    lx = ly = lz = 0.0  # al_i: reference angular acceleration
    ax, ay, az = -gravity[0], -gravity[1], -gravity[2]  # a(o_i)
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
        # joint i: w_{i-1} x z_i is the rate of change of z_i
        ex, ey, ez = _cr(wx, wy, wz, zx, zy, zz)
        qr = qd_r[i]
        lx += qr * ex
        ly += qr * ey
        lz += qr * ez
        if with_acc:
            qa = qdd_r[i]
            lx += qa * zx
            ly += qa * zy
            lz += qa * zz
        qv = qd[i]
        wx += qv * zx
        wy += qv * zy
        wz += qv * zz
        rx += qr * zx
        ry += qr * zy
        rz += qr * zz
        # reference acceleration of the centre of mass, and the body's force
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
            # moment: I (al - (w x wr) / 2) + (w x I wr - (I w) x wr) / 2
            hx, hy, hz = _mvf(ws, io, rx, ry, rz)  # I wr
            gx, gy, gz = _mvf(ws, io, wx, wy, wz)  # I w
            ux, uy, uz = _cr(wx, wy, wz, rx, ry, rz)  # w x wr
            px, py, pz = _mvf(ws, io, lx - 0.5 * ux, ly - 0.5 * uy, lz - 0.5 * uz)
            sx, sy, sz = _cr(wx, wy, wz, hx, hy, hz)  # w x I wr
            tx, ty, tz = _cr(gx, gy, gz, rx, ry, rz)  # (I w) x wr
            ws[mo] = px + 0.5 * (sx - tx)
            ws[mo + 1] = py + 0.5 * (sy - ty)
            ws[mo + 2] = pz + 0.5 * (sz - tz)
        else:
            # bias, wr = w: B w = w x I w, so the moment is I al + w x I w
            gx, gy, gz = _mvf(ws, io, wx, wy, wz)  # I w
            px, py, pz = _mvf(ws, io, lx, ly, lz)
            sx, sy, sz = _cr(wx, wy, wz, gx, gy, gz)
            ws[mo] = px + sx
            ws[mo + 1] = py + sy
            ws[mo + 2] = pz + sz
    # backward pass: F, and N about o_j
    fx = fy = fz = 0.0
    nx = ny = nz = 0.0
    for j in range(n - 1, -1, -1):
        po = p0 + 3 * j
        if j < n - 1:  # carry N from o_{j+1} to o_j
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
        tau = ws[zo] * nx + ws[zo + 1] * ny + ws[zo + 2] * nz
        if with_acc:
            tau += armature[j] * qdd_r[j]
        out[j] = tau


@njit(cache=True, inline="always", error_model="numpy")
def _dynamics(
    chain: ChainArrays,
    qd: np.ndarray,
    qd_r: np.ndarray,
    qdd_r: np.ndarray,
    with_acc: bool,
    out: np.ndarray,
    ws: np.ndarray,
) -> None:
    """The recursion for this chain's joint kinds (module docstring)."""
    if has_prismatic(chain[11]):
        # bool(): one compile for both values of the flag (see _revolute_dynamics)
        mixed_recursive_dynamics(
            chain[3], chain[6], chain[7], chain[11], qd, qd_r, qdd_r, bool(with_acc), out, ws
        )
    else:
        _revolute_dynamics(chain, qd, qd_r, qdd_r, with_acc, out, ws)


@njit(cache=True, inline="always", error_model="numpy")
def _revolute_dynamics(
    chain: ChainArrays,
    qd: np.ndarray,
    qd_r: np.ndarray,
    qdd_r: np.ndarray,
    with_acc: bool,
    out: np.ndarray,
    ws: np.ndarray,
) -> None:
    """The recursion of an all-revolute chain."""
    # bool() makes the flag a plain boolean: a literal True or False would have numba
    # compile the recursion twice (once for each constant) for the same code
    _recursive_dynamics(chain[3], chain[6], chain[7], qd, qd_r, qdd_r, bool(with_acc), out, ws)


@njit(cache=True, inline="always", error_model="numpy")
def chain_inverse_dynamics_from_frames(
    chain: ChainArrays,
    qd: np.ndarray,
    qd_r: np.ndarray,
    qdd_r: np.ndarray,
    out: np.ndarray,
    ws: np.ndarray,
) -> None:
    """out = M(q) qdd_r + Vm(q, qd) qd_r + G(q) in O(n), q the one of the frames in ws."""
    _dynamics(chain, qd, qd_r, qdd_r, True, out, ws)


@njit(cache=True, error_model="numpy")
def chain_inverse_dynamics_into(
    chain: ChainArrays,
    q: np.ndarray,
    qd: np.ndarray,
    qd_r: np.ndarray,
    qdd_r: np.ndarray,
    out: np.ndarray,
    ws: np.ndarray,
) -> None:
    """out = M(q) qdd_r + Vm(q, qd) qd_r + G(q) (Christoffel Vm) in O(n); frames left in ws."""
    chain_frames_into(chain, q, ws)
    _dynamics(chain, qd, qd_r, qdd_r, True, out, ws)


@njit(cache=True, inline="always", error_model="numpy")
def chain_bias_from_frames(
    chain: ChainArrays, qd: np.ndarray, out: np.ndarray, ws: np.ndarray
) -> None:
    """out = Vm(q, qd) qd + G(q) (Pinocchio's non-linear effects), from the frames in ws."""
    _dynamics(chain, qd, qd, qd, False, out, ws)


@njit(cache=True, error_model="numpy")
def chain_bias_into(
    chain: ChainArrays, q: np.ndarray, qd: np.ndarray, out: np.ndarray, ws: np.ndarray
) -> None:
    """out = Vm(q, qd) qd + G(q) in O(n); frames left in ws."""
    chain_frames_into(chain, q, ws)
    _dynamics(chain, qd, qd, qd, False, out, ws)


@njit(cache=True, inline="always", error_model="numpy")
def chain_mass_from_frames(chain: ChainArrays, mass: np.ndarray, ws: np.ndarray) -> None:
    """M(q) (3), both triangles, from the frames in ws; O(n^2), no scratch (:func:`_crba`)."""
    if has_prismatic(chain[11]):
        mixed_crba(chain[3], chain[6], chain[11], mass, ws)
    else:
        _crba(chain[3], chain[6], mass, ws)


@njit(cache=True, fastmath={"contract"}, error_model="numpy")
def _crba(body_mass: np.ndarray, armature: np.ndarray, mass: np.ndarray, ws: np.ndarray) -> None:
    """M(q) (3), both triangles, from the frames in ws; O(n^2), no scratch.

    Composite-rigid-body form: a unit rate of joint b moves the bodies i >= b
    with angular velocity z_b and centre-of-mass velocity z_b x r_i,
    r_i = c_i - o_b. Their angular momentum about o_b is
    u_b = sum_{i>=b} I_i z_b + m_i r_i x (z_b x r_i), their linear momentum
    p_b = z_b x sum_{i>=b} m_i r_i, and for a <= b
    M[a, b] = z_a . (u_b + (o_b - o_a) x p_b) (the momentum's moment about
    o_a along z_a), plus the rotor inertia on the diagonal. Lever arms are
    taken from o_b, not from the world origin, to keep round-off small.
    It takes the two chain arrays it reads (body masses, rotor inertias), not
    the chain tuple, which numba would pass and reference-count whole.
    """
    n = body_mass.size
    p0, z0, c0, i0 = 9 * n, 12 * n, 15 * n, 18 * n
    for b in range(n):
        pb = p0 + 3 * b
        zb = z0 + 3 * b
        zx, zy, zz = ws[zb], ws[zb + 1], ws[zb + 2]
        obx, oby, obz = ws[pb], ws[pb + 1], ws[pb + 2]
        ux = uy = uz = 0.0
        hx = hy = hz = 0.0  # sum m_i r_i
        for i in range(b, n):
            mi = body_mass[i]
            co = c0 + 3 * i
            rx = ws[co] - obx
            ry = ws[co + 1] - oby
            rz = ws[co + 2] - obz
            vx, vy, vz = _cr(zx, zy, zz, rx, ry, rz)
            sx, sy, sz = _cr(rx, ry, rz, vx, vy, vz)
            ix, iy, iz = _mvf(ws, i0 + 9 * i, zx, zy, zz)
            ux += ix + mi * sx
            uy += iy + mi * sy
            uz += iz + mi * sz
            hx += mi * rx
            hy += mi * ry
            hz += mi * rz
        px, py, pz = _cr(zx, zy, zz, hx, hy, hz)
        mass[b, b] = zx * ux + zy * uy + zz * uz + armature[b]
        for a in range(b):
            pa = p0 + 3 * a
            za = z0 + 3 * a
            sx, sy, sz = _cr(obx - ws[pa], oby - ws[pa + 1], obz - ws[pa + 2], px, py, pz)
            v = ws[za] * (ux + sx) + ws[za + 1] * (uy + sy) + ws[za + 2] * (uz + sz)
            mass[a, b] = v
            mass[b, a] = v


@njit(cache=True, error_model="numpy")
def chain_mass_into(chain: ChainArrays, q: np.ndarray, mass: np.ndarray, ws: np.ndarray) -> None:
    """M(q) (3) into mass (n, n); frames left in ws."""
    chain_frames_into(chain, q, ws)
    chain_mass_from_frames(chain, mass, ws)


# The same terms for a chain known to have no prismatic joint (a compile-time
# fact, control.variants): they skip the kind test, so code compiled for an
# all-revolute arm holds no mixed recursion. On such a chain they run exactly
# the operations of the general functions above.
@njit(cache=True, inline="always", error_model="numpy")
def revolute_inverse_dynamics_from_frames(
    chain: ChainArrays,
    qd: np.ndarray,
    qd_r: np.ndarray,
    qdd_r: np.ndarray,
    out: np.ndarray,
    ws: np.ndarray,
) -> None:
    """:func:`chain_inverse_dynamics_from_frames` of an all-revolute chain."""
    _revolute_dynamics(chain, qd, qd_r, qdd_r, True, out, ws)


@njit(cache=True, inline="always", error_model="numpy")
def revolute_bias_from_frames(
    chain: ChainArrays, qd: np.ndarray, out: np.ndarray, ws: np.ndarray
) -> None:
    """:func:`chain_bias_from_frames` of an all-revolute chain."""
    _revolute_dynamics(chain, qd, qd, qd, False, out, ws)


@njit(cache=True, inline="always", error_model="numpy")
def revolute_mass_from_frames(chain: ChainArrays, mass: np.ndarray, ws: np.ndarray) -> None:
    """:func:`chain_mass_from_frames` of an all-revolute chain."""
    _crba(chain[3], chain[6], mass, ws)


@njit(cache=True, error_model="numpy")
def revolute_mass_into(
    chain: ChainArrays, q: np.ndarray, mass: np.ndarray, ws: np.ndarray
) -> None:
    """:func:`chain_mass_into` of an all-revolute chain."""
    chain_frames_into(chain, q, ws)
    _crba(chain[3], chain[6], mass, ws)
