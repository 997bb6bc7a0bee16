"""The reconfiguration's goal configuration (selfmotion.methods.lookahead): a q in
the plan's box with |x(q) - x_d(t_N)| < stuck_error / 2, from

    min_q |x(q) - target|^2,   q in the plan's box      (IPOPT, casadi FK),

continued from the previous goal, else a multi-start over the hint and a seeded
Latin hypercube of ``goal_starts`` points, ``goal_batch`` starts per call."""

from __future__ import annotations

import numpy as np
from scipy.stats import qmc

from selfmotion.core.validation import FloatArray
from selfmotion.feasibility._casadi import require_casadi
from selfmotion.feasibility.casadi_fk import fk_expression, pose_expression
from selfmotion.feasibility.casadi_orientation import chordal_error
from selfmotion.methods.lookahead.state import ResolverState

__all__ = ["GoalSearch"]


class GoalSearch(ResolverState):
    """The goal-configuration search of the window's and the global plan's
    reconfiguration."""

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
        """min |x(q) - target|^2 over the plan's box from q_start: (q, distance); on a
        pose task min d^2 = |x - p_d|^2 + L^2 psi(R, R_d) (methods.lookahead.targets)."""
        if self._goal_solver is None:
            ca = require_casadi()
            qs = ca.SX.sym("q", self.robot.n)
            p = ca.SX.sym("p", self.aims.rows)
            if self.length is None:
                e = fk_expression(self.robot, qs) - p
                f = ca.dot(e, e)
            else:
                x_q, rot_q = pose_expression(self.robot, qs)
                f = ca.sumsqr(x_q - p[:3]) + self.length**2 * chordal_error(
                    rot_q, ca.reshape(p[3:], 3, 3)
                )
            self._goal_solver = ca.nlpsol(
                "lookahead_goal",
                "ipopt",
                {"x": qs, "p": p, "f": f},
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
