"""Reach of a serial arm: an upper bound on how far the task point gets from the first joint."""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray
from selfmotion.robot.model import RobotModel
from selfmotion.scenarios.trajectory import Trajectory

__all__ = ["check_reachable", "reach_bound"]


def reach_bound(robot: RobotModel) -> tuple[FloatArray, float]:
    """(o_1, R): the first joint's origin (m) and R = sum_i |o_{i+1} - o_i| + |x - o_n|.

    The distance between consecutive joint origins does not depend on q, so
    |x(q) - o_1| <= R for every q (triangle inequality): a target farther than
    R from o_1 is unreachable. R over-estimates the true reach.
    """
    m, d = robot.model, robot.data
    q = 0.5 * (robot.lower + robot.upper)
    pin.forwardKinematics(m, d, q)
    pin.updateFramePlacement(m, d, robot.ee_id)
    origins = [np.array(d.oMi[j].translation) for j in range(1, m.njoints)]
    origins.append(np.array(d.oMf[robot.ee_id].translation))
    total = sum(float(np.linalg.norm(b - a)) for a, b in itertools.pairwise(origins))
    return origins[0], total


def check_reachable(
    robot: RobotModel,
    trajectory: Trajectory,
    t_final: float,
    samples: int = 200,
    margin: float = 1.0,
) -> None:
    """Raise SelfmotionError if some x_d(t), t in [0, t_final], lies beyond margin * R."""
    base, reach = reach_bound(robot)
    for t in np.linspace(0.0, t_final, samples):
        x, _ = trajectory(float(t))
        dist = float(np.linalg.norm(x - base))
        if dist > margin * reach:
            raise SelfmotionError(
                f"the target x_d({t:.3g} s) = {np.round(x, 4).tolist()} m is {dist:.3f} m from the "
                f"first joint, beyond the arm's reach ({margin * reach:.3f} m): unreachable"
            )
