"""The allocating chain kernels: kinematics and full dynamics of a SerialChain.

Quantities (world frame, units m, rad, kg, N m):

* x = f(q) (1), the position Jacobian J (2) with columns z_j x (p - o_j), and
  the joint axes z_j (zero for joints that do not move the end effector);
* M(q) (3) = sum_i m_i Jv_i^T Jv_i + Jw_i^T I_i Jw_i + diag(rotor inertia),
  Jv_i the Jacobian of body i's centre of mass, Jw_i its angular Jacobian,
  I_i its inertia about the centre of mass in world axes;
* G(q) (3) = -sum_i Jv_i^T m_i g;
* Vm(q, qd) (3), the Christoffel-symbol Coriolis matrix (the one Pinocchio's
  computeCoriolisMatrix returns; Mdot - 2 Vm is skew-symmetric):
  Vm = sum_i m_i Jv_i^T dJv_i + Jw_i^T (I_i dJw_i + B_i Jw_i),
  B_i = (S(w_i) I_i - S(I_i w_i) - I_i S(w_i)) / 2,
  with w_i body i's angular velocity and S(a) b = a x b. The translational
  term is Christoffel because Jv_i is the Jacobian of a map; B_i is the
  rotational body's Coriolis factor, with B_i w_i = w_i x I_i w_i.

``chain_kinematics`` and ``chain_dynamics`` return new arrays (full M, Vm,
G); ``chain_frames`` the world frames of the joints. They are the reference
the allocation-free kernels of selfmotion.robot.chain_kinematics and
selfmotion.robot.chain_dynamics are tested against (x, J and the axes bit for
bit, M, Vm, G to round-off), and are tested against Pinocchio themselves
(tests/robot/test_chain.py). ``chain_frames`` and ``chain_kinematics``
handle prismatic joints (ChainArrays[11]); ``chain_dynamics`` is the
revolute-only reference (a chain with a prismatic joint is tested against
Pinocchio directly, tests/robot/test_robot_kinds.py).
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.jit import njit
from selfmotion.robot.chain import ChainArrays

__all__ = ["chain_dynamics", "chain_frames", "chain_kinematics"]


@njit(cache=True, error_model="numpy")
def _axis_rotation(u: np.ndarray, angle: float, r: np.ndarray) -> None:
    """Rodrigues: r = the rotation by ``angle`` (rad) about the unit axis u."""
    c = np.cos(angle)
    s = np.sin(angle)
    v = 1.0 - c
    x, y, z = u[0], u[1], u[2]
    r[0, 0] = c + x * x * v
    r[0, 1] = x * y * v - z * s
    r[0, 2] = x * z * v + y * s
    r[1, 0] = y * x * v + z * s
    r[1, 1] = c + y * y * v
    r[1, 2] = y * z * v - x * s
    r[2, 0] = z * x * v - y * s
    r[2, 1] = z * y * v + x * s
    r[2, 2] = c + z * z * v


@njit(cache=True, error_model="numpy")
def _matmul3(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    for r in range(3):
        for c in range(3):
            out[r, c] = a[r, 0] * b[0, c] + a[r, 1] * b[1, c] + a[r, 2] * b[2, c]


@njit(cache=True, error_model="numpy")
def _matvec3(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    for r in range(3):
        out[r] = a[r, 0] * b[0] + a[r, 1] * b[1] + a[r, 2] * b[2]


@njit(cache=True, error_model="numpy")
def _cross(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True, error_model="numpy")
def chain_frames(chain: ChainArrays, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World rotation (n, 3, 3), origin o_i (n, 3) and axis z_i (n, 3) of every joint frame."""
    prot, ppos, axis = chain[0], chain[1], chain[2]
    n = q.size
    rot = np.empty((n, 3, 3))
    pos = np.empty((n, 3))
    z = np.empty((n, 3))
    r_fixed = np.empty((3, 3))
    r_joint = np.empty((3, 3))
    tmp = np.empty(3)
    for i in range(n):
        if i == 0:
            pos[0] = ppos[0]
            r_fixed[:] = prot[0]
        else:
            _matvec3(rot[i - 1], ppos[i], tmp)
            for r in range(3):
                pos[i, r] = pos[i - 1, r] + tmp[r]
            _matmul3(rot[i - 1], prot[i], r_fixed)
        _matvec3(r_fixed, axis[i], tmp)
        z[i] = tmp
        if chain[11][i] != 0.0:  # prismatic: no turn, the origin slides along z_i
            rot[i] = r_fixed
            for r in range(3):
                pos[i, r] += q[i] * tmp[r]
            continue
        _axis_rotation(axis[i], q[i], r_joint)
        _matmul3(r_fixed, r_joint, rot[i])
    return rot, pos, z


@njit(cache=True, error_model="numpy")
def chain_kinematics(
    chain: ChainArrays, q: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """x = f(q) (1), J (2) of shape (3, n) and the axes (3, n), as RobotModel.kinematics."""
    rot, pos, z = chain_frames(chain, q)
    k = chain[8]
    x = np.empty(3)
    _matvec3(rot[k], chain[10], x)
    x += pos[k]
    n = q.size
    jac = np.zeros((3, n))
    axes = np.zeros((3, n))
    arm = np.empty(3)
    col = np.empty(3)
    for j in range(k + 1):
        if chain[11][j] != 0.0:  # prismatic: J_j = z_j, zero angular column
            for r in range(3):
                jac[r, j] = z[j, r]
            continue
        for r in range(3):
            arm[r] = x[r] - pos[j, r]
        _cross(z[j], arm, col)
        for r in range(3):
            jac[r, j] = col[r]
            axes[r, j] = z[j, r]
    return x, jac, axes


@njit(cache=True, error_model="numpy")
def chain_dynamics(
    chain: ChainArrays, q: np.ndarray, qd: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """M(q), Vm(q, qd) and G(q) of (3) (module docstring), in one pass over the bodies."""
    mass, com, inertia, armature, gravity = chain[3], chain[4], chain[5], chain[6], chain[7]
    rot, pos, z = chain_frames(chain, q)
    n = q.size
    big_m = np.zeros((n, n))
    big_c = np.zeros((n, n))
    grav = np.zeros(n)
    for i in range(n):
        big_m[i, i] = armature[i]
    # w[j]: angular velocity of body j; zdot[j] = w_{j-1} x z_j; vo[j]: velocity of o_j
    w = np.zeros((n, 3))
    zdot = np.zeros((n, 3))
    vo = np.zeros((n, 3))
    tmp = np.empty(3)
    d = np.empty(3)
    for j in range(n):
        if j > 0:
            _cross(w[j - 1], z[j], tmp)
            for r in range(3):
                zdot[j, r] = tmp[r]
                w[j, r] = w[j - 1, r] + z[j, r] * qd[j]
        else:
            for r in range(3):
                w[j, r] = z[j, r] * qd[j]
        for m in range(j):
            for r in range(3):
                d[r] = pos[j, r] - pos[m, r]
            _cross(z[m], d, tmp)
            for r in range(3):
                vo[j, r] += tmp[r] * qd[m]
    jv = np.zeros((n, 3))  # rows: columns of the centre-of-mass Jacobian
    djv = np.zeros((n, 3))
    iz = np.zeros((n, 3))  # I_c z_j
    cz = np.zeros((n, 3))  # I_c zdot_j + B z_j
    c = np.empty(3)
    vc = np.empty(3)
    t2 = np.empty(3)
    ri = np.empty((3, 3))
    ic = np.empty((3, 3))
    b = np.empty((3, 3))
    iw = np.empty(3)
    for i in range(n):
        mi = mass[i]
        _matvec3(rot[i], com[i], c)
        for r in range(3):
            c[r] += pos[i, r]
        _matmul3(rot[i], inertia[i], ri)
        for r in range(3):  # ic = R I R^T
            for s in range(3):
                ic[r, s] = (
                    ri[r, 0] * rot[i, s, 0] + ri[r, 1] * rot[i, s, 1] + ri[r, 2] * rot[i, s, 2]
                )
        vc[:] = 0.0
        for j in range(i + 1):
            for r in range(3):
                d[r] = c[r] - pos[j, r]
            _cross(z[j], d, tmp)
            for r in range(3):
                jv[j, r] = tmp[r]
                vc[r] += tmp[r] * qd[j]
        _matvec3(ic, w[i], iw)
        wx, wy, wz = w[i, 0], w[i, 1], w[i, 2]
        hx, hy, hz = iw[0], iw[1], iw[2]
        for s in range(3):  # B = (S(w) I - S(I w) - I S(w)) / 2
            swi0 = wy * ic[2, s] - wz * ic[1, s]
            swi1 = wz * ic[0, s] - wx * ic[2, s]
            swi2 = wx * ic[1, s] - wy * ic[0, s]
            b[0, s] = swi0
            b[1, s] = swi1
            b[2, s] = swi2
        # I S(w): column s of S(w) is e_s-independent; (I S(w))[r, s] = sum_k I[r, k] S(w)[k, s]
        for r in range(3):
            isw0 = ic[r, 1] * wz - ic[r, 2] * wy
            isw1 = ic[r, 2] * wx - ic[r, 0] * wz
            isw2 = ic[r, 0] * wy - ic[r, 1] * wx
            b[r, 0] = 0.5 * (b[r, 0] - isw0)
            b[r, 1] = 0.5 * (b[r, 1] - isw1)
            b[r, 2] = 0.5 * (b[r, 2] - isw2)
        b[0, 1] += 0.5 * hz
        b[0, 2] -= 0.5 * hy
        b[1, 0] -= 0.5 * hz
        b[1, 2] += 0.5 * hx
        b[2, 0] += 0.5 * hy
        b[2, 1] -= 0.5 * hx
        for j in range(i + 1):
            for r in range(3):
                d[r] = c[r] - pos[j, r]
            _cross(zdot[j], d, tmp)
            for r in range(3):
                d[r] = vc[r] - vo[j, r]
            _cross(z[j], d, t2)
            for r in range(3):
                djv[j, r] = tmp[r] + t2[r]
            _matvec3(ic, z[j], tmp)
            for r in range(3):
                iz[j, r] = tmp[r]
            _matvec3(ic, zdot[j], tmp)
            _matvec3(b, z[j], t2)
            for r in range(3):
                cz[j, r] = tmp[r] + t2[r]
        for a in range(i + 1):
            ja = jv[a]
            za = z[a]
            grav[a] -= mi * (ja[0] * gravity[0] + ja[1] * gravity[1] + ja[2] * gravity[2])
            for e in range(i + 1):
                big_m[a, e] += mi * (ja[0] * jv[e, 0] + ja[1] * jv[e, 1] + ja[2] * jv[e, 2]) + (
                    za[0] * iz[e, 0] + za[1] * iz[e, 1] + za[2] * iz[e, 2]
                )
                big_c[a, e] += mi * (ja[0] * djv[e, 0] + ja[1] * djv[e, 1] + ja[2] * djv[e, 2]) + (
                    za[0] * cz[e, 0] + za[1] * cz[e, 1] + za[2] * cz[e, 2]
                )
    return big_m, big_c, grav
