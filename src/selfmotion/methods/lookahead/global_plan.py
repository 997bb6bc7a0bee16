"""The plan over the whole known task, before the motion (selfmotion.methods.lookahead).

x_d(t) is known over [0, T] in advance, so the resolver solves the oracle's
transcription (selfmotion.feasibility.transcription) over all of it, on the
window's box and knot spacing h, in stages: (1) tracking (w_T, rho of the
windows), again from a limit-centred rollout when the plan leaves the path;
(2) the final error alone; (3) the final error alone from a path toward a goal
configuration; (4) tracking again with 100 w_T; and (5), when the kept plan
reaches x_d(T) only by leaving the path (its knot error rises more than
``stuck_error`` above its running minimum), tracking with |qd(T)| <=
``arrival_velocity``, after which the windows follow its joint path."""

from __future__ import annotations

from typing import Any

import numpy as np

from selfmotion.core.validation import FloatArray
from selfmotion.feasibility.transcription import Transcription, first_guess
from selfmotion.methods.lookahead.events import PlanEvent
from selfmotion.methods.lookahead.plan import Plan
from selfmotion.methods.lookahead.window_problem import _cached, _problem_key
from selfmotion.methods.lookahead.window_solve import WindowPlanner

__all__ = ["GlobalPlanner"]


class GlobalPlanner(WindowPlanner):
    """The global plan's solve, in the oracle's stages."""

    def _global_transcription(self, big_n: int) -> Transcription:
        """The oracle's transcription over ``big_n`` knots of the window's h (cached)."""
        if self._global_tr is None or self._global_tr.knots != big_n:
            s, h = self.settings, self.problem.h
            rows, length = self.plan_rows, self.length
            self._global_tr = _cached(
                ("global", big_n, h, s.global_max_iter, s.global_tol, *_problem_key(rows, length)),
                self.robot,
                lambda: Transcription(
                    self.robot,
                    big_n,
                    big_n * h,
                    s.global_max_iter,
                    tol=s.global_tol,
                    constr_viol_tol=1e-8,
                    torque_rows=rows,
                    orientation_length=length,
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
                z0, xd, weights, q0, qd0, box, self.v_max, self.a_max, v_final,
                row_max=self.row_max,
            )  # fmt: skip
            iters += tr.last_iterations
            ok, q, qd, u = self.check_plan(q0, qd0, z, tr)
            if ok:
                plan = Plan(t, h, q, qd, u, z, np.zeros(0), np.zeros(0), tr)
                if self.aims.pose:
                    err = np.array([self.aims.distance(qk, xd[:, k]) for k, qk in enumerate(q.T)])
                else:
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
        self.following = s.follow_weight > 0.0 and self.global_reaches and best[4] > s.stuck_error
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
