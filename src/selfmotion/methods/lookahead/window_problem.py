"""The receding window's NLP (selfmotion.methods.lookahead), and the per-process
cache of the casadi problems.

The oracle's direct transcription (selfmotion.feasibility.transcription,
docs/feasibility.md) over N knots h = H / N apart: states q_j, qd_j,
accelerations u_j constant on each interval, the double integrator integrated
exactly,

    q_{j+1} = q_j + h qd_j + h^2 u_j / 2,   qd_{j+1} = qd_j + h u_j,
    q_0 = q_s, qd_0 = qd_s                   (the start state)
    l + m + pad <= q_j, q_{j+1/2} <= u - m - pad,   |qd_j| <= v,   |u_j| <= a,

pad = a (h/2)^2 / 8, so the continuous plan keeps l + m <= q(t) <= u - m
between the samples (the oracle's argument), and the cost

    J = (1/H) sum_j c_j h |x(q_j) - x_d(t_j)|^2 + w_T |x(q_N) - x_d(t_N)|^2
        + rho (1/H) sum_j h |u_j|^2 + w_ref T_ref,

c_j the trapezoid weights (on a pose task, ``orientation_length`` L, the squared error
of a knot is |x - p_d|^2 + L^2 psi(R, R_d), the pose oracle's, and the targets are 12
rows: p_d, then R_d column by column, selfmotion.methods.lookahead.targets);
T_ref = |q_N - q_ref|^2 toward the global plan's knot
(w_ref = ``terminal_weight``), or for a ``follow`` problem
T_ref = sum_j c_j |q_j - q_ref,j|^2 along its joint path (w_ref = ``follow_weight``);
w_ref = 0 without a global plan. IPOPT solves it with loose tolerances (1e-4) and
an iteration cap (40); a second solver of the same NLP takes a warm start
(primal and multipliers, a small barrier parameter).

Building a problem takes ~0.3-1 s, so they are built once per process
(``_cached``, keyed by the arm's fingerprint and the settings they depend on)."""

from __future__ import annotations

from typing import Any

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.interrupts import surfaced_sigint
from selfmotion.core.validation import FloatArray
from selfmotion.feasibility._casadi import require_casadi
from selfmotion.feasibility.transcription import (
    knot_cost,
    pack_trajectory,
    torque_row_constraints,
    unpack_trajectory,
)
from selfmotion.methods.lookahead.settings import LookaheadSettings
from selfmotion.robot.model import RobotModel

__all__ = ["WindowProblem"]


class WindowProblem:
    """The transcription of the module docstring for one arm, N and h (casadi SX)."""

    def __init__(
        self,
        robot: RobotModel,
        settings: LookaheadSettings,
        horizon: float,
        knots: int,
        follow: bool = False,
        torque_rows: FloatArray | None = None,
        orientation_length: float | None = None,
    ) -> None:
        ca = require_casadi()
        s = settings
        n, big_n, h = robot.n, knots, horizon / knots
        self.n, self.knots, self.h, self.horizon = n, big_n, h, horizon
        # The box at the knots and midpoints: limits - margin - pad (module docstring).
        pad = s.acceleration * (0.5 * h) ** 2 / 8.0
        self.box = (robot.lower + s.margin + pad, robot.upper - s.margin - pad)
        if np.any(self.box[0] >= self.box[1]):
            raise SelfmotionError("the plan's margin leaves no room inside the joint limits")
        q = ca.SX.sym("q", n, big_n + 1)
        qd = ca.SX.sym("qd", n, big_n + 1)
        u = ca.SX.sym("u", n, big_n)
        # targets: x_d (3 rows), or on a pose task p_d and R_d column-major (12 rows)
        self.orientation_length = orientation_length
        self.target_rows = 3 if orientation_length is None else 12
        xd = ca.SX.sym("xd", self.target_rows, big_n + 1)
        # The global plan at the window's end (follow: at every knot) and its weight
        # (m^2/rad^2; 0 without a global plan).
        self.follow = follow
        q_ref = ca.SX.sym("q_ref", n, big_n + 1) if follow else ca.SX.sym("q_ref", n)
        w_ref = ca.SX.sym("w_ref")
        c = np.full(big_n + 1, h / horizon)
        c[0] = c[-1] = 0.5 * h / horizon
        # the oracle's tracking and final terms (the pose oracle's on a pose task)
        track, final = knot_cost(robot, q, xd, c, orientation_length)
        reg = ca.sumsqr(u) * h / horizon
        if follow:
            # the joint path itself, with the trapezoid weights of the task term
            terminal = ca.sum2(ca.sum1((q - q_ref) ** 2) * ca.DM(c).T)
        else:
            terminal = ca.sumsqr(q[:, big_n] - q_ref)
        cost = track + s.final_weight * final + s.regulariser * reg + w_ref * terminal
        g_dyn = ca.vertcat(
            ca.vec(q[:, 1:] - q[:, :-1] - h * qd[:, :-1] - 0.5 * h**2 * u),
            ca.vec(qd[:, 1:] - qd[:, :-1] - h * u),
        )
        g_mid = ca.vec(q[:, :-1] + 0.5 * h * qd[:, :-1] + 0.125 * h**2 * u)
        g_parts = [g_dyn, g_mid]
        # The torque rows R tau at three points of every interval (torque_limits).
        self.n_rows = 0 if torque_rows is None else int(np.shape(torque_rows)[0])
        if self.n_rows:
            g_parts.append(torque_row_constraints(robot, np.asarray(torque_rows), q, qd, u, h))
        z = ca.vertcat(ca.vec(q), ca.vec(qd), ca.vec(u))
        self.n_dyn = int(g_dyn.shape[0])
        self.n_z = int(z.shape[0])
        self.n_g = self.n_dyn + int(g_mid.shape[0]) + 3 * big_n * self.n_rows
        self._nlp = {
            "x": z,
            "p": ca.vertcat(ca.vec(xd), ca.vec(q_ref), w_ref),
            "f": cost,
            "g": ca.vertcat(*g_parts),
        }
        self._ca, self._s = ca, s
        self._solver = self._build("lookahead", {})
        # Built now, not at the first warm solve: building it takes ~0.1-0.4 s, which
        # would otherwise be counted against that replan's real-time budget.
        self._warm_solver: Any = None
        self._warm()

    def _build(self, name: str, extra: dict[str, Any]) -> Any:
        s = self._s
        opts: dict[str, Any] = {
            "print_time": False,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "ipopt.max_iter": s.max_iter,
            "ipopt.tol": s.tol,
            "ipopt.acceptable_tol": s.acceptable_tol,
            "ipopt.acceptable_iter": 3,
            "ipopt.constr_viol_tol": 1e-8,
        }
        opts.update(extra)
        opts.update({f"ipopt.{k}": v for k, v in s.ipopt_options})
        return self._ca.nlpsol(name, "ipopt", self._nlp, opts)

    def _warm(self) -> Any:
        """The same NLP with IPOPT's warm-start options (multipliers taken as given)."""
        if self._warm_solver is None:
            self._warm_solver = self._build(
                "lookahead_warm",
                {
                    "ipopt.warm_start_init_point": "yes",
                    "ipopt.warm_start_bound_push": 1e-6,
                    "ipopt.warm_start_slack_bound_push": 1e-6,
                    "ipopt.warm_start_mult_bound_push": 1e-6,
                    "ipopt.mu_init": self._s.warm_mu,
                },
            )
        return self._warm_solver

    def pack(self, q: FloatArray, qd: FloatArray, u: FloatArray) -> FloatArray:
        return pack_trajectory(q, qd, u)

    def unpack(self, z: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        return unpack_trajectory(z, self.n, self.knots)

    def solve(
        self,
        z0: FloatArray,
        xd: FloatArray,
        q0: FloatArray,
        qd0: FloatArray,
        box: tuple[FloatArray, FloatArray],
        v_max: FloatArray,
        a_max: FloatArray,
        multipliers: tuple[FloatArray, FloatArray] | None = None,
        terminal: tuple[FloatArray, float] | None = None,
        row_max: FloatArray | None = None,
    ) -> tuple[FloatArray, FloatArray, FloatArray, str, bool, int, float]:
        """(z, lam_x, lam_g, IPOPT status, success, iterations, cost) for targets xd
        (3, N+1; 12 rows on a pose problem); ``terminal`` = (q_ref, w): the cost
        w |q_N - q_ref|^2 (none: w = 0), or for a ``follow`` problem q_ref (n, N+1)
        and w sum_k c_k |q_k - q_ref,k|^2;
        ``row_max`` (k): the bound on |R tau| of a problem built with torque rows."""
        k = self.knots
        lo, hi = box
        q_lo = np.tile(lo[:, None], (1, k + 1))
        q_hi = np.tile(hi[:, None], (1, k + 1))
        q_lo[:, 0] = q_hi[:, 0] = q0
        v_lo = np.tile(-v_max[:, None], (1, k + 1))
        v_hi = np.tile(v_max[:, None], (1, k + 1))
        v_lo[:, 0] = v_hi[:, 0] = qd0
        a_hi = np.tile(a_max[:, None], (1, k))
        args: dict[str, Any] = {
            "x0": z0,
            "p": np.concatenate(
                [
                    xd.ravel(order="F"),
                    np.zeros(self.n * (k + 1 if self.follow else 1))
                    if terminal is None
                    else np.asarray(terminal[0], dtype=float).ravel(order="F"),
                    [0.0 if terminal is None else terminal[1]],
                ]
            ),
            "lbx": self.pack(q_lo, v_lo, -a_hi),
            "ubx": self.pack(q_hi, v_hi, a_hi),
            "lbg": np.concatenate([np.zeros(self.n_dyn), np.tile(lo, k)]),
            "ubg": np.concatenate([np.zeros(self.n_dyn), np.tile(hi, k)]),
        }
        if self.n_rows:
            if row_max is None:
                raise SelfmotionError("this window bounds torque rows: give row_max")
            r_hi = np.tile(np.asarray(row_max, dtype=float), 3 * k)
            args["lbg"] = np.concatenate([args["lbg"], -r_hi])
            args["ubg"] = np.concatenate([args["ubg"], r_hi])
        solver = self._solver
        if multipliers is not None:
            solver = self._warm()
            args["lam_x0"], args["lam_g0"] = multipliers
        with surfaced_sigint():  # IPOPT would take a Ctrl-C as "stop this solve"
            sol = solver(**args)
        stats = solver.stats()
        z = np.asarray(sol["x"], dtype=float).reshape(-1)
        lam_x = np.asarray(sol["lam_x"], dtype=float).reshape(-1)
        lam_g = np.asarray(sol["lam_g"], dtype=float).reshape(-1)
        iters = int(stats.get("iter_count", -1))
        status, success = str(stats["return_status"]), bool(stats["success"])
        return z, lam_x, lam_g, status, success, iters, float(sol["f"])


# casadi problems built once per process and reused by every resolver of the same arm
# and settings: building one takes ~0.3-1 s, as long as a whole run's replans, and a
# benchmark builds a resolver per scenario. The solvers keep no state between calls.
_PROBLEMS: dict[tuple[Any, ...], Any] = {}


def _problem_key(rows: FloatArray | None, length: float | None) -> tuple[Any, ...]:
    """What a window or global problem adds to its cache key: its torque rows and its
    orientation length, each only when it has them (so a plain problem's key is as it
    was)."""
    extra: tuple[Any, ...] = () if rows is None else (("torque_rows", rows.shape, rows.tobytes()),)
    if length is not None:
        extra = (*extra, ("orientation_length", length))
    return extra


def _window_key(
    s: LookaheadSettings, rows: FloatArray | None = None, length: float | None = None
) -> tuple[Any, ...]:
    """The settings a WindowProblem depends on (and its torque rows and orientation
    length, if any)."""
    return (
        *_problem_key(rows, length),
        s.margin,
        s.acceleration,
        s.final_weight,
        s.regulariser,
        s.max_iter,
        s.tol,
        s.acceptable_tol,
        s.warm_mu,
        s.ipopt_options,
    )


def _cached(key: tuple[Any, ...], robot: RobotModel, build: Any) -> Any:
    from selfmotion.feasibility.cache import robot_fingerprint

    full = (robot_fingerprint(robot), *key)
    if full not in _PROBLEMS:
        _PROBLEMS[full] = build()
    return _PROBLEMS[full]
