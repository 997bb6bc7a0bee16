"""A receding-horizon planner handed to the torque loop (issue 10, item 3).

Every ``replan_period`` (s) the resolver solves a limit-aware trajectory
optimisation over a window of ``horizon`` seconds on the known task
trajectory x_d(t), and between replans it tracks the plan. The window is the
oracle's direct transcription (selfmotion.feasibility.transcription, docs/feasibility.md)
over N knots h = horizon / N apart: states q_j, qd_j, accelerations u_j
constant on each interval, the double integrator integrated exactly,

    q_{j+1} = q_j + h qd_j + h^2 u_j / 2,   qd_{j+1} = qd_j + h u_j,
    q_0 = q_s, qd_0 = qd_s                   (the start state, below)
    l + m + pad <= q_j, q_{j+1/2} <= u - m - pad,   |qd_j| <= v,   |u_j| <= a,

pad = a (h/2)^2 / 8, so the continuous plan keeps l + m <= q(t) <= u - m
between the samples (the oracle's argument), and the cost

    J = (1/H) sum_j c_j h |x(q_j) - x_d(t_j)|^2 + w_T |x(q_N) - x_d(t_N)|^2
        + rho (1/H) sum_j h |u_j|^2

(c_j trapezoid weights; x_d is held at x_d(T) past the scenario's end T, so
near the end the plan aims at the final target, where success is scored).
IPOPT solves it with loose tolerances (1e-4) and an iteration cap (40),
warm-started from the previous solution (primal and multipliers, a small
barrier parameter) shifted by the replan period; the first window starts
from a kinematic DLS rollout. The solver's accelerations are re-integrated in
numpy and the plan is accepted only if its knots agree with that integration
and every bound holds; an iterate stopped at the iteration cap is used when
it passes this re-check (``accept_unconverged``).

**Global plan.** x_d(t) is known over the whole horizon [0, T] in advance (as
to a trajectory planner), so before the motion (``global_plan``) the resolver
solves the oracle's transcription over all of it, on the window's box and knot
spacing, in the oracle's stages (tracking; the final error alone; the final
error alone from a path toward a goal configuration; tracking again):
:meth:`LookaheadResolver.solve_global`. The windows then add the terminal
cost w_g |q_N - q_g(t_N)|^2 toward that plan q_g (``terminal_weight``), take
their warm-start tails from it, and skip their own reconfiguration search;
where the plan leaves x_d on purpose the tracking law corrects toward the
plan's task point instead of x_d (``correction="auto"``, below). The windows
alone see 1.2 s and miss reconfigurations that take longer (an elbow flip).
When the kept plan reaches x_d(T) only by leaving the path (its knot error rises
more than ``stuck_error`` above its running minimum: a swing round), it is
re-solved to arrive at rest (|qd(T)| <= ``arrival_velocity``) and the windows
*follow* it (:attr:`LookaheadResolver.following`): their targets are the plan's
own hand x(q_g(t_j)) and their cost adds ``follow_weight`` sum_j c_j
|q_j - q_g(t_j)|^2 over every knot, in place of the one terminal knot. A
receding window pulled toward q_g only at its end defers the null-space
correction past every replan and never catches the plan up.

**Reconfiguration** (without a global plan). A window of ~1 s tracking x_d(t) sits in the same local
minimum as the one-step methods when a joint parks on its margin. When the
plan ends more than ``stuck_error`` (1 cm) from its target, a second solve of
the same window starts from a smooth joint path (3 tau^2 - 2 tau^3) from the
start state toward a *goal configuration*: a q in the plan's box with
|x(q) - x_d(t_N)| < stuck_error / 2 (a small IPOPT problem: a multi-start at
t = 0, then continued from the previous goal, or ``goal_batch`` new starts
per replan). The plan with the lower cost is kept.

**Real time.** The plan for [t_k+1, t_k+1 + H] is computed at t_k and installed
at t_k+1 = t_k + replan_period (``latency=True``, the default), from the state
predicted at t_k+1: the current plan's state there plus the present tracking
offset (or the measured state moved on at its velocity when no plan is
active). A replan (both solves and the goal search) must finish within
``budget`` (default: the replan period), as it would have to on the arm,
measured (``clock``) in the process's CPU time by default: what the solve
costs on a core of its own, which a planner beside a 1 kHz loop would have;
``clock="wall"`` judges wall time, which on a shared machine also counts the
time the process waited for a CPU (on the 2-core machine at load 12-16 that
turned 9 % of the replans into fallbacks). One that fails, fails the re-check,
or takes longer than its
budget is discarded, and from t_k+1 on the resolver uses the safety layer's
law (``safe_qp``: the QP with the safe box) until a later plan is installed.
The very first plan (t = 0, from the measured start state) is installed at
once: it is the plan a real controller computes before it starts moving
(``initial_budget``). Every solve is logged in :attr:`LookaheadResolver.events`
as a :class:`PlanEvent` (t, solve_time, status, fallback, wall_time, ...).
Because the budget is checked on a measured time, runs are deterministic only
while no solve comes near its budget.

**Tracking law** (between replans, every control step):

    qd_nom = qd_p(t) + k_p (q_p(t) - q) + J^+ (alpha e),
    e = x_d - x                                  (no global plan, or correction "task")
    e = w (x_d - x) + (1 - w) (x(q_p) - x),  w = clip(1 - |x(q_p) - x_d| / stuck_error, 0, 1)
                                             (with a global plan: correction "blend")

then projected into the safe joint box of :mod:`selfmotion.methods.joint_bounds`
(margin, braking distance, one-step bound, velocity limit, rate limit) in
the task metric, as the safety layer does (argmin |J (qd - qd_nom)|^2 +
mu |qd - qd_nom|^2 in the box), so no term can push a joint past the box on
the actual position. The plan's own margin (``margin``, 8 mrad) is wider than
the box's (5 mrad), so the clamp binds only when the arm lags the plan.
"""

from __future__ import annotations

import json
import logging
import os
import time
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from scipy.stats import qmc

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray, check_positive
from selfmotion.feasibility._casadi import require_casadi
from selfmotion.feasibility.casadi_fk import fk_expression
from selfmotion.feasibility.oracle_settings import DEFAULT_ACCELERATION_LIMIT
from selfmotion.feasibility.transcription import (
    Transcription,
    first_guess,
    pack_trajectory,
    unpack_trajectory,
)
from selfmotion.methods.base import Resolution, ResolverInput
from selfmotion.methods.common import alpha_vector, check_limits, damped_inverse
from selfmotion.methods.joint_bounds import BoundSettings, JointBounds
from selfmotion.methods.safe_qp import SafeQpResolver, SafeQpSettings
from selfmotion.methods.safety_layer import qp_solver
from selfmotion.robot.limits import DEFAULT_VELOCITY_LIMIT, velocity_limits
from selfmotion.robot.model import RobotModel
from selfmotion.scenarios.trajectory import Trajectory

LOG = logging.getLogger("selfmotion.lookahead")
# When set, every PlanEvent is appended to this file as one JSON line (with the
# resolver's label, e.g. the scenario name), from any process: how a benchmark run
# (whose rows have no column for the planner) keeps the planner's log.
EVENT_LOG_ENV = "SELFMOTION_LOOKAHEAD_LOG"

_EPS_T = 1e-9  # s, slack on time comparisons (t = k dt in floating point)
# The re-check of a solve: knots within DYNAMICS_TOL of the numpy integration of its
# accelerations (rad, rad/s), bounds to BOUND_TOL (rad, rad/s). IPOPT's iterates meet the
# bounds strictly and the dynamics to its constraint tolerance (1e-8) once converged.
DYNAMICS_TOL = 1e-6
BOUND_TOL = 1e-6


@dataclass(frozen=True)
class LookaheadSettings:
    """See the module docstring and docs/baselines.md ("lookahead") for the reasons.

    replan_period (s); horizon H (s) over ``knots`` N intervals; margin (rad) of the
    plan's box; acceleration a (rad/s^2) and velocity_default (rad/s, where the model
    has none) bounds of the plan; final_weight w_T and regulariser rho of the cost;
    position_gain k_p (1/s) and alpha (1/s) of the tracking law; max_iter, tol and
    acceptable_tol of IPOPT; budget (s, None: the replan period) and initial_budget
    (s) of wall time per solve; latency: install a plan one replan period after the
    solve started (True) or at once (False); warm_start; bounds: the safe box of the
    final clamp and of the fallback; damping mu (m^2) of the clamp's projection;
    follow_weight (m^2/rad^2, 0: off) and arrival_velocity (rad/s) of a global plan
    that leaves the path (module docstring).
    """

    replan_period: float = 0.1
    horizon: float = 1.2
    knots: int = 12
    margin: float = 8e-3
    acceleration: float = DEFAULT_ACCELERATION_LIMIT
    velocity_default: float = DEFAULT_VELOCITY_LIMIT
    final_weight: float = 10.0
    regulariser: float = 1e-6
    position_gain: float = 5.0
    alpha: tuple[float, ...] = (2.0, 2.0, 2.0)
    max_iter: int = 40
    tol: float = 1e-4
    acceptable_tol: float = 1e-3
    warm_mu: float = 1e-6
    budget: float | None = None
    initial_budget: float = 2.0
    latency: bool = True
    warm_start: bool = True
    accept_unconverged: bool = True
    ipopt_options: tuple[tuple[str, Any], ...] = ()
    correction: str = "auto"
    reconfigure: bool = True
    stuck_error: float = 0.01
    goal_starts: int = 16
    goal_batch: int = 3
    global_plan: bool = True
    global_tol: float = 1e-6
    global_max_iter: int = 300
    global_budget: float = 60.0
    centring: float = 0.5
    terminal_weight: float = 1.0
    follow_weight: float = 100.0
    arrival_velocity: float = 0.0
    clock: str = "cpu"
    bounds: BoundSettings = field(default_factory=BoundSettings)
    damping: float = 1e-3

    def __post_init__(self) -> None:
        for name in (
            "replan_period",
            "horizon",
            "acceleration",
            "velocity_default",
            "final_weight",
            "tol",
            "acceptable_tol",
            "initial_budget",
            "damping",
            "warm_mu",
            "stuck_error",
            "global_tol",
            "global_budget",
        ):
            check_positive(getattr(self, name), name)
        alpha_vector(self.alpha)
        if self.knots < 2:
            raise SelfmotionError(f"knots must be >= 2, got {self.knots}")
        if self.correction not in ("auto", "task", "plan", "blend"):
            raise SelfmotionError(
                f"correction must be auto, task, plan or blend, got {self.correction!r}"
            )
        if self.clock not in ("cpu", "wall"):
            raise SelfmotionError(f"clock must be 'cpu' or 'wall', got {self.clock!r}")
        if self.max_iter < 1 or self.global_max_iter < 1:
            raise SelfmotionError(
                f"max_iter and global_max_iter must be >= 1, got {self.max_iter},"
                f" {self.global_max_iter}"
            )
        if not np.isfinite(self.centring) or self.centring < 0.0:
            raise SelfmotionError(f"centring must be >= 0, got {self.centring}")
        for name in ("terminal_weight", "follow_weight", "arrival_velocity"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0.0:
                raise SelfmotionError(f"{name} must be >= 0, got {value}")
        if self.margin < 0.0 or self.regulariser < 0.0 or self.position_gain < 0.0:
            raise SelfmotionError("margin, regulariser and position_gain must be >= 0")
        if self.budget is not None:
            check_positive(self.budget, "budget")
        if self.replan_period > self.horizon:
            raise SelfmotionError("replan_period must not exceed the horizon")

    @property
    def step(self) -> float:
        """h = H / N (s)."""
        return self.horizon / self.knots


@dataclass(frozen=True)
class PlanEvent:
    """One solve: t (s, simulation time at which it started), solve_time (s, wall),
    status (IPOPT's return status, or why the plan was discarded: "over_budget",
    "check_failed"), fallback (True when this solve left the resolver on the safety
    layer), iterations (IPOPT's, both solves), start (s, the plan's first knot), warm
    (warm-started), reconfigured (the plan kept came from the reconfiguration start),
    budget (s, the time it was allowed: the replan period, or the initial budget),
    wall_time (s, its wall time; solve_time is the clock the budget is judged on,
    ``LookaheadSettings.clock``: CPU time by default); following (a global plan's
    event: it leaves the path, and the windows follow its joint path)."""

    t: float
    solve_time: float
    status: str
    fallback: bool
    iterations: int
    start: float
    warm: bool
    reconfigured: bool = False
    budget: float = float("nan")
    wall_time: float = float("nan")
    following: bool = False


@dataclass
class Plan:
    """A solved window: knot arrays q, qd (n, N+1), u (n, N), first knot at ``start``."""

    start: float
    h: float
    q: FloatArray
    qd: FloatArray
    u: FloatArray
    z: FloatArray
    lam_x: FloatArray
    lam_g: FloatArray
    problem: Any  # the WindowProblem it solved (or the global Transcription)

    @property
    def end(self) -> float:
        return self.start + self.h * self.u.shape[1]

    def at(self, t: float) -> tuple[FloatArray, FloatArray]:
        """(q, qd) of the plan at time t (exact, piecewise quadratic / linear)."""
        n_int = self.u.shape[1]
        tau = min(max(t - self.start, 0.0), self.h * n_int)
        j = min(int(tau / self.h), n_int - 1)
        s = tau - j * self.h
        a = self.u[:, j]
        q = self.q[:, j] + s * self.qd[:, j] + 0.5 * s * s * a
        qd = self.qd[:, j] + s * a
        return q, qd


class WindowProblem:
    """The transcription of the module docstring for one arm, N and h (casadi SX)."""

    def __init__(
        self,
        robot: RobotModel,
        settings: LookaheadSettings,
        horizon: float,
        knots: int,
        follow: bool = False,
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
        xd = ca.SX.sym("xd", 3, big_n + 1)
        # The global plan at the window's end (follow: at every knot) and its weight
        # (m^2/rad^2; 0 without a global plan).
        self.follow = follow
        q_ref = ca.SX.sym("q_ref", n, big_n + 1) if follow else ca.SX.sym("q_ref", n)
        w_ref = ca.SX.sym("w_ref")
        qs = ca.SX.sym("qs", n)
        x_of = ca.Function("x_of", [qs], [fk_expression(robot, qs)])
        err = x_of.map(big_n + 1)(q) - xd
        c = np.full(big_n + 1, h / horizon)
        c[0] = c[-1] = 0.5 * h / horizon
        track = ca.sum2(ca.sum1(err**2) * ca.DM(c).T)
        final = ca.sumsqr(err[:, big_n])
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
        z = ca.vertcat(ca.vec(q), ca.vec(qd), ca.vec(u))
        self.n_dyn = int(g_dyn.shape[0])
        self.n_z = int(z.shape[0])
        self.n_g = self.n_dyn + int(g_mid.shape[0])
        self._nlp = {
            "x": z,
            "p": ca.vertcat(ca.vec(xd), ca.vec(q_ref), w_ref),
            "f": cost,
            "g": ca.vertcat(g_dyn, g_mid),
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
    ) -> tuple[FloatArray, FloatArray, FloatArray, str, bool, int, float]:
        """(z, lam_x, lam_g, IPOPT status, success, iterations, cost) for targets xd
        (3, N+1); ``terminal`` = (q_ref, w): the cost w |q_N - q_ref|^2 (none: w = 0),
        or for a ``follow`` problem q_ref (n, N+1) and w sum_k c_k |q_k - q_ref,k|^2."""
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
        solver = self._solver
        if multipliers is not None:
            solver = self._warm()
            args["lam_x0"], args["lam_g0"] = multipliers
        sol = solver(**args)
        stats = solver.stats()
        z = np.asarray(sol["x"], dtype=float).reshape(-1)
        lam_x = np.asarray(sol["lam_x"], dtype=float).reshape(-1)
        lam_g = np.asarray(sol["lam_g"], dtype=float).reshape(-1)
        iters = int(stats.get("iter_count", -1))
        status, success = str(stats["return_status"]), bool(stats["success"])
        return z, lam_x, lam_g, status, success, iters, float(sol["f"])


def _shift_columns(a: FloatArray, s: int, tail: str) -> FloatArray:
    """a (rows, cols) moved s columns to the left; the freed columns repeat the last
    one (tail "hold") or are zero (tail "zero")."""
    out = np.empty_like(a)
    cols = a.shape[1]
    s = min(s, cols - 1)
    out[:, : cols - s] = a[:, s:]
    out[:, cols - s :] = a[:, -1:] if tail == "hold" else 0.0
    return out


# casadi problems built once per process and reused by every resolver of the same arm
# and settings: building one takes ~0.3-1 s, as long as a whole run's replans, and a
# benchmark builds a resolver per scenario. The solvers keep no state between calls.
_PROBLEMS: dict[tuple[Any, ...], Any] = {}


def _window_key(s: LookaheadSettings) -> tuple[Any, ...]:
    """The settings a WindowProblem depends on."""
    return (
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


class LookaheadResolver:
    """The receding-horizon planner and its tracking law (module docstring)."""

    def __init__(
        self,
        robot: RobotModel,
        trajectory: Trajectory,
        t_final: float | None = None,
        velocity_limit: FloatArray | None = None,
        settings: LookaheadSettings | None = None,
        name: str = "lookahead",
        label: str = "",
    ) -> None:
        self.settings = s = settings or LookaheadSettings()
        self.robot, self.trajectory, self.t_final = robot, trajectory, t_final
        self.name = name
        self.label = label  # names the run in the event log (the scenario's name)
        self.event_log = os.environ.get(EVENT_LOG_ENV) or None
        self.lower, self.upper = check_limits(robot.lower, robot.upper)
        n = robot.n
        vlim = (
            velocity_limits(robot.model.velocityLimit, s.velocity_default)
            if velocity_limit is None
            else np.asarray(velocity_limit, dtype=float)
        )
        self.v_max = vlim
        self.a_max = np.full(n, s.acceleration)
        self.bounds = JointBounds(self.lower, self.upper, vlim, s.bounds)
        self.fallback_law = SafeQpResolver(
            self.lower, self.upper, vlim, SafeQpSettings(alpha=s.alpha, bounds=s.bounds)
        )
        self.problem = _cached(
            ("window", s.horizon, s.knots, _window_key(s)),
            robot,
            lambda: WindowProblem(robot, s, s.horizon, s.knots),
        )
        self.plan_box = self.problem.box
        self._follow_problem: WindowProblem | None = None
        self._alpha = alpha_vector(s.alpha)
        self._solve_qp = qp_solver("daqp")
        self.events: list[PlanEvent] = []
        self._goal_solver: Any = None
        self._global_tr: Transcription | None = None
        self.reset()

    # ---------------------------------------------------------------- state
    def reset(self) -> None:
        self.events = []
        self.active: Plan | None = None
        self.pending: Plan | None = None
        self.last_solution: Plan | None = None  # the newest successful solve (warm start)
        self.next_replan = 0.0
        self.fallback_steps = 0
        self.steps = 0
        self._fallback_from: float | None = None  # a failed solve's plan would start here
        self._goal: FloatArray | None = None
        self._goal_queue: list[FloatArray] = []
        self._goal_seed = 0
        self._prev: FloatArray | None = None
        self.global_: Plan | None = None  # the plan over the whole horizon, before the motion
        self.global_reaches = False  # it ends within stuck_error / 2 of x_d(T)
        self.global_centred = False  # the centred-rollout stage ran (solve_global)
        self.global_time = float("nan")  # s, wall time of its solve
        self.global_final_error = float("nan")  # m, |x(q_g(T)) - x_d(T)| of that plan
        self.global_departure = float("nan")  # m, how far that plan leaves the path
        self.following = False  # the windows follow the global plan's joint path
        self.fallback_law.reset()

    def _clock(self) -> tuple[float, float]:
        """(process CPU time, wall time) now (s)."""
        return time.process_time(), time.perf_counter()

    def _elapsed(self, begin: tuple[float, float]) -> tuple[float, float]:
        """(the time a solve is judged by, its wall time) since ``begin`` (s): the
        process's CPU time with ``clock="cpu"`` (what the solve costs on a core of its
        own), the wall time with ``clock="wall"``."""
        cpu, wall = time.process_time() - begin[0], time.perf_counter() - begin[1]
        return (cpu if self.settings.clock == "cpu" else wall), wall

    def _log(self, event: PlanEvent) -> None:
        """Record a solve: in :attr:`events`, as a warning on the ``selfmotion.lookahead``
        logger when it leaves the resolver on the safety layer, and as a JSON line in
        the file named by ``$SELFMOTION_LOOKAHEAD_LOG`` when that is set."""
        self.events.append(event)
        if event.fallback:
            LOG.warning(
                "%s: plan solved at t = %.3f s discarded (%s, %.1f ms of %.1f ms): "
                "safe_qp's law from t = %.3f s until the next plan",
                self.label or self.name,
                event.t,
                event.status,
                1e3 * event.solve_time,
                1e3 * event.budget,
                event.start,
            )
        if self.event_log:
            line = json.dumps({"run": self.label, **asdict(event)})
            with open(self.event_log, "a") as fh:
                fh.write(line + "\n")

    @property
    def fallback_count(self) -> int:
        """Solves that left the resolver on the safety layer."""
        return sum(1 for e in self.events if e.fallback)

    def solve_times(self) -> FloatArray:
        return np.array([e.solve_time for e in self.events], dtype=float)

    # ------------------------------------------------------------- planning
    def targets(self, start: float, pb: WindowProblem | Transcription) -> FloatArray:
        """x_d at the window's knots (3, N+1), held at x_d(T) past the scenario's end;
        for a window that follows the global plan, that plan's hand x(q_g(t_j))."""
        h, big_n = pb.h, pb.knots
        out = np.empty((3, big_n + 1))
        follow = isinstance(pb, WindowProblem) and pb.follow and self.global_ is not None
        for j in range(big_n + 1):
            t = start + j * h
            if self.t_final is not None:
                t = min(t, self.t_final)
            if follow:
                assert self.global_ is not None
                out[:, j] = self.robot.forward_kinematics(self.global_.at(float(t))[0])
            else:
                out[:, j] = np.asarray(self.trajectory(float(t))[0], dtype=float)
        return out

    def window_problem(self) -> WindowProblem:
        """The receding window's NLP: the plain one, or while :attr:`following` the one
        with the global plan's joint path in its cost (built at the first call)."""
        if not self.following:
            return self.problem
        if self._follow_problem is None:
            s, robot = self.settings, self.robot
            self._follow_problem = _cached(
                ("follow", s.horizon, s.knots, _window_key(s)),
                robot,
                lambda: WindowProblem(robot, s, s.horizon, s.knots, follow=True),
            )
        return self._follow_problem

    def cold_guess(
        self, start: float, q0: FloatArray, qd0: FloatArray, pb: WindowProblem
    ) -> FloatArray:
        """The global plan over the window when there is one (resampled at its knots),
        else a kinematic DLS rollout (lambda 0.05 m, gain 5 1/s), clipped to the box."""
        if self.global_ is not None:
            states = [self.global_.at(start + j * pb.h)[0] for j in range(pb.knots + 1)]
            q = np.clip(np.array(states).T, pb.box[0][:, None], pb.box[1][:, None])
            q[:, 0] = q0
            return pb.pack(*first_guess(q, pb.h, qd0, self.v_max, self.a_max))
        return pb.pack(*self.rollout(start, q0, qd0, pb.knots, pb.h, pb.box))

    def rollout(
        self,
        start: float,
        q0: FloatArray,
        qd0: FloatArray,
        big_n: int,
        h: float,
        box: tuple[FloatArray, FloatArray],
        centring: float = 0.0,
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(q, qd, u) knots of a kinematic DLS rollout (lambda 0.05 m, gain 5 1/s) from
        ``start``, ``big_n`` intervals of h, clipped to the velocity bound and the box.
        ``centring`` k (rad^2/s) adds k (I - J# J) g, g_i = -(q_i - mid_i) / half_i^2,
        a null-space pull toward the middle of the box (0: plain DLS)."""
        robot = self.robot
        lo, hi = box
        mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        q = np.clip(q0, lo, hi)
        knots = np.empty((robot.n, big_n + 1))
        knots[:, 0] = q0
        sub = 4
        for j in range(1, big_n + 1):
            for i in range(sub):
                t = start + (j - 1 + i / sub) * h
                if self.t_final is not None:
                    t = min(t, self.t_final)
                x_d, xd_d = self.trajectory(float(t))
                kin = robot.kinematics(q)
                v = np.asarray(xd_d) + 5.0 * (np.asarray(x_d) - kin.x)
                jp = damped_inverse(kin.jacobian, 0.05)
                qd = jp @ v
                if centring > 0.0:
                    g = -(q - mid) / half**2
                    qd = qd + centring * (g - jp @ (kin.jacobian @ g))
                q = np.clip(q + (h / sub) * np.clip(qd, -self.v_max, self.v_max), lo, hi)
            knots[:, j] = q
        return first_guess(knots, h, qd0, self.v_max, self.a_max)

    def resampled_guess(self, start: float, pb: WindowProblem) -> FloatArray:
        """The last solution evaluated at ``pb``'s knots from ``start`` (held at its end)."""
        prev = self.last_solution
        assert prev is not None
        states = [prev.at(start + j * pb.h) for j in range(pb.knots + 1)]
        q = np.clip(np.array([a for a, _ in states]).T, pb.box[0][:, None], pb.box[1][:, None])
        qd0 = states[0][1]
        return pb.pack(*first_guess(q, pb.h, qd0, self.v_max, self.a_max))

    def warm_guess(
        self, start: float, pb: WindowProblem
    ) -> tuple[FloatArray, tuple[FloatArray, FloatArray] | None]:
        """The last solution shifted to ``start`` (whole knots), with its multipliers."""
        prev = self.last_solution
        assert prev is not None
        shift = round((start - prev.start) / pb.h)
        q = _shift_columns(prev.q, shift, "hold")
        qd = _shift_columns(prev.qd, shift, "zero")
        u = _shift_columns(prev.u, shift, "zero")
        if shift > 0 and self.global_ is not None:
            # The knots past the previous window's end: the global plan's.
            k = pb.knots
            for j in range(k + 1 - shift, k + 1):
                q[:, j], qd[:, j] = self.global_.at(start + j * pb.h)
            u[:, k - shift :] = np.clip(
                np.diff(qd[:, k - shift :], axis=1) / pb.h,
                -self.a_max[:, None],
                self.a_max[:, None],
            )
        if shift > 0:
            q[:, -shift:] = np.clip(q[:, -shift:], pb.box[0][:, None], pb.box[1][:, None])
        z0 = pb.pack(q, qd, u)
        lx_q, lx_v, lx_u = pb.unpack(prev.lam_x)
        lam_x = pb.pack(
            _shift_columns(lx_q, shift, "zero"),
            _shift_columns(lx_v, shift, "zero"),
            _shift_columns(lx_u, shift, "zero"),
        )
        # lam_g: three blocks (q dynamics, qd dynamics, midpoints), each (n, N) in F order.
        n, k = pb.n, pb.knots
        size = n * k
        lam_g = np.concatenate(
            [
                _shift_columns(
                    prev.lam_g[i * size : (i + 1) * size].reshape((n, k), order="F"),
                    shift,
                    "zero",
                ).ravel(order="F")
                for i in range(3)
            ]
        )
        return z0, (lam_x, lam_g)

    def check_plan(
        self, q0: FloatArray, qd0: FloatArray, z: FloatArray, pb: WindowProblem | Transcription
    ) -> tuple[bool, FloatArray, FloatArray, FloatArray]:
        """Re-integrate the solver's u in numpy from the start state: (ok, q, qd, u).

        ok: the knots the solver returned agree with the integration to
        ``DYNAMICS_TOL`` and every bound holds to ``BOUND_TOL`` at the knots and
        midpoints (the plan's continuous margin box l + m <= q <= u - m, |qd| <= v,
        |u| <= a). q, qd are the integrated knots: the plan that is tracked.
        """
        h = pb.h
        lo, hi = self.lower + self.settings.margin, self.upper - self.settings.margin
        q_s, qd_s, u = pb.unpack(z)
        u = np.clip(u, -self.a_max[:, None], self.a_max[:, None])
        n, big_n = u.shape
        q = np.empty((n, big_n + 1))
        v = np.empty((n, big_n + 1))
        q[:, 0], v[:, 0] = q0, qd0
        ok = bool(np.all(np.isfinite(z)))
        for j in range(big_n):
            mid = q[:, j] + 0.5 * h * v[:, j] + 0.125 * h * h * u[:, j]
            q[:, j + 1] = q[:, j] + h * v[:, j] + 0.5 * h * h * u[:, j]
            v[:, j + 1] = v[:, j] + h * u[:, j]
            for qs in (mid, q[:, j + 1]):
                ok = ok and not (np.any(qs < lo - BOUND_TOL) or np.any(qs > hi + BOUND_TOL))
        ok = ok and bool(np.all(np.abs(v) <= self.v_max[:, None] + BOUND_TOL))
        residual = max(float(np.max(np.abs(q - q_s))), float(np.max(np.abs(v - qd_s))))
        ok = ok and residual <= DYNAMICS_TOL
        return ok, q, v, u

    def _attempt(
        self,
        start: float,
        q0: FloatArray,
        qd0: FloatArray,
        xd: FloatArray,
        z0: FloatArray,
        mult: tuple[FloatArray, FloatArray] | None,
        pb: WindowProblem,
    ) -> tuple[Plan | None, str, int, float]:
        """One IPOPT solve and its re-check: (plan or None, status, iterations, cost)."""
        s = self.settings
        terminal = None
        if self.global_ is not None and pb.follow:
            knots = [self.global_.at(start + j * pb.h)[0] for j in range(pb.knots + 1)]
            q_path = np.clip(np.array(knots).T, pb.box[0][:, None], pb.box[1][:, None])
            terminal = (q_path, s.follow_weight)
        elif self.global_ is not None and s.terminal_weight > 0.0:
            q_ref = np.clip(self.global_.at(start + pb.horizon)[0], *pb.box)
            terminal = (q_ref, s.terminal_weight)
        z, lam_x, lam_g, status, converged, iters, cost = pb.solve(
            z0, xd, q0, qd0, pb.box, self.v_max, self.a_max, mult, terminal
        )
        ok, q, qd, u = self.check_plan(q0, qd0, z, pb)
        if not ok:
            return None, "check_failed" if converged else status, iters, cost
        if not converged and not s.accept_unconverged:
            return None, status, iters, cost
        return Plan(start, pb.h, q, qd, u, z, lam_x, lam_g, pb), status, iters, cost

    def plan(
        self, t: float, start: float, q0: FloatArray, qd0: FloatArray, budget: float
    ) -> Plan | None:
        """Solve the window starting at ``start`` from (q0, qd0); log the event.

        The start state is moved into the plan's box, and its velocity into the
        braking bound of that box (a joint that could not stop before the margin
        at the acceleration bound would make the window infeasible). When the
        plan ends farther than ``stuck_error`` from its target and ``reconfigure``
        is on, a second solve starts from a joint path toward a goal
        configuration of that target (:meth:`goal`); the cheaper plan is kept.
        """
        s, pb = self.settings, self.window_problem()
        q0 = np.clip(q0, *pb.box)
        qd0 = self.stoppable(q0, qd0, pb)
        begin = self._clock()
        z0, mult, warm = self.guess(start, q0, qd0, pb)
        xd = self.targets(start, pb)
        plan, status, iters, cost = self._attempt(start, q0, qd0, xd, z0, mult, pb)
        end_err = np.inf if plan is None else self.end_error(plan, xd)
        # A global plan already is the best whole-horizon plan found (its stage 3 is the
        # goal search), so the windows refine it instead of searching again.
        reconfigure = s.reconfigure and self.global_ is None
        if reconfigure and self.steps == 0 and not self.events:
            # The multi-start search, once, inside the initial plan's budget; later
            # searches continue its goal (one local solve each).
            self.goal(t, xd[:, -1], q0 if plan is None else plan.q[:, -1], s.goal_starts)
        reconfigured = False
        if reconfigure and end_err > s.stuck_error:
            q_end = q0 if plan is None else plan.q[:, -1]
            goal = self.goal(t, xd[:, -1], q_end)
            if goal is not None and np.max(np.abs(goal - q_end)) > 1e-2:
                # A second start: a smooth joint path q0 -> goal over the window.
                tau = np.linspace(0.0, 1.0, pb.knots + 1)
                blend = 3.0 * tau**2 - 2.0 * tau**3
                path = q0[:, None] + np.outer(goal - q0, blend)
                z1 = pb.pack(*first_guess(path, pb.h, qd0, self.v_max, self.a_max))
                alt, st1, it1, cost1 = self._attempt(start, q0, qd0, xd, z1, None, pb)
                iters += it1
                if alt is not None and (plan is None or cost1 < cost):
                    plan, status, reconfigured = alt, st1, True
        elapsed, wall = self._elapsed(begin)
        if plan is not None and elapsed > budget:
            plan, status = None, "over_budget"
        if plan is not None:
            self.last_solution = plan
        self._log(
            PlanEvent(
                t=t,
                solve_time=elapsed,
                status=status,
                fallback=plan is None,
                iterations=iters,
                start=start,
                warm=warm,
                reconfigured=reconfigured,
                budget=budget,
                wall_time=wall,
            )
        )
        return plan

    def _global_transcription(self, big_n: int) -> Transcription:
        """The oracle's transcription over ``big_n`` knots of the window's h (cached)."""
        if self._global_tr is None or self._global_tr.knots != big_n:
            s, h = self.settings, self.problem.h
            self._global_tr = _cached(
                ("global", big_n, h, s.global_max_iter, s.global_tol),
                self.robot,
                lambda: Transcription(
                    self.robot,
                    big_n,
                    big_n * h,
                    s.global_max_iter,
                    tol=s.global_tol,
                    constr_viol_tol=1e-8,
                ),
            )
        return self._global_tr

    def solve_global(self, t: float, q0: FloatArray, qd0: FloatArray) -> Plan | None:
        """The plan over the whole known task [t, T] (T = ``t_final``), before the motion.

        The oracle's transcription (selfmotion.feasibility.transcription.Transcription) on the
        window's box and knot spacing h, ceil((T - t) / h) knots, solved in the oracle's
        stages: (1) tracking (w_T, rho of the windows) from the DLS rollout; if it ends
        farther than stuck_error / 2 from x_d(T), (2) the final error alone from (1);
        if that does not reach either, (3) the final error alone from a smooth joint
        path toward a goal configuration of x_d(T) (:meth:`goal`, ``goal_starts``
        starts); after a reaching (2) or (3), (4) tracking again with 100 w_T from it.
        When the plan of (1) leaves the path (its knot error rises more than
        stuck_error above its running minimum), (1) is solved again from a rollout
        with the null-space pull toward the box's middle (``centring``) and the
        better plan is kept. When the kept plan reaches but still leaves the path,
        (5) tracking from it with |qd(T)| <= ``arrival_velocity``; a reaching (5)
        replaces it, and the windows follow it (:attr:`following`).
        Kept: among the plans that pass :meth:`check_plan`, one that reaches with the
        lowest RMS knot error, else the lowest final error. The receding windows then
        pull their last knot toward it (``terminal_weight``) and take their warm-start
        tails from it. Logged as an event with status ``global:<IPOPT status>``; a
        solve longer than ``global_budget`` is discarded (status ``global:over_budget``).
        """
        s, pb = self.settings, self.problem
        assert self.t_final is not None
        h = pb.h
        big_n = max(2, int(np.ceil((self.t_final - t) / h - 1e-9)))
        tr = self._global_transcription(big_n)  # built (or reused) before the clock starts
        begin = self._clock()
        box = pb.box
        q0 = np.clip(q0, *box)
        qd0 = self.stoppable(q0, qd0, pb)
        xd = self.targets(t, tr)
        reach = 0.5 * s.stuck_error
        best: list[Any] = []  # [rank, plan, status, end error, departure]
        iters = 0

        def stage(
            z0: FloatArray,
            weights: tuple[float, float, float],
            v_final: FloatArray | None = None,
        ) -> FloatArray:
            nonlocal iters
            z, status, _ = tr.solve(
                z0, xd, weights, q0, qd0, box, self.v_max, self.a_max, v_final
            )
            iters += tr.last_iterations
            ok, q, qd, u = self.check_plan(q0, qd0, z, tr)
            if ok:
                plan = Plan(t, h, q, qd, u, z, np.zeros(0), np.zeros(0), tr)
                x = np.array([self.robot.forward_kinematics(qk) for qk in q.T]).T
                err = np.linalg.norm(x - xd, axis=0)
                rms = float(np.sqrt(np.mean(err**2)))
                hit = bool(err[-1] < reach)
                rank = (hit, -rms if hit else -float(err[-1]))
                # an arrival-stage plan that reaches replaces the faster one it came from
                if not best or rank > best[0] or (v_final is not None and hit):
                    best[:] = [rank, plan, status, float(err[-1]), departure(err)]
            return z

        def departure(err: FloatArray) -> float:
            # how far the plan moves away from the path after having been closer:
            # the knot error above its running minimum (a start error decaying is 0)
            return float(np.max(err - np.minimum.accumulate(err)))

        def reached() -> bool:
            return bool(best) and bool(best[0][0])

        track = (1.0, s.final_weight, s.regulariser)
        final_only = (0.0, 1.0, 1e-3 * s.regulariser)
        z = stage(tr.pack(*self.rollout(t, q0, qd0, big_n, h, box)), track)
        stages = 1
        self.global_centred = s.centring > 0.0 and (not best or best[4] > s.stuck_error)
        if self.global_centred:
            # the plain DLS rollout runs into the box and the plan leaves the path to
            # swing round (panda-0153): the same stage from a limit-centred rollout;
            # the ranking below keeps the better of the two
            centred = self.rollout(t, q0, qd0, big_n, h, box, s.centring)
            z_c = stage(tr.pack(*centred), track)
            z = best[1].z if best else z_c
        if not reached():
            z = stage(z, final_only)
            stages += 1
        if not reached():
            hint = best[1].q[:, -1] if best else q0
            goal = self.goal(t, xd[:, -1], hint, s.goal_starts)
            if goal is not None:
                tau = np.linspace(0.0, 1.0, big_n + 1)
                path = q0[:, None] + np.outer(goal - q0, 3.0 * tau**2 - 2.0 * tau**3)
                stage(tr.pack(*first_guess(path, h, qd0, self.v_max, self.a_max)), final_only)
                stages += 1
        if reached() and stages > 1:
            stage(best[1].z.copy(), (1.0, 100.0 * s.final_weight, s.regulariser))
            stages += 1
        if reached() and best[4] > s.stuck_error and s.follow_weight > 0.0:
            # The plan swings off the path and back, and such a plan tends to arrive at
            # x_d(T) at full speed at the last knot, where any lag of the torque loop
            # is a miss (wam7-0049, seed 1 at 10 s: 2 rad/s at T, 2.2 cm short):
            # the same stage with |qd(T)| <= arrival_velocity.
            stage(best[1].z.copy(), track, np.full(self.robot.n, s.arrival_velocity))
            stages += 1
        elapsed, wall = self._elapsed(begin)
        plan: Plan | None = best[1] if best else None
        status = best[2] if best else "check_failed"
        if plan is not None and elapsed > s.global_budget:
            plan, status = None, "over_budget"
        self.global_ = plan
        self.global_reaches = plan is not None and reached()
        self.global_time = elapsed
        self.global_final_error = best[3] if plan is not None else float("nan")
        self.global_departure = best[4] if plan is not None else float("nan")
        # A plan that reaches x_d(T) only by leaving the path (a swing round, WAM seed 1
        # at 10 s) is a joint-space manoeuvre: windows that track x_d, or only the
        # plan's hand, end in another null-space configuration and miss the target.
        self.following = (
            s.follow_weight > 0.0 and self.global_reaches and best[4] > s.stuck_error
        )
        self._log(
            PlanEvent(
                t=t,
                solve_time=elapsed,
                status=f"global:{status}",
                fallback=False,
                iterations=iters,
                start=t,
                warm=False,
                reconfigured=stages > 2,
                budget=s.global_budget,
                wall_time=wall,
                following=self.following,
            )
        )
        return plan

    def end_error(self, plan: Plan, xd: FloatArray) -> float:
        """|x(q_N) - x_d(t_N)| of a plan (m)."""
        x_end = self.robot.forward_kinematics(plan.q[:, -1])
        return float(np.linalg.norm(np.asarray(x_end) - xd[:, -1]))

    def goal(
        self, t: float, target: FloatArray, q_hint: FloatArray, starts: int | None = None
    ) -> FloatArray | None:
        """A configuration in the plan's box within ``stuck_error`` / 2 of ``target``.

        Continued from the previous goal when there is one (one local solve). Else
        a multi-start over the hint and a seeded Latin hypercube of ``goal_starts``
        points, ``goal_batch`` starts per call (``starts`` overrides it; the search
        resumes where it stopped at the next call, so one replan stays within its
        budget), keeping among the starts of a call that reach the target the one
        nearest the hint. None while nothing was found.
        """
        s = self.settings
        lo, hi = self.plan_box
        reach = 0.5 * s.stuck_error
        if self._goal is not None:
            q, dist = self._goal_solve(target, self._goal)
            if dist < reach:
                self._goal = q
                return q
            self._goal = None
        if not self._goal_queue:
            unit = qmc.LatinHypercube(d=lo.size, seed=self._goal_seed).random(s.goal_starts)
            self._goal_seed += 1
            self._goal_queue = list(lo + unit * (hi - lo))
        batch = s.goal_batch if starts is None else starts
        cands = [np.clip(q_hint, lo, hi), *self._goal_queue[:batch]]
        del self._goal_queue[:batch]
        best: FloatArray | None = None
        best_d = np.inf
        for q_start in cands:
            q, dist = self._goal_solve(target, q_start)
            step = float(np.linalg.norm(q - q_hint))
            if dist < reach and step < best_d:
                best, best_d = q, step
        if best is not None:
            self._goal, self._goal_queue = best, []
        return best

    def _goal_solve(self, target: FloatArray, q_start: FloatArray) -> tuple[FloatArray, float]:
        """min |x(q) - target|^2 over the plan's box from q_start: (q, distance)."""
        if self._goal_solver is None:
            ca = require_casadi()
            qs = ca.SX.sym("q", self.robot.n)
            p = ca.SX.sym("p", 3)
            e = fk_expression(self.robot, qs) - p
            self._goal_solver = ca.nlpsol(
                "lookahead_goal",
                "ipopt",
                {"x": qs, "p": p, "f": ca.dot(e, e)},
                {
                    "print_time": False,
                    "ipopt.print_level": 0,
                    "ipopt.sb": "yes",
                    "ipopt.max_iter": 50,
                    "ipopt.tol": 1e-10,
                },
            )
        lo, hi = self.plan_box
        sol = self._goal_solver(x0=np.clip(q_start, lo, hi), p=target, lbx=lo, ubx=hi)
        q = np.clip(np.asarray(sol["x"], dtype=float).reshape(-1), lo, hi)
        return q, float(np.sqrt(max(float(sol["f"]), 0.0)))

    def guess(
        self, start: float, q0: FloatArray, qd0: FloatArray, pb: WindowProblem
    ) -> tuple[FloatArray, tuple[FloatArray, FloatArray] | None, bool]:
        """(z0, multipliers or None, warm): the last solution shifted by whole knots
        (same problem) with its multipliers, or resampled at ``pb``'s knots (another
        problem), or the cold DLS rollout."""
        s, prev = self.settings, self.last_solution
        if not s.warm_start or prev is None or start - prev.start < -_EPS_T:
            return self.cold_guess(start, q0, qd0, pb), None, False
        shift = (start - prev.start) / pb.h
        whole = abs(shift - round(shift)) < 1e-6 and 0 < round(shift) < pb.knots
        if prev.problem is pb and whole:
            z0, mult = self.warm_guess(start, pb)
        else:
            z0, mult = self.resampled_guess(start, pb), None
        z0[: pb.n] = q0  # the first knot is fixed by the bounds anyway
        z0[pb.n * (pb.knots + 1) : pb.n * (pb.knots + 2)] = qd0
        return z0, mult, True

    def stoppable(self, q0: FloatArray, qd0: FloatArray, pb: WindowProblem) -> FloatArray:
        """qd0 clipped to the velocity limit and to sqrt(2 a d) toward each side of the
        plan's box (d the distance to it), so the window has a feasible point."""
        lo, hi = pb.box
        a = self.settings.acceleration
        up = np.minimum(self.v_max, np.sqrt(2.0 * a * np.maximum(hi - q0, 0.0)))
        down = np.minimum(self.v_max, np.sqrt(2.0 * a * np.maximum(q0 - lo, 0.0)))
        out: FloatArray = np.clip(qd0, -down, up)
        return out

    def predicted_start(self, inp: ResolverInput, start: float) -> tuple[FloatArray, FloatArray]:
        """The state expected at ``start``: the active plan's there plus the present
        tracking offset (decayed by exp(-k_p (start - t))), else the measured state
        moved on at its velocity."""
        lead = start - inp.t
        plan = self.active
        if plan is not None and plan.start - _EPS_T <= inp.t and start <= plan.end + _EPS_T:
            q_now, _ = plan.at(inp.t)
            q_s, qd_s = plan.at(start)
            decay = float(np.exp(-self.settings.position_gain * lead))
            return q_s + decay * (inp.q - q_now), qd_s
        return inp.q + lead * inp.qd, inp.qd.copy()

    def _replan(self, inp: ResolverInput) -> None:
        s = self.settings
        budget = s.replan_period if s.budget is None else s.budget
        if self.steps == 0:
            if s.global_plan and self.t_final is not None:
                # Before the motion, like a trajectory planner: the whole known horizon.
                self.solve_global(inp.t, inp.q, inp.qd)
            # The plan a controller computes before it moves: installed at once.
            first = self.plan(inp.t, inp.t, inp.q, inp.qd, s.initial_budget)
            self.active = first
            if first is None:
                self._fallback_from = inp.t
        if s.latency:
            start = inp.t + s.replan_period
            q0, qd0 = self.predicted_start(inp, start)
            self.pending = self.plan(inp.t, start, q0, qd0, budget)
            if self.pending is None:
                self._fallback_from = start
        elif self.steps > 0:
            new = self.plan(inp.t, inp.t, inp.q, inp.qd, budget)
            if new is None:
                self._fallback_from = inp.t
            else:
                self.active = new
        self.next_replan = inp.t + s.replan_period

    # ------------------------------------------------------------- the step
    def resolve(self, inp: ResolverInput) -> Resolution:
        t = inp.t
        # Install the plan due now before starting the next solve (which predicts from it).
        if self.pending is not None and t >= self.pending.start - _EPS_T:
            self.active, self.pending = self.pending, None
            self._fallback_from = None
        if t >= self.next_replan - _EPS_T:
            self._replan(inp)
        if self._fallback_from is not None and t >= self._fallback_from - _EPS_T:
            self.active = None
        self.steps += 1
        plan = self.active
        if plan is None or t > plan.end + _EPS_T:
            return self._fallback(inp)
        q_p, qd_p = plan.at(t)
        jac = inp.kin.jacobian
        s = self.settings
        correction = s.correction
        if correction == "auto":
            correction = "task" if self.global_ is None else "blend"
        if correction == "task":
            e = inp.e
        else:  # toward the plan's own task point, x(q_p) - x
            x_p = np.asarray(self.robot.forward_kinematics(q_p))
            e = x_p - inp.kin.x
            if correction == "blend":
                # Where the plan leaves x_d on purpose (a reconfiguration, a large start
                # error) a pull toward x_d would drag the arm back into the local
                # minimum; where it follows x_d the task error is the precise one.
                d = float(np.linalg.norm(x_p - inp.x_d))
                w = min(max(1.0 - d / s.stuck_error, 0.0), 1.0)
                e = w * inp.e + (1.0 - w) * e
        qd_nom = (
            qd_p + s.position_gain * (q_p - inp.q) + damped_inverse(jac, 0.0) @ (self._alpha * e)
        )
        previous = inp.qd if self._prev is None else self._prev
        lb, ub = self.bounds.box(inp.q, inp.dt, previous)
        qd = self._project(qd_nom, jac, lb, ub)
        self._prev = qd
        n = inp.q.size
        return Resolution(qd_ref=qd, w=np.ones(n), e_n=np.zeros(n))

    def _project(
        self, qd_in: FloatArray, jac: FloatArray, lb: FloatArray, ub: FloatArray
    ) -> FloatArray:
        """argmin |J (qd - qd_in)|^2 + mu |qd - qd_in|^2 in [lb, ub] (the safety layer's)."""
        if np.all(qd_in >= lb) and np.all(qd_in <= ub):
            return qd_in.copy()
        hess = jac.T @ jac + self.settings.damping * np.eye(qd_in.size)
        sol = self._solve_qp(hess, -hess @ qd_in, lb=lb, ub=ub, solver="daqp")
        if sol is None or not np.all(np.isfinite(sol)):
            sol = qd_in
        out: FloatArray = np.clip(np.asarray(sol, dtype=float), lb, ub)
        return out

    def _fallback(self, inp: ResolverInput) -> Resolution:
        """safe_qp's law, its rate limit continued from this resolver's last command."""
        self.fallback_steps += 1
        # The fallback's rate window must start from the command actually sent last.
        self.fallback_law._prev = self._prev
        res = self.fallback_law.resolve(inp)
        self._prev = np.asarray(res.qd_ref, dtype=float)
        return res
