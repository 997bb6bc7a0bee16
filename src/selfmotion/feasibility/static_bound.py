"""The static bound: a multi-start estimate of min |x(q) - x*| over a joint box (not a proof).

For a target x* (m) and a box B = [l + m, u - m] (joint limits l, u shrunk
by the margin m, rad), the distance

    d*(B) = min_{q in B} |x(q) - x*|                                  (S)

bounds from below the error |x(q(T)) - x*| of *every* trajectory whose q(T)
stays in B, whatever its timing. (S) is a smooth bound-constrained NLP,
solved here by IPOPT from many starts (q0, a user guess, the box centre and
a Latin hypercube over B). A multi-start local solve returns the smallest
*local* minimum it found, which is an upper estimate of d*(B): a start that
misses the basin of the global minimum overstates the distance. So a bound
above the tolerance means "no start found a configuration within
tolerance", not a proof (docs/feasibility.md).

``reachable_box`` shrinks B further to the joints' reachable set in time T
under |qd_i| <= v_i and |qdd_i| <= a_i from (q0, qd0): joint i can move at
most D_i^+ upward,

    t_1 = (v_i - qd0_i) / a_i,
    D_i^+ = qd0_i T + a_i T^2 / 2                   if t_1 >= T,
    D_i^+ = qd0_i t_1 + a_i t_1^2 / 2 + v_i (T - t_1)   otherwise,

and D_i^- likewise with -qd0_i (with no acceleration bound, a_i = inf, D_i^+ =
v_i T), so d* over B ∩ [q0 - D^-, q0 + D^+] bounds the
final error of every trajectory that respects the velocity and acceleration
bounds, too.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.stats import qmc

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.interrupts import surfaced_sigint
from selfmotion.core.validation import FloatArray
from selfmotion.feasibility._casadi import require_casadi
from selfmotion.feasibility.casadi_fk import fk_expression
from selfmotion.robot.cache import per_robot
from selfmotion.robot.model import RobotModel

__all__ = [
    "AT_BOUND_TOL",
    "StaticBound",
    "StaticBoundSolver",
    "reachable_box",
    "solver_for",
    "unreachable_targets",
]

AT_BOUND_TOL = 1e-6  # rad: a joint this close to its box bound at the minimiser is "limiting"


@dataclass(frozen=True)
class StaticBound:
    """Result of (S): ``distance`` (m) at ``q`` (rad); ``limiting``: 1-based joints at a
    bound of the box at q; ``starts``: starts tried; ``converged``: starts IPOPT
    solved; ``solve_time`` (s)."""

    distance: float
    q: FloatArray
    limiting: tuple[int, ...]
    starts: int
    converged: int
    solve_time: float


def _ipopt_options(max_iter: int) -> dict[str, Any]:
    return {
        "print_time": False,
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "ipopt.max_iter": max_iter,
        "ipopt.tol": 1e-12,
    }


class StaticBoundSolver:
    """IPOPT on (S) for one arm, built once and reused for every target and box."""

    def __init__(self, robot: RobotModel) -> None:
        ca = require_casadi()
        self.robot = robot
        q = ca.SX.sym("q", robot.n)
        target = ca.SX.sym("target", 3)
        e = fk_expression(robot, q) - target
        self._solver = ca.nlpsol(
            "static_bound",
            "ipopt",
            {"x": q, "p": target, "f": ca.dot(e, e)},
            _ipopt_options(200),
        )

    def box(self, margin: float) -> tuple[FloatArray, FloatArray]:
        """[l + m, u - m] (rad); raise if the margin empties it."""
        lo = self.robot.lower + margin
        hi = self.robot.upper - margin
        if np.any(lo > hi):
            raise SelfmotionError(f"margin {margin} rad leaves no room inside the joint limits")
        return lo, hi

    def solve(
        self,
        target: FloatArray,
        lo: FloatArray,
        hi: FloatArray,
        starts: int = 32,
        guesses: tuple[FloatArray, ...] = (),
        seed: int = 0,
    ) -> StaticBound:
        """min over q in [lo, hi] of |x(q) - target| from ``guesses``, the centre of the
        box and a Latin hypercube, ``starts`` in all."""
        t0 = time.perf_counter()
        cands = [np.clip(g, lo, hi) for g in guesses] + [0.5 * (lo + hi)]
        extra = max(starts - len(cands), 0)
        if extra:
            unit = qmc.LatinHypercube(d=lo.size, seed=seed).random(extra)
            cands += list(lo + unit * (hi - lo))
        best_f, best_q, converged = np.inf, cands[0], 0
        for q_start in cands:
            with surfaced_sigint():  # IPOPT would take a Ctrl-C as "stop this solve"
                sol = self._solver(x0=q_start, p=target, lbx=lo, ubx=hi)
            if self._solver.stats()["success"]:
                converged += 1
            f = float(sol["f"])
            if f < best_f:
                best_f, best_q = f, np.asarray(sol["x"], dtype=float).reshape(-1)
        at_bound = (best_q - lo < AT_BOUND_TOL) | (hi - best_q < AT_BOUND_TOL)
        return StaticBound(
            distance=float(np.sqrt(max(best_f, 0.0))),
            q=best_q,
            limiting=tuple(int(i) + 1 for i in np.flatnonzero(at_bound)),
            starts=len(cands),
            converged=converged,
            solve_time=time.perf_counter() - t0,
        )


def reachable_box(
    q0: FloatArray,
    qd0: FloatArray,
    t_final: float,
    v_max: FloatArray,
    a_max: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """[q0 - D^-, q0 + D^+]: every q(T) a trajectory with |qd| <= v, |qdd| <= a can reach
    (rad; see the module docstring)."""

    def travel(v0: FloatArray) -> FloatArray:
        with np.errstate(invalid="ignore"):
            t1 = np.clip((v_max - v0) / a_max, 0.0, None)
            short = v0 * t_final + 0.5 * a_max * t_final**2
            long = v0 * t1 + 0.5 * a_max * t1**2 + v_max * (t_final - t1)
        d: FloatArray = np.where(t1 >= t_final, short, long)
        # no acceleration bound (the limits criterion): the velocity bound from t = 0
        d = np.where(np.isinf(a_max), v_max * t_final, d)
        return d

    return q0 - travel(-qd0), q0 + travel(qd0)


_SOLVERS: dict[int, tuple[RobotModel, StaticBoundSolver]] = {}


def solver_for(robot: RobotModel) -> StaticBoundSolver:
    """A StaticBoundSolver of ``robot``, built once per model object."""
    return per_robot(_SOLVERS, robot, StaticBoundSolver)


def unreachable_targets(
    robot: RobotModel,
    targets: FloatArray,
    q0: FloatArray,
    margin: float = 1e-3,
    tolerance: float = 0.01,
    starts: int = 8,
) -> list[int]:
    """Rows of ``targets`` (k, 3) whose static bound (S) over the margin box is >= tolerance.

    Each target is tried from q0, the previous target's minimiser, the box centre and
    a Latin hypercube (``starts`` in all); the same caveat as for (S) applies.
    """
    solver = solver_for(robot)
    lo, hi = solver.box(margin)
    bad: list[int] = []
    guess = q0
    for i, target in enumerate(np.asarray(targets, dtype=float)):
        res = solver.solve(target, lo, hi, starts=starts, guesses=(q0, guess), seed=i)
        guess = res.q
        if res.distance >= tolerance:
            bad.append(i)
    return bad
