"""The lookahead resolver (selfmotion.methods.lookahead): when to replan, which
plan is tracked, and the tracking law.

**Real time.** The plan for [t_k+1, t_k+1 + H] is computed at t_k from the state
predicted at t_k+1 = t_k + replan_period (``latency=True``): the current plan's
state there plus the present tracking offset, decayed by exp(-k_p (t_k+1 - t_k))
(or the measured state moved on at its velocity). ``timing="measured"`` (the
default): a solve that took X s (on ``clock``, wall time by default) returns at
t_k + X, as it would beside the arm, so its plan is installed at max(t_k+1, t_k + X)
and the previous plan (or the fallback) keeps running until then; a solve that
fails is known at t_k + X, the fallback starts at max(t_k+1, t_k + X); the next
replan starts at the first period tick at or after t_k + X (one planner, busy until
its solve returns). ``timing="stepped"`` (the model before issue 21): installed at
t_k+1, a solve over its budget discarded (fallback from t_k+1), a replan every
period. The very first plan (and the global plan before it) is installed at once.
While no plan is active, safe_qp's law is used.

**Tracking law** (every control step):

    qd_nom = qd_p(t) + k_p (q_p(t) - q) + J^+ (alpha e),
    e = x_d - x                                  (no global plan, or correction "task")
    e = w (x_d - x) + (1 - w) (x(q_p) - x),  w = clip(1 - |x(q_p) - x_d| / stuck_error, 0, 1)
                                             (with a global plan: correction "blend")

projected into the safe joint box of :mod:`selfmotion.methods.joint_bounds` in the
task metric, argmin |J (qd - qd_nom)|^2 + mu |qd - qd_nom|^2 in the box; with
``torque_limits`` (``torque_lookahead``) in torque_qp's command box and under the rows
of this step's torque map as well (``TorqueQpResolver.project``, its stages), the
plain box projection only where every stage fails."""

from __future__ import annotations

import numpy as np

from selfmotion.core.validation import FloatArray
from selfmotion.methods.base import Resolution, ResolverInput
from selfmotion.methods.common import damped_inverse, task_gain
from selfmotion.methods.dls import DlsSettings, variable_damping
from selfmotion.methods.lookahead.global_plan import GlobalPlanner
from selfmotion.methods.lookahead.settings import _EPS_T

__all__ = ["LookaheadResolver", "tracking_damping"]


def tracking_damping(jac: FloatArray, schedule: DlsSettings | None) -> float:
    """lambda (m/rad) of the tracking law's J^# = J^T (J J^T + lambda^2 I)^-1: ``dls``'s
    :func:`~selfmotion.methods.dls.variable_damping` under ``schedule``
    (:meth:`LookaheadSettings.tracking_schedule`: lambda0 sqrt(1 - (sigma_min /
    eps)^2) for sigma_min < eps, else 0); None: 0, the undamped inverse.

    Undamped, the correction J^+ (alpha e) grows as 1 / sigma_min: on a pose task the
    WAM's 6 x 7 Jacobian passes sigma_min = 0.004 m/rad on wam7-0199-pose_path
    (seed 0), where a 3 mm error became about 1 rad/s of joint motion that cancelled
    the plan's own velocity, and the arm drifted off the plan to 10.3 mm at T
    (docs/baselines.md, "lookahead"). 0 wherever sigma_min >= eps, so the law is the
    undamped one there, to the bit."""
    return 0.0 if schedule is None else variable_damping(jac, schedule)


class LookaheadResolver(GlobalPlanner):
    """The receding-horizon planner and its tracking law (package docstring)."""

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
        measured = s.timing == "measured"
        if s.budget is not None:
            budget = s.budget
        else:
            budget = float("inf") if measured else s.replan_period
        if self.steps == 0:
            if s.global_plan and self.t_final is not None:
                # Before the motion, like a trajectory planner: the whole known horizon.
                self.solve_global(inp.t, inp.q, inp.qd)
            # The plan a controller computes before it moves: installed at once.
            first = self.plan(inp.t, inp.t, inp.q, inp.qd, s.initial_budget, at_once=True)
            self.active = first
            if first is None:
                self._fallback_from = inp.t
        if measured:
            self._replan_measured(inp, budget)
            return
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

    def _replan_measured(self, inp: ResolverInput, budget: float) -> None:
        """One replan under ``timing="measured"`` (module docstring): the plan arrives
        when its solve would have returned; the planner is busy until then."""
        s = self.settings
        start = inp.t + s.replan_period if s.latency else inp.t
        if s.latency:
            q0, qd0 = self.predicted_start(inp, start)
        else:
            q0, qd0 = inp.q, inp.qd
        plan = self.plan(inp.t, start, q0, qd0, budget)
        event = self.events[-1]
        busy = min(event.solve_time, budget)
        if plan is None:
            self._fallback_from = max(start, inp.t + busy)
        else:
            self.pending, self.pending_at = plan, event.arrival
        ticks = max(1, int(np.ceil(busy / s.replan_period - 1e-9)))
        self.next_replan = inp.t + ticks * s.replan_period

    def resolve(self, inp: ResolverInput) -> Resolution:
        t = inp.t
        # Install the plan due now before starting the next solve (which predicts from it).
        due = self.pending_at if self.settings.timing == "measured" else None
        if self.pending is not None and t >= (self.pending.start if due is None else due) - _EPS_T:
            self.active, self.pending = self.pending, None
            self._fallback_from = None
        if due is not None and self._fallback_from is not None:
            # Measured timing: a fallback due now starts before the next solve can move
            # it (under "stepped" a run of failed solves kept pushing it on).
            if t >= self._fallback_from - _EPS_T:
                self.active = None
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
        elif self.aims.pose:
            e, d = self._toward_plan_pose(inp, q_p)
            if correction == "blend":
                w = min(max(1.0 - d / s.stuck_error, 0.0), 1.0)
                e = w * inp.e + (1.0 - w) * e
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
        gain = task_gain(self._alpha, e.size)
        lam = tracking_damping(jac, self._tracking)
        qd_nom = qd_p + s.position_gain * (q_p - inp.q) + damped_inverse(jac, lam) @ (gain * e)
        previous = inp.qd if self._prev is None else self._prev
        qd = None
        if self.torque_law is not None and inp.torque is not None:
            # torque_limits: torque_qp's box, command box and this step's torque rows,
            # in the same task metric (its stages give every step a command)
            hess = jac.T @ jac + s.damping * np.eye(inp.q.size)
            qd = self.torque_law.project(inp, inp.torque, hess, -hess @ qd_nom, previous)
        if qd is None:
            lb, ub = self.bounds.box(inp.q, inp.dt, previous)
            qd = self._project(qd_nom, jac, lb, ub)
        self._prev = qd
        n = inp.q.size
        return Resolution(qd_ref=qd, w=np.ones(n), e_n=np.zeros(n))

    def _toward_plan_pose(self, inp: ResolverInput, q_p: FloatArray) -> tuple[FloatArray, float]:
        """On a pose task: the task's error rows toward the plan's pose at q_p (its own
        rows, frame and weights, selfmotion.tasks.pose), and the distance d of that pose
        from x_d (m, selfmotion.methods.lookahead.targets)."""
        kin = self.robot.kinematics(inp.q)
        assert kin.rotation is not None and kin.angular is not None
        hand_p, x_p = self.aims.hand_pose(q_p)
        terms = self.task.terms(
            kin.x, kin.rotation, kin.jacobian, kin.angular, x_p, np.zeros(6)
        )
        d = self.aims.gap(hand_p, self.aims.of(np.asarray(inp.x_d, dtype=float)))
        return np.asarray(terms.error, dtype=float), d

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
