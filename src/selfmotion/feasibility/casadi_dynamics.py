"""Inverse dynamics tau = M(q) qdd + Vm(q, qd) qd + G(q) of model (3) as a casadi expression.

The installed Pinocchio has no casadi bindings (``pinocchio.casadi``), so the
oracle's transcription (selfmotion.feasibility.transcription) gets the torque a
trajectory needs from this recursive Newton-Euler algorithm (RNEA) of the
packed chain (:class:`selfmotion.robot.chain.SerialChain`, the arrays the
compiled kernels read; units m, rad, kg, N m). Joint i (1-based) sits at p_i
in its parent's frame, rotated by R_i = R_i^p Rot(u_i, q_i) (the Rodrigues
formula of selfmotion.feasibility.casadi_fk). In joint i's own frame, with
w_0 = wd_0 = 0 and the base accelerating at a_0 = -g (gravity as a fictitious
acceleration),

forward, i = 1..n:

    w_i  = R_i^T w_{i-1} + u_i qd_i,
    wd_i = R_i^T wd_{i-1} + u_i qdd_i + (R_i^T w_{i-1}) x (u_i qd_i),
    a_i  = R_i^T (a_{i-1} + wd_{i-1} x p_i + w_{i-1} x (w_{i-1} x p_i)),
    f_i  = m_i (a_i + wd_i x c_i + w_i x (w_i x c_i)),
    n_i  = I_i wd_i + w_i x (I_i w_i)             (I_i about the centre of mass c_i);

backward, i = n..1 (F_{n+1} = N_{n+1} = 0):

    F_i = f_i + R_{i+1} F_{i+1},
    N_i = n_i + c_i x f_i + R_{i+1} N_{i+1} + p_{i+1} x (R_{i+1} F_{i+1}),
    tau_i = u_i . N_i + armature_i qdd_i.

This is Pinocchio's ``rnea`` (which adds the rotor inertia ``armature`` too);
tests/feasibility/test_casadi_dynamics.py checks the two to 1e-9 on random
states of the WAM and the Panda. Friction F(qd) (selfmotion.robot.friction) is
not part of it: :func:`torque_expression` adds the viscous term.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from selfmotion.feasibility._casadi import require_casadi
from selfmotion.feasibility.casadi_fk import _rodrigues
from selfmotion.robot.chain import SerialChain
from selfmotion.robot.model import RobotModel

__all__ = ["rnea_expression", "torque_expression"]


def rnea_expression(robot: RobotModel, q: Any, qd: Any, qdd: Any) -> Any:
    """tau = M qdd + Vm qd + G (n x 1, N m) as a casadi expression of the symbols q, qd, qdd
    (rad, rad/s, rad/s^2; SX or MX, n x 1), by the recursion of the module docstring."""
    ca = require_casadi()
    arrays = SerialChain.from_model(robot).arrays
    prot, ppos, axis = arrays[0], arrays[1], arrays[2]
    mass, com, inertia, armature, gravity = arrays[3], arrays[4], arrays[5], arrays[6], arrays[7]
    n = robot.n
    rots: list[Any] = []
    forces: list[Any] = []
    moments: list[Any] = []
    w: Any = ca.DM.zeros(3)
    wd: Any = ca.DM.zeros(3)
    a: Any = ca.DM(-np.asarray(gravity, dtype=float))
    for i in range(n):
        rot = ca.DM(prot[i]) @ _rodrigues(ca, axis[i], q[i])
        rt = rot.T
        u = ca.DM(axis[i])
        p = ca.DM(ppos[i])
        a = rt @ (a + ca.cross(wd, p) + ca.cross(w, ca.cross(w, p)))
        w_in = rt @ w
        w = w_in + u * qd[i]
        wd = rt @ wd + u * qdd[i] + ca.cross(w_in, u * qd[i])
        c = ca.DM(com[i])
        inert = ca.DM(inertia[i])
        f = mass[i] * (a + ca.cross(wd, c) + ca.cross(w, ca.cross(w, c)))
        moment = inert @ wd + ca.cross(w, inert @ w) + ca.cross(c, f)
        rots.append(rot)
        forces.append(f)
        moments.append(moment)
    tau: list[Any] = [None] * n
    f_next: Any = ca.DM.zeros(3)
    n_next: Any = ca.DM.zeros(3)
    for i in reversed(range(n)):
        f_i = forces[i]
        n_i = moments[i]
        if i + 1 < n:
            rf = rots[i + 1] @ f_next
            f_i = f_i + rf
            n_i = n_i + rots[i + 1] @ n_next + ca.cross(ca.DM(ppos[i + 1]), rf)
        tau[i] = ca.dot(ca.DM(axis[i]), n_i) + float(armature[i]) * qdd[i]
        f_next, n_next = f_i, n_i
    return ca.vertcat(*tau)


def torque_expression(robot: RobotModel, q: Any, qd: Any, qdd: Any) -> Any:
    """The smooth part of the torque the plant needs, rnea + B qd (N m; B the viscous
    friction of (3)). The Coulomb part F_c sign(qd) is left to the caller: the oracle
    shrinks the effort bounds by F_c so that any sign is covered (docs/feasibility.md)."""
    viscous = np.asarray(robot.viscous, dtype=float)
    return rnea_expression(robot, q, qd, qdd) + viscous.reshape(-1, 1) * qd
