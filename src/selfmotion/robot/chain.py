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

``chain_kinematics`` and ``chain_dynamics`` return new arrays (full M, Vm,
G). For the control step there are allocation-free forms that write into
their arguments and take scratch from a ``ws`` vector of
``chain_workspace_size(n)``: ``chain_kinematics_into`` (x, J, axes, leaving
the joint frames in ws), ``chain_inverse_dynamics_into`` (M qdd_r +
Vm(q, qd) qd_r + G, the model terms of the torque law (41), by an O(n)
recursion that never forms Vm), ``chain_mass_into`` (M, composite rigid
body) and ``chain_bias_into`` (Vm qd + G); the ``*_from_frames`` variants
reuse the frames one forward pass left in ws (layout and rules below).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from selfmotion.core.errors import SelfmotionError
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
# chain_mass_/chain_bias_from_frames at that q, with the same ws. The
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
# other kernels (core.linalg), these do not check the length of ws: numba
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
    prot, ppos, axis, com, inertia = chain[0], chain[1], chain[2], chain[4], chain[5]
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
        # centre of mass and inertia in world axes; rf reused for R I
        co = c0 + 3 * i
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
        io = i0 + 9 * i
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
    for j in range(n):
        if j <= k:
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
def chain_inverse_dynamics_from_frames(
    chain: ChainArrays,
    qd: np.ndarray,
    qd_r: np.ndarray,
    qdd_r: np.ndarray,
    out: np.ndarray,
    ws: np.ndarray,
) -> None:
    """out = M(q) qdd_r + Vm(q, qd) qd_r + G(q) in O(n), q the one of the frames in ws."""
    _recursive_dynamics(chain[3], chain[6], chain[7], qd, qd_r, qdd_r, True, out, ws)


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
    _recursive_dynamics(chain[3], chain[6], chain[7], qd, qd_r, qdd_r, True, out, ws)


@njit(cache=True, inline="always", error_model="numpy")
def chain_bias_from_frames(
    chain: ChainArrays, qd: np.ndarray, out: np.ndarray, ws: np.ndarray
) -> None:
    """out = Vm(q, qd) qd + G(q) (Pinocchio's non-linear effects), from the frames in ws."""
    _recursive_dynamics(chain[3], chain[6], chain[7], qd, qd, qd, False, out, ws)


@njit(cache=True, error_model="numpy")
def chain_bias_into(
    chain: ChainArrays, q: np.ndarray, qd: np.ndarray, out: np.ndarray, ws: np.ndarray
) -> None:
    """out = Vm(q, qd) qd + G(q) in O(n); frames left in ws."""
    chain_frames_into(chain, q, ws)
    _recursive_dynamics(chain[3], chain[6], chain[7], qd, qd, qd, False, out, ws)


@njit(cache=True, inline="always", error_model="numpy")
def chain_mass_from_frames(chain: ChainArrays, mass: np.ndarray, ws: np.ndarray) -> None:
    """M(q) (3), both triangles, from the frames in ws; O(n^2), no scratch (:func:`_crba`)."""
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
