"""One receding window's solve (selfmotion.methods.lookahead): the start state
moved into the plan's box and its velocity into the braking bound
|qd_i| <= sqrt(2 a d_i) (d_i the distance to the box's side), the targets x_d(t_j)
(held at x_d(T) past the scenario's end; while following a global plan, its hand
x(q_g(t_j))), IPOPT from the warm or cold guess, then the re-check: the solver's
accelerations re-integrated in numpy, the knots within ``DYNAMICS_TOL`` of that
integration and every bound within ``BOUND_TOL``. A plan ending more than
``stuck_error`` from its target gets a second start along q_0 + (q_goal - q_0)
(3 tau^2 - 2 tau^3) toward a goal configuration; the cheaper plan is kept, and a
solve over its budget is discarded. The event says when the plan arrives (``arrival``)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from selfmotion.core.validation import FloatArray
from selfmotion.feasibility.transcription import Transcription, first_guess
from selfmotion.methods.lookahead.events import PlanEvent
from selfmotion.methods.lookahead.goal import GoalSearch
from selfmotion.methods.lookahead.guesses import InitialGuesses
from selfmotion.methods.lookahead.plan import Plan
from selfmotion.methods.lookahead.window_problem import WindowProblem, _cached, _window_key

__all__ = ["BOUND_TOL", "DYNAMICS_TOL", "WindowPlanner"]


# The re-check of a solve: knots within DYNAMICS_TOL of the numpy integration of its
# accelerations (rad, rad/s), bounds to BOUND_TOL (rad, rad/s). IPOPT's iterates meet the
# bounds strictly and the dynamics to its constraint tolerance (1e-8) once converged.
DYNAMICS_TOL = 1e-6


BOUND_TOL = 1e-6


class WindowPlanner(InitialGuesses, GoalSearch):
    """The receding window's solve, its re-check and its reconfiguration start."""

    def targets(self, start: float, pb: WindowProblem | Transcription) -> FloatArray:
        """x_d at the window's knots (3, N+1; on a pose task the 12-row targets of
        selfmotion.methods.lookahead.targets), held at x_d(T) past the scenario's end;
        for a window that follows the global plan, that plan's hand x(q_g(t_j))."""
        h, big_n = pb.h, pb.knots
        out = np.empty((self.aims.rows, big_n + 1))
        follow = isinstance(pb, WindowProblem) and pb.follow and self.global_ is not None
        for j in range(big_n + 1):
            t = start + j * h
            if self.t_final is not None:
                t = min(t, self.t_final)
            if follow:
                assert self.global_ is not None
                out[:, j] = self.aims.hand(self.global_.at(float(t))[0])
            else:
                out[:, j] = self.aims.at(float(t))
        return out

    def window_problem(self) -> WindowProblem:
        """The receding window's NLP: the plain one, or while :attr:`following` the one
        with the global plan's joint path in its cost (built at the first call)."""
        if not self.following:
            return self.problem
        if self._follow_problem is None:
            s, robot = self.settings, self.robot
            rows, length = self.plan_rows, self.length
            self._follow_problem = _cached(
                ("follow", s.horizon, s.knots, _window_key(s, rows, length)),
                robot,
                lambda: WindowProblem(
                    robot, s, s.horizon, s.knots, follow=True, torque_rows=rows,
                    orientation_length=length,
                ),
            )  # fmt: skip
        return self._follow_problem

    def stoppable(self, q0: FloatArray, qd0: FloatArray, pb: WindowProblem) -> FloatArray:
        """qd0 clipped to the velocity limit and to sqrt(2 a d) toward each side of the
        plan's box (d the distance to it), so the window has a feasible point."""
        lo, hi = pb.box
        a = self.settings.acceleration
        up = np.minimum(self.v_max, np.sqrt(2.0 * a * np.maximum(hi - q0, 0.0)))
        down = np.minimum(self.v_max, np.sqrt(2.0 * a * np.maximum(q0 - lo, 0.0)))
        out: FloatArray = np.clip(qd0, -down, up)
        return out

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
        if ok and self.plan_rows is not None:
            ok = self.plan_torque_ratio(q, v, u, h) <= 1.0 + BOUND_TOL
        return ok, q, v, u

    def plan_torque_ratio(self, q: FloatArray, v: FloatArray, u: FloatArray, h: float) -> float:
        """max over the interval starts, midpoints and ends of |R tau| + |R| F_c, the
        share of its limit each torque row needs (1: at the limit), tau = rnea(q, qd, u)
        + B qd by Pinocchio (independent of the NLP's casadi recursion); the plan passes
        with a ratio <= 1, the true limits (the NLP bounds it by plan_effort_fraction)."""
        rows, robot = self.plan_rows, self.robot
        assert rows is not None
        coulomb = np.abs(rows) @ robot.coulomb
        worst = 0.0
        for j in range(u.shape[1]):
            mid_q = q[:, j] + 0.5 * h * v[:, j] + 0.125 * h * h * u[:, j]
            mid_v = v[:, j] + 0.5 * h * u[:, j]
            for qq, vv in ((q[:, j], v[:, j]), (mid_q, mid_v), (q[:, j + 1], v[:, j + 1])):
                tau = pin.rnea(robot.model, robot.data, qq, vv, u[:, j]) + robot.viscous * vv
                worst = max(worst, float(np.max(np.abs(rows @ tau) + coulomb)))
        return worst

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
            z0, xd, q0, qd0, pb.box, self.v_max, self.a_max, mult, terminal, self.row_max
        )
        ok, q, qd, u = self.check_plan(q0, qd0, z, pb)
        if not ok:
            return None, "check_failed" if converged else status, iters, cost
        if not converged and not s.accept_unconverged:
            return None, status, iters, cost
        return Plan(start, pb.h, q, qd, u, z, lam_x, lam_g, pb), status, iters, cost

    def plan(
        self,
        t: float,
        start: float,
        q0: FloatArray,
        qd0: FloatArray,
        budget: float,
        at_once: bool = False,
    ) -> Plan | None:
        """Solve the window starting at ``start`` from (q0, qd0); log the event (with
        its ``arrival``: t for a plan installed ``at_once``, else its start, or under
        ``timing="measured"`` t + the solve time when that is later).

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
        arrival = float("nan")
        if plan is not None:
            self.last_solution = plan
            if at_once:
                arrival = t
            elif s.timing == "measured":
                arrival = max(start, t + elapsed)
            else:
                arrival = start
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
                arrival=arrival,
            )
        )
        return plan

    def end_error(self, plan: Plan, xd: FloatArray) -> float:
        """|x(q_N) - x_d(t_N)| of a plan (m; on a pose task the distance d of
        selfmotion.methods.lookahead.targets)."""
        if self.aims.pose:
            return self.aims.distance(plan.q[:, -1], xd[:, -1])
        x_end = self.robot.forward_kinematics(plan.q[:, -1])
        return float(np.linalg.norm(np.asarray(x_end) - xd[:, -1]))
