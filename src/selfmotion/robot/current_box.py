"""Per-joint torque limits that keep every motor current under its limit.

Success on the WAM counts the motor currents I = A tau (``ArmLimits.current_map``,
A per N m) against ``current`` (3.91 A, the fault of the paper's Section 5.2),
not per-joint torques: the differential pairs J2/J3 and J5/J6 share two motors,
so what one joint may carry depends on its partner. An oracle that bounds each
joint's torque separately needs a box inside that polytope. :func:`current_box`
gives each motor's current limit in equal shares to the joints it drives
(``k_m`` of them):

    tau_j^box = min over motors m with A_mj != 0 of (I_m / k_m) / |A_mj|,

so that sum_j |A_mj| tau_j^box <= I_m for every motor m: any tau with
|tau_j| <= tau_j^box keeps |I_m| <= I_m instantaneously, hence also through the
fault rule's first-order lag (a lag of a signal that never exceeds a level stays
below it). The box is a sufficient condition, not the exact rule: a trajectory
that needs more of one joint of a pair than its share is not found by an oracle
judged on the box (its verdict is then ``unknown``, never a wrong ``feasible``).
On the WAM it gives J1 75.0, J2 50.5, J3 30.0, J4 32.2, J5 and J6 8.95, J7 3.91 N m
(the one-joint-alone ``fault_torques`` are 75.0, 101.0, 60.1, 32.2, 17.9, 17.9, 3.91).
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.validation import FloatArray
from selfmotion.robot.limits import ArmLimits

__all__ = ["current_box", "current_safe_effort"]


def current_box(current_map: FloatArray, current: FloatArray) -> FloatArray:
    """tau^box (N m) per joint (module docstring); +inf for a joint no motor drives."""
    a = np.abs(np.asarray(current_map, dtype=float))
    limit = np.asarray(current, dtype=float)
    drives = a > 0.0
    share = limit / np.maximum(drives.sum(axis=1), 1)  # I_m / k_m
    with np.errstate(divide="ignore"):
        per_motor = np.where(drives, share[:, None] / np.where(drives, a, 1.0), np.inf)
    out: FloatArray = per_motor.min(axis=0)
    return out


def current_safe_effort(limits: ArmLimits) -> FloatArray:
    """The per-joint torque limits (N m) under which ``limits`` hold: ``effort``,
    and for an arm with a motor-current limit also :func:`current_box`."""
    effort = np.asarray(limits.effort, dtype=float).copy()
    if limits.current_map is None or limits.current is None:
        return effort
    out: FloatArray = np.minimum(effort, current_box(limits.current_map, limits.current))
    return out
