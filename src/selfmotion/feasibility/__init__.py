"""A feasibility oracle for benchmark scenarios (docs/feasibility.md).

Does a joint trajectory exist that starts at the scenario's (q0, qd0), stays
inside the joint limits (with a margin) and velocity and acceleration bounds,
and ends within the benchmark's tolerance of x_d(T)? Direct transcription
with IPOPT (casadi, an optional dependency imported lazily) decides
``feasible`` (re-checked independently with Pinocchio), a multi-start static
bound certifies ``infeasible``; the rest is ``unknown``.
"""

__all__: list[str] = []
