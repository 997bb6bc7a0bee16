"""The oracle's direct transcription (docs/feasibility.md), an NLP for IPOPT.

N knots t_k = k h, h = T / N; states q_k, qd_k, controls u_k (the
acceleration, constant on [t_k, t_k+1)). The double integrator is integrated
exactly,

    q_{k+1} = q_k + h qd_k + h^2 u_k / 2,    qd_{k+1} = qd_k + h u_k,

so the continuous trajectory between knots is known in closed form. qd is
linear on an interval, so |qd| <= v at the knots holds everywhere. q is a
quadratic of curvature |u| <= a; it is constrained at the knots and at the
interval midpoints, points h/2 apart, and a quadratic of curvature a rises
at most a (h/2)^2 / 8 above the larger of two samples h/2 apart, so the box
at those points is shrunk by that pad: then l + m <= q(t) <= u - m for every t.

With ``exact_box`` (the oracle's ``limits`` criterion, no acceleration bound a)
the pad is u_k's own: q + c u_k and q - c u_k, c = (h/2)^2 / 8, lie in the box at
the start, midpoint and end of interval k (linear constraints, equivalent to
q + c |u_k| <= hi and q - c |u_k| >= lo). With ``torque_joints`` the torque
tau = rnea(q, qd, u_k) + B qd (selfmotion.feasibility.casadi_dynamics) of those
joints is bounded at the same three points of every interval.

**Cost** (tracking, m^2, with a small regulariser):

    J = w (1/T) sum_k c_k h |x(q_k) - x_d(t_k)|^2 + w_T |x(q_N) - x_d(T)|^2
        + rho (1/T) sum_k h |u_k|^2,

c_k the trapezoid weights. For a pose task (``orientation_length`` L) the squared
error of a knot is |x(q_k) - x_d(t_k)|^2 + L^2 psi(R(q_k), R_d(t_k)), psi the
chordal orientation error of selfmotion.feasibility.casadi_orientation (m^2), and
the targets are 12 rows per knot: x_d, then R_d column by column. The weights (w,
w_T, rho) are parameters of the solve, so one NLP serves every stage of the oracle
(selfmotion.feasibility.oracle) and of the lookahead planner's global plan
(selfmotion.methods.lookahead). Here too: the decision vector's layout
(:func:`pack_trajectory`, :func:`unpack_trajectory`) and the knot arrays of a guess
from knot positions (:func:`first_guess`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from selfmotion.core.interrupts import surfaced_sigint
from selfmotion.core.validation import FloatArray
from selfmotion.feasibility._casadi import require_casadi
from selfmotion.feasibility.casadi_dynamics import torque_expression
from selfmotion.feasibility.casadi_fk import fk_expression, pose_expression
from selfmotion.feasibility.casadi_orientation import chordal_error
from selfmotion.robot.model import RobotModel

__all__ = [
    "Transcription",
    "first_guess",
    "knot_cost",
    "pack_trajectory",
    "torque_row_constraints",
    "unpack_trajectory",
]


def knot_cost(
    robot: RobotModel, q: Any, xd: Any, c: FloatArray, orientation_length: float | None
) -> tuple[Any, Any]:
    """(sum_k c_k |e_k|^2, |e_N|^2) over the knots q (n x N+1) toward the targets xd
    (casadi): |e_k|^2 = |x(q_k) - x_d(t_k)|^2 (m^2, 3 target rows), or on a pose task
    (``orientation_length`` L) |x(q_k) - p_d|^2 + L^2 psi(R(q_k), R_d), psi the chordal
    error of selfmotion.feasibility.casadi_orientation (12 target rows: p_d, then R_d
    column by column). The tracking and final terms of the module docstring's cost,
    shared with the lookahead planner's window (selfmotion.methods.lookahead)."""
    ca = require_casadi()
    big_n = int(q.shape[1]) - 1
    qs = ca.SX.sym("qs", robot.n)
    if orientation_length is None:
        x_of = ca.Function("x_of", [qs], [fk_expression(robot, qs)])
        err = x_of.map(big_n + 1)(q) - xd
        return ca.sum2(ca.sum1(err**2) * ca.DM(c).T), ca.sumsqr(err[:, big_n])
    target = ca.SX.sym("target", 12)
    x_q, rot_q = pose_expression(robot, qs)
    sq = ca.sumsqr(x_q - target[:3]) + orientation_length**2 * chordal_error(
        rot_q, ca.reshape(target[3:], 3, 3)
    )
    sq_all = ca.Function("pose_sq", [qs, target], [sq]).map(big_n + 1)(q, xd)
    return ca.sum2(sq_all * ca.DM(c).T), sq_all[big_n]


def torque_row_constraints(
    robot: RobotModel, rows: FloatArray, q: Any, qd: Any, u: Any, h: float
) -> Any:
    """R tau at the start, midpoint and end of every interval (casadi, 3 k N x 1, in
    that order), tau = rnea(q, qd, u_j) + B qd the smooth torque the plant needs
    (:func:`selfmotion.feasibility.casadi_dynamics.torque_expression`) and R (k, n)
    rows on it (1/(N m): the identity scaled by 1 / tau^max, or an arm's motor-current
    map scaled by 1 / I^max, methods/torque_qp.py ``torque_rows``). Bounded by the
    caller (the lookahead planner's plan: +-(fraction - |R| F_c))."""
    ca = require_casadi()
    n = robot.n
    qa, qb, qc = ca.SX.sym("qa", n), ca.SX.sym("qb", n), ca.SX.sym("qc", n)
    row_of = ca.Function(
        "row_of", [qa, qb, qc], [ca.DM(rows) @ torque_expression(robot, qa, qb, qc)]
    )
    big_n = int(u.shape[1])
    row_map = row_of.map(big_n)
    q_mid = q[:, :-1] + 0.5 * h * qd[:, :-1] + 0.125 * h**2 * u
    qd_mid = qd[:, :-1] + 0.5 * h * u
    points = ((q[:, :-1], qd[:, :-1]), (q_mid, qd_mid), (q[:, 1:], qd[:, 1:]))
    return ca.vertcat(*[ca.vec(row_map(qq, vv, u)) for qq, vv in points])


def pack_trajectory(q: FloatArray, qd: FloatArray, u: FloatArray) -> FloatArray:
    """The decision vector z of a transcription from its (n, N+1) q, (n, N+1) qd and
    (n, N) qdd arrays (column-major, like casadi's vec)."""
    return np.concatenate([q.ravel(order="F"), qd.ravel(order="F"), u.ravel(order="F")])


def unpack_trajectory(
    z: FloatArray, n: int, knots: int
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(q, qd, qdd) of :func:`pack_trajectory`'s z for n joints and ``knots`` intervals."""
    a, b = n * (knots + 1), 2 * n * (knots + 1)
    return (
        z[:a].reshape((n, knots + 1), order="F"),
        z[a:b].reshape((n, knots + 1), order="F"),
        z[b:].reshape((n, knots), order="F"),
    )


class Transcription:
    """The NLP of the module docstring for one arm, N and T, built once (casadi SX)."""

    def __init__(
        self,
        robot: RobotModel,
        knots: int,
        t_final: float,
        max_iter: int,
        tol: float = 1e-9,
        constr_viol_tol: float = 1e-10,
        exact_box: bool = False,
        torque_joints: tuple[int, ...] = (),
        orientation_length: float | None = None,
        torque_rows: FloatArray | None = None,
    ) -> None:
        """IPOPT's ``tol`` and ``constr_viol_tol``: the oracle's 1e-9 / 1e-10 by default;
        the lookahead planner's initial global plan uses looser ones (it is refined by
        the receding windows). ``exact_box`` and ``torque_joints`` (0-based): see the
        module docstring; off by default (the legacy oracle and the lookahead planner).
        ``orientation_length`` L (m/rad): a pose task, the cost's squared error
        |x - x_d|^2 + L^2 psi(R, R_d) (module docstring); None: the position task.
        ``torque_rows`` R (k, n): the rows of :func:`torque_row_constraints` bounded by
        ``row_max`` in :meth:`solve` (the lookahead planner's global plan with torque
        limits); None: none."""
        ca = require_casadi()
        n, big_n = robot.n, knots
        self.robot, self.n, self.knots, self.t_final = robot, n, big_n, t_final
        h = t_final / big_n
        self.h = h
        q = ca.SX.sym("q", n, big_n + 1)
        qd = ca.SX.sym("qd", n, big_n + 1)
        u = ca.SX.sym("u", n, big_n)
        self.orientation_length = orientation_length
        rows = 3 if orientation_length is None else 12
        self.target_rows = rows
        xd = ca.SX.sym("xd", rows, big_n + 1)
        w = ca.SX.sym("w", 3)  # tracking weight, final weight w_T, regulariser rho
        c = np.full(big_n + 1, h / t_final)
        c[0] = c[-1] = 0.5 * h / t_final
        track, final = knot_cost(robot, q, xd, c, orientation_length)
        reg = ca.sumsqr(u) * h / t_final
        cost = w[0] * track + w[1] * final + w[2] * reg
        g_dyn = ca.vertcat(
            ca.vec(q[:, 1:] - q[:, :-1] - h * qd[:, :-1] - 0.5 * h**2 * u),
            ca.vec(qd[:, 1:] - qd[:, :-1] - h * u),
        )
        q_mid = q[:, :-1] + 0.5 * h * qd[:, :-1] + 0.125 * h**2 * u
        qd_mid = qd[:, :-1] + 0.5 * h * u
        if exact_box:
            pad = (0.5 * h) ** 2 / 8.0 * u
            ends = (q[:, :-1], q_mid, q[:, 1:])
            g_mid = ca.vertcat(*[ca.vec(p + s * pad) for p in ends for s in (1.0, -1.0)])
        else:
            g_mid = ca.vec(q_mid)
        g_parts = [g_dyn, g_mid]
        self.torque_joints = tuple(int(j) for j in torque_joints)
        if self.torque_joints:
            qa, qb, qc = ca.SX.sym("qa", n), ca.SX.sym("qb", n), ca.SX.sym("qc", n)
            tau_sel = torque_expression(robot, qa, qb, qc)[list(self.torque_joints)]
            tau_of = ca.Function("tau_of", [qa, qb, qc], [tau_sel])
            tau_map = tau_of.map(big_n)
            for qq, vv in ((q[:, :-1], qd[:, :-1]), (q_mid, qd_mid), (q[:, 1:], qd[:, 1:])):
                g_parts.append(ca.vec(tau_map(qq, vv, u)))
        self.n_rows = 0 if torque_rows is None else int(np.shape(torque_rows)[0])
        if self.n_rows:
            g_parts.append(torque_row_constraints(robot, np.asarray(torque_rows), q, qd, u, h))
        z = ca.vertcat(ca.vec(q), ca.vec(qd), ca.vec(u))
        self.n_dyn = int(g_dyn.shape[0])
        self.n_mid = int(g_mid.shape[0])
        self.exact_box = exact_box
        self.last_iterations = 0  # IPOPT's iterations in the last solve
        self._solver = ca.nlpsol(
            "transcription",
            "ipopt",
            {"x": z, "p": ca.vertcat(ca.vec(xd), w), "f": cost, "g": ca.vertcat(*g_parts)},
            {
                "print_time": False,
                "ipopt.print_level": 0,
                "ipopt.sb": "yes",
                "ipopt.max_iter": max_iter,
                "ipopt.tol": tol,
                "ipopt.constr_viol_tol": constr_viol_tol,
            },
        )

    def pack(self, q: FloatArray, qd: FloatArray, u: FloatArray) -> FloatArray:
        return pack_trajectory(q, qd, u)

    def unpack(self, z: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        return unpack_trajectory(z, self.n, self.knots)

    def solve(
        self,
        z0: FloatArray,
        xd: FloatArray,
        weights: tuple[float, float, float],
        q0: FloatArray,
        qd0: FloatArray,
        box: tuple[FloatArray, FloatArray],
        v_max: FloatArray,
        a_max: FloatArray,
        v_final: FloatArray | None = None,
        tau_max: FloatArray | None = None,
        row_max: FloatArray | None = None,
    ) -> tuple[FloatArray, str, bool]:
        """(z, IPOPT return status, success) for targets xd (3, N+1) at the knots (12 rows
        for a pose task: x_d, then R_d column-major);
        ``v_final`` (rad/s) bounds |qd| at the last knot tighter than v_max; ``tau_max``
        (N m, per joint) bounds the torque of the ``torque_joints``; ``row_max`` (k,
        dimensionless) bounds |R tau| of the ``torque_rows``."""
        n, k = self.n, self.knots
        lo, hi = box
        q_lo = np.tile(lo[:, None], (1, k + 1))
        q_hi = np.tile(hi[:, None], (1, k + 1))
        q_lo[:, 0] = q_hi[:, 0] = q0
        v_lo = np.tile(-v_max[:, None], (1, k + 1))
        v_hi = np.tile(v_max[:, None], (1, k + 1))
        v_lo[:, 0] = v_hi[:, 0] = qd0
        if v_final is not None:
            v_hi[:, k] = np.minimum(v_hi[:, k], v_final)
            v_lo[:, k] = np.maximum(v_lo[:, k], -np.asarray(v_final))
        a_hi = np.tile(a_max[:, None], (1, k))
        lbx = self.pack(q_lo, v_lo, -a_hi)
        ubx = self.pack(q_hi, v_hi, a_hi)
        reps = 6 * k if self.exact_box else k
        lbg_parts = [np.zeros(self.n_dyn), np.tile(lo, reps)]
        ubg_parts = [np.zeros(self.n_dyn), np.tile(hi, reps)]
        if self.torque_joints:
            if tau_max is None:
                raise ValueError("this transcription bounds the torque: give tau_max")
            t_hi = np.tile(np.asarray(tau_max, dtype=float)[list(self.torque_joints)], 3 * k)
            lbg_parts.append(-t_hi)
            ubg_parts.append(t_hi)
        if self.n_rows:
            if row_max is None:
                raise ValueError("this transcription bounds torque rows: give row_max")
            r_hi = np.tile(np.asarray(row_max, dtype=float), 3 * k)
            lbg_parts.append(-r_hi)
            ubg_parts.append(r_hi)
        lbg = np.concatenate(lbg_parts)
        ubg = np.concatenate(ubg_parts)
        del n
        p = np.concatenate([xd.ravel(order="F"), np.asarray(weights, dtype=float)])
        with surfaced_sigint():  # IPOPT would take a Ctrl-C as "stop this solve"
            sol = self._solver(x0=z0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        stats = self._solver.stats()
        self.last_iterations = int(stats.get("iter_count", -1))
        z = np.asarray(sol["x"], dtype=float).reshape(-1)
        return z, str(stats["return_status"]), bool(stats["success"])


def first_guess(
    q: FloatArray, h: float, qd0: FloatArray, v_max: FloatArray, a_max: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(q, qd, u) knot arrays from knot positions: finite differences, clipped."""
    qd = np.empty_like(q)
    qd[:, 0] = qd0
    qd[:, 1:] = np.clip(np.diff(q, axis=1) / h, -v_max[:, None], v_max[:, None])
    u = np.clip(np.diff(qd, axis=1) / h, -a_max[:, None], a_max[:, None])
    return q, qd, u
