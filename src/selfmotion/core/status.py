"""One status code set for every step, stop and run outcome.

Kernels return these as plain ints (numba reads the module-level constants
as compile-time constants); Python code reads them back through
:class:`Status`. They replace the compiled loop's END_* codes, the safety
monitor's RULE_* codes and the resolvers' 0/1/2 return codes.
"""

from __future__ import annotations

from enum import IntEnum

__all__ = [
    "COLLISION",
    "INVALID_STATE",
    "JOINT_LIMIT_LOWER",
    "JOINT_LIMIT_UPPER",
    "MESSAGES",
    "NON_FINITE",
    "NO_RULE",
    "OK",
    "PLANT_NOT_PD",
    "SINGULAR",
    "SOLVER_FAILED",
    "TORQUE_LIMIT",
    "Status",
]


class Status(IntEnum):
    """What a step, a stop or a run ended with."""

    OK = 0
    SINGULAR = 1  # J W^-1 J^T (or J J^T) is not positive definite
    NO_RULE = 2  # no fuzzy rule fired: the input sets do not cover the input
    INVALID_STATE = 3  # the state is outside what the method accepts (q past a limit)
    SOLVER_FAILED = 4  # an inner solver (QP) found no solution
    PLANT_NOT_PD = 5  # the plant's M + h D is not positive definite
    NON_FINITE = 6  # the state became NaN or infinite
    TORQUE_LIMIT = 7  # |tau_i| above its limit
    JOINT_LIMIT_LOWER = 8  # q_i crossed its lower limit
    JOINT_LIMIT_UPPER = 9  # q_i crossed its upper limit
    COLLISION = 10  # a link touched an obstacle or another link (sim/safety.py)

    @property
    def reason(self) -> str:
        """The stop reason string logs and reports use."""
        return _REASONS[self]


_REASONS = {
    Status.OK: "ok",
    Status.SINGULAR: "singular",
    Status.NO_RULE: "no_rule",
    Status.INVALID_STATE: "invalid_state",
    Status.SOLVER_FAILED: "solver_failed",
    Status.PLANT_NOT_PD: "plant_not_pd",
    Status.NON_FINITE: "non_finite",
    Status.TORQUE_LIMIT: "torque_limit",
    Status.JOINT_LIMIT_LOWER: "joint_limit",
    Status.JOINT_LIMIT_UPPER: "joint_limit",
    Status.COLLISION: "collision",
}

# Plain ints for numba kernels.
OK = int(Status.OK)
SINGULAR = int(Status.SINGULAR)
NO_RULE = int(Status.NO_RULE)
INVALID_STATE = int(Status.INVALID_STATE)
SOLVER_FAILED = int(Status.SOLVER_FAILED)
PLANT_NOT_PD = int(Status.PLANT_NOT_PD)
NON_FINITE = int(Status.NON_FINITE)
TORQUE_LIMIT = int(Status.TORQUE_LIMIT)
JOINT_LIMIT_LOWER = int(Status.JOINT_LIMIT_LOWER)
JOINT_LIMIT_UPPER = int(Status.JOINT_LIMIT_UPPER)
COLLISION = int(Status.COLLISION)


MESSAGES: dict[Status, str] = {
    Status.SINGULAR: "the Jacobian is singular: J W^-1 J^T is not positive definite",
    Status.NO_RULE: "no fuzzy rule fired: the input sets do not cover the input",
    Status.INVALID_STATE: "the state is outside what the method accepts",
    Status.SOLVER_FAILED: "the method's inner solver found no solution",
    Status.PLANT_NOT_PD: "the plant's M + h D is not positive definite: check its inertias",
}
