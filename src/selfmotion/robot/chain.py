"""A serial revolute arm as flat arrays, and compiled kinematics and dynamics on it.

Pinocchio is the project's rigid-body library (``RobotModel``). Each of its
calls costs a few microseconds of Python-to-C++ overhead, and a control step
needs about ten of them, so in the thousands of 10 s runs of a tuning that
overhead, not the arithmetic, dominates. The compiled simulation
(``selfmotion.sim.compiled``) therefore needs the same quantities from inside
numba: these kernels compute them for a serial chain of revolute joints and
are tested against Pinocchio (tests/robot/test_chain.py) to round-off.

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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from selfmotion.errors import SelfmotionError
from selfmotion.robot.model import RobotModel

_AXES = {
    "JointModelRX": (1.0, 0.0, 0.0),
    "JointModelRY": (0.0, 1.0, 0.0),
    "JointModelRZ": (0.0, 0.0, 1.0),
}

ChainArrays = tuple[
    np.ndarray,  # 0 parent_rotation (n, 3, 3): joint placement in the parent joint frame
    np.ndarray,  # 1 parent_translation (n, 3), m
    np.ndarray,  # 2 axis (n, 3): unit joint axis in the joint frame
    np.ndarray,  # 3 mass (n,), kg
    np.ndarray,  # 4 com (n, 3): centre of mass in the joint frame, m
    np.ndarray,  # 5 inertia (n, 3, 3): about the centre of mass, joint axes, kg m^2
    np.ndarray,  # 6 armature (n,): rotor inertia, kg m^2
    np.ndarray,  # 7 gravity (3,): m/s^2
    int,  # 8 ee_joint: 0-based index of the joint carrying the end-effector frame
    np.ndarray,  # 9 ee_rotation (3, 3) in that joint's frame
    np.ndarray,  # 10 ee_translation (3,), m
]


@dataclass(frozen=True)
class SerialChain:
    """The arrays of a serial revolute arm taken from a Pinocchio model.

    ``arrays`` is the tuple the compiled kernels take (see ChainArrays);
    ``viscous`` and ``coulomb`` are the friction coefficients of F(qd).
    """

    arrays: ChainArrays
    viscous: np.ndarray
    coulomb: np.ndarray

    @property
    def n(self) -> int:
        return int(self.arrays[3].size)

    @classmethod
    def from_model(cls, robot: RobotModel) -> SerialChain:
        """Read ``robot``'s Pinocchio model; raise if it is not a serial revolute chain."""
        model = robot.model
        n = robot.n
        prot = np.zeros((n, 3, 3))
        ppos = np.zeros((n, 3))
        axis = np.zeros((n, 3))
        mass = np.zeros(n)
        com = np.zeros((n, 3))
        inertia = np.zeros((n, 3, 3))
        for i in range(n):
            jid = i + 1
            joint = model.joints[jid]
            kind = joint.shortname()
            if model.parents[jid] != jid - 1:
                raise SelfmotionError(
                    f"the compiled kernels need a serial chain: joint {model.names[jid]!r} "
                    f"hangs from joint {model.names[model.parents[jid]]!r}, not from the one before"
                )
            if kind in _AXES:
                axis[i] = _AXES[kind]
            elif kind == "JointModelRevoluteUnaligned":
                axis[i] = np.asarray(joint.extract().axis, dtype=float)
            else:
                raise SelfmotionError(
                    f"the compiled kernels handle revolute joints only: joint "
                    f"{model.names[jid]!r} is a {kind}"
                )
            placement = model.jointPlacements[jid]
            prot[i] = placement.rotation
            ppos[i] = placement.translation
            body = model.inertias[jid]
            mass[i] = body.mass
            com[i] = body.lever
            inertia[i] = body.inertia
        frame = model.frames[robot.ee_id]
        ee_joint = int(frame.parentJoint) - 1
        if ee_joint < 0:
            raise SelfmotionError("the end-effector frame must be carried by a joint")
        arrays: ChainArrays = (
            prot,
            ppos,
            axis,
            mass,
            com,
            inertia,
            np.array(model.armature, dtype=float),
            np.array(model.gravity.linear, dtype=float),
            ee_joint,
            np.array(frame.placement.rotation, dtype=float),
            np.array(frame.placement.translation, dtype=float),
        )
        return cls(
            arrays=arrays,
            viscous=np.array(robot.viscous, dtype=float),
            coulomb=np.array(robot.coulomb, dtype=float),
        )


@njit(cache=True)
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


@njit(cache=True)
def _matmul3(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    for r in range(3):
        for c in range(3):
            out[r, c] = a[r, 0] * b[0, c] + a[r, 1] * b[1, c] + a[r, 2] * b[2, c]


@njit(cache=True)
def _matvec3(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    for r in range(3):
        out[r] = a[r, 0] * b[0] + a[r, 1] * b[1] + a[r, 2] * b[2]


@njit(cache=True)
def _cross(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True)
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
        _axis_rotation(axis[i], q[i], r_joint)
        _matmul3(r_fixed, r_joint, rot[i])
    return rot, pos, z


@njit(cache=True)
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
        for r in range(3):
            arm[r] = x[r] - pos[j, r]
        _cross(z[j], arm, col)
        for r in range(3):
            jac[r, j] = col[r]
            axes[r, j] = z[j, r]
    return x, jac, axes


@njit(cache=True)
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
