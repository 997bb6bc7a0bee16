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

**Real time.** The plan for [t_k+1, t_k+1 + H] is computed at t_k from the state
predicted at t_k+1 = t_k + replan_period (``latency=True``, the default): the
current plan's state there plus the present tracking offset (or the measured
state moved on at its velocity when no plan is active). By default
(``timing="measured"``, issue 21) the simulation does not wait for the solve: a
replan whose solve took X s of wall time (``clock="wall"``) is installed at
max(t_k+1, t_k + X), the previous plan (or the fallback) running meanwhile, and
the next replan starts at the first period tick at or after t_k + X; a failed
solve starts the safety layer's law (``safe_qp``: the QP with the safe box) at
max(t_k+1, t_k + X) until a later plan is installed; a ``budget``, if given, is a
deadline on the same clock. ``timing="stepped"`` is the model before issue 21: a
replan must finish within ``budget`` (default: the replan period) measured in the
process's CPU time (its ``clock`` default), is installed at t_k+1, and one that
fails, fails the re-check or is over budget is discarded, the resolver using
``safe_qp``'s law from t_k+1 on until a later plan is installed.
The very first plan (t = 0, from the measured start state) is installed at
once: it is the plan a real controller computes before it starts moving
(``initial_budget``). Every solve is logged in :attr:`LookaheadResolver.events`
as a :class:`PlanEvent` (t, solve_time, status, fallback, wall_time, ...).
Because solve times are measured, runs under ``timing="measured"`` depend on the
machine's speed and load (a plan's arrival time does), and under ``"stepped"``
they are deterministic only while no solve comes near its budget.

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

**Modules.** :mod:`.settings` (LookaheadSettings), :mod:`.events` (PlanEvent, the
log), :mod:`.plan` (Plan), :mod:`.window_problem` (the window's NLP and the
problem cache), :mod:`.state` (the resolver's state), :mod:`.guesses` (warm and
cold starts), :mod:`.goal` (the goal-configuration search), :mod:`.window_solve`
(one window's solve and re-check), :mod:`.global_plan` (the whole-horizon plan),
:mod:`.resolver` (LookaheadResolver: replanning and the tracking law), :mod:`.targets`
(what the plans aim at: the position, or on a pose task the full pose).

**Pose tasks.** On a task with an orientation (kind "pose") every plan weighs a knot's
error as the pose oracle does, |x - p_d|^2 + L^2 psi(R, R_d) (L = ``orientation_length``,
psi the chordal error), on 12-row targets (p_d, R_d column-major); the goal search,
the rollout (six DLS rows) and the thresholds in metres use the same distance; the
tracking law takes the task's rows. An orientation-only task is refused.

**Torque limits** (``torque_limits``, the method ``torque_lookahead``): the plans bound
the torque rows R tau and the tracking law is torque_qp's projection (docs/torque_qp.md).
"""

from selfmotion.methods.lookahead.resolver import LookaheadResolver
from selfmotion.methods.lookahead.settings import LookaheadSettings
from selfmotion.methods.lookahead.window_problem import WindowProblem

__all__ = ["LookaheadResolver", "LookaheadSettings", "WindowProblem"]
