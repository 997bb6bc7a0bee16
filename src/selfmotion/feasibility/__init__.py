"""A feasibility oracle for benchmark scenarios (docs/feasibility.md).

Does a joint trajectory exist that starts at the scenario's (q0, qd0), stays
inside the limits success counts (joint position, velocity, and the torque of
model (3) against the effort limits: the default ``limits`` criterion; the
``kinematic-legacy`` one has a margin and velocity and acceleration bounds
instead), and ends within the benchmark's tolerance of x_d(T)? Direct
transcription with IPOPT (casadi, an optional dependency imported lazily)
decides ``feasible`` (re-checked independently with Pinocchio), a rigorous
radial bound proves ``infeasible``; the rest is ``unknown`` (the legacy
criterion also says ``infeasible`` on an unproved multi-start bound).
"""

__all__: list[str] = []
