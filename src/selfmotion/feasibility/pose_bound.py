"""The nearest static pose: multi-start IPOPT on min over q in a box of the pose error.

For a pose scenario the position oracle's static bound (selfmotion.feasibility.
static_bound) bounds the final *position* error, which the radial proof can make
rigorous; it says nothing about the orientation. This solver looks for a
configuration that meets both tolerances at the final target (p*, R*):

    min_{q in B}  |x(q) - p*|^2 + L^2 psi(R(q), R*)            (m^2)

with psi the chordal orientation error and L = tol / theta_tol
(selfmotion.feasibility.casadi_orientation), from the given guesses, the box centre
and a Latin hypercube. Its minimiser starts the pose oracle's stage 3 (a smooth
joint path to it); when no start meets both tolerances the scenario is ``unknown``
unless the position part alone is proved out of reach (the radial bound) or the
orientation is (:func:`orientation_reach_bound`). Like the multi-start static bound
the solver is local: it proves nothing.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.stats import qmc

from selfmotion.core.interrupts import surfaced_sigint
from selfmotion.core.validation import FloatArray
from selfmotion.feasibility._casadi import require_casadi
from selfmotion.feasibility.casadi_fk import pose_expression
from selfmotion.feasibility.casadi_orientation import chordal_error
from selfmotion.robot.chain import SerialChain
from selfmotion.robot.model import RobotModel
from selfmotion.tasks.so3 import log3

__all__ = ["PoseBound", "PoseBoundSolver", "orientation_reach_bound"]


@dataclass(frozen=True)
class PoseBound:
    """The best configuration ``q`` found, its position error (m) and orientation error
    (deg, |log3(R* R(q)^T)| from Pinocchio's FK), the starts tried, and
    ``orientation_bound`` (deg): :func:`orientation_reach_bound` over the same box, a
    proof that the orientation is out of reach when >= the angle tolerance."""

    position_error: float
    orientation_error: float
    q: FloatArray
    starts: int
    solve_time: float
    orientation_bound: float = float("nan")

    def within(self, tolerance: float, angle_tolerance: float) -> bool:
        """Both errors under their tolerances (m, deg): success's test at q."""
        return self.position_error < tolerance and self.orientation_error < angle_tolerance


class PoseBoundSolver:
    """IPOPT on the problem of the module docstring for one arm and one L, built once."""

    def __init__(self, robot: RobotModel, length: float) -> None:
        ca = require_casadi()
        self.robot = robot
        self.length = float(length)
        q = ca.SX.sym("q", robot.n)
        target = ca.SX.sym("target", 12)  # p*, then R* column-major
        x, rot = pose_expression(robot, q)
        f = ca.sumsqr(x - target[:3]) + self.length**2 * chordal_error(
            rot, ca.reshape(target[3:], 3, 3)
        )
        self._solver = ca.nlpsol(
            "pose_bound",
            "ipopt",
            {"x": q, "p": target, "f": f},
            {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
             "ipopt.max_iter": 200, "ipopt.tol": 1e-12},
        )  # fmt: skip

    def errors(self, q: FloatArray, p: FloatArray, rot: FloatArray) -> tuple[float, float]:
        """(|x(q) - p| m, |log3(R R(q)^T)| deg) from Pinocchio's FK."""
        kin = self.robot.kinematics(q)
        assert kin.rotation is not None
        angle = math.degrees(float(np.linalg.norm(log3(rot @ kin.rotation.T))))
        return float(np.linalg.norm(kin.x - p)), angle

    def solve(
        self,
        p: FloatArray,
        rot: FloatArray,
        lo: FloatArray,
        hi: FloatArray,
        starts: int = 32,
        guesses: tuple[FloatArray, ...] = (),
        seed: int = 0,
    ) -> PoseBound:
        """The best start by the cost, its errors judged with Pinocchio (module docstring);
        the orientation bound is taken around the first guess (the scenario's q0)."""
        t0 = time.perf_counter()
        cands = [np.clip(g, lo, hi) for g in guesses] + [0.5 * (lo + hi)]
        extra = max(starts - len(cands), 0)
        if extra:
            unit = qmc.LatinHypercube(d=lo.size, seed=seed).random(extra)
            cands += list(lo + unit * (hi - lo))
        target = np.concatenate([p, rot.ravel(order="F")])
        best_f, best_q = math.inf, cands[0]
        for q_start in cands:
            with surfaced_sigint():  # IPOPT would take a Ctrl-C as "stop this solve"
                sol = self._solver(x0=q_start, p=target, lbx=lo, ubx=hi)
            f = float(sol["f"])
            if f < best_f:
                best_f, best_q = f, np.clip(np.asarray(sol["x"], dtype=float).reshape(-1), lo, hi)
        pos, angle = self.errors(best_q, p, rot)
        bound = math.nan
        if guesses:
            bound = orientation_reach_bound(self.robot, guesses[0], rot, lo, hi)
        return PoseBound(pos, angle, best_q, len(cands), time.perf_counter() - t0, bound)


def orientation_reach_bound(
    robot: RobotModel, q0: FloatArray, rot: FloatArray, lo: FloatArray, hi: FloatArray
) -> float:
    """A rigorous lower bound (deg) of |log3(R* R(q)^T)| over q in [lo, hi] (q0 inside).

    The angle d(A, B) = |log3(A B^T)| is a bi-invariant metric on SO(3), and moving
    revolute joint i by delta multiplies R(q) by a rotation of angle |delta| (on either
    side, conjugated by the fixed placements), so d(R(q), R(q')) <= sum_i |q_i - q'_i|
    over the revolute joints (a prismatic joint turns nothing). Hence for every q in
    the box d(R(q), R*) >= d(R(q0), R*) - sum_i max(q0_i - lo_i, hi_i - q0_i). It proves
    an orientation out of reach only when the box is small (a short horizon under the
    velocity limits); exact up to round-off in log3 (~1e-15 rad).
    """
    kin = robot.kinematics(q0)
    assert kin.rotation is not None
    start = float(np.linalg.norm(log3(rot @ kin.rotation.T)))
    revolute = SerialChain.from_model(robot).arrays[11] == 0.0
    reach = np.maximum(q0 - lo, hi - q0)[revolute]
    return math.degrees(start - float(np.sum(reach)))
