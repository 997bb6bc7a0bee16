"""The QP differential IK of baselines/qp.py with the safe joint-velocity box.

Decision variable qd (rad/s) (the same problem as the ``qp`` baseline's, whose
variable is dq = qd dt, divided by dt^2):

    minimise   |J qd - v|^2 + mu |qd|^2
    subject to lb(q) <= qd <= ub(q)

with v = xd_d + alpha e and the box of :mod:`selfmotion.methods.joint_bounds`
in place of the pink/mink box gamma (q^min - q) / dt <= qd <= gamma (q^max - q) / dt:
a margin inside the limits, the braking-distance bound sqrt(2 a d) on the
actual position, the one-step bound d / dt, the velocity limit and (by
default) the rate limit on the command. The gamma box lets a joint run up to
the limit itself (margin 0), where the lag of the dynamic loop carries it
across; this one parks it a margin inside. mu = 1e-6 (m^2) and the solver
(daqp through qpsolvers) are those of ``qp``. ``qp`` itself is unchanged.

Obstacles (``use_clearance``): the velocity damper of
:mod:`selfmotion.methods.obstacle_constraint`, G qd <= h, joins the box
(same parameters and the same fallback as in ``qp``: if infeasible, h clipped
at 0, then a slack on the rows, obstacle_constraint.solve_with_damper; no
reference only if the box itself is empty).

Compiled form (``kernel_spec``): methods/safe_qp_kernel.py, the same box and
QP (with the damper rows and their stages) solved by the dual active-set
solver core.qp_dense (Goldfarb-Idnani) in numba, so the compiled loop and
the real-time step run safe_qp. The Python path keeps ``solver`` (daqp
through qpsolvers by default, its results unchanged); ``solver=
"goldfarb_idnani"`` runs the kernel on the Python path too. docs/safe_qp_compiled.md
gives the choices and the measured agreement.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.qp_dense import max_iterations
from selfmotion.core.status import OK
from selfmotion.core.validation import FloatArray
from selfmotion.methods.base import Resolution, ResolverInput
from selfmotion.methods.common import (
    alpha_vector,
    call_kernel,
    check_limits,
    no_reference,
    task_velocity,
)
from selfmotion.methods.joint_bounds import BoundSettings, JointBounds
from selfmotion.methods.kernel import KernelSpec
from selfmotion.methods.obstacle_constraint import (
    ClearanceRows,
    DamperSettings,
    damper_rows,
    solve_with_damper,
)
from selfmotion.methods.safe_qp_kernel import HEAD, STAGES, memory_size, resolve_safe_qp
from selfmotion.methods.safety_layer import qp_solver

__all__ = ["COMPILED_SOLVER", "SafeQpResolver", "SafeQpSettings"]

# The solver name that runs the compiled kernel (core.qp_dense) on the Python path too.
COMPILED_SOLVER = "goldfarb_idnani"


@dataclass(frozen=True)
class SafeQpSettings:
    """alpha (1/s); bounds: margin, braking acceleration, rate limit; damping mu (m^2);
    solver: a qpsolvers name for the Python path, or COMPILED_SOLVER (the kernel's);
    the compiled path always uses the kernel's."""

    alpha: tuple[float, ...] = (2.0, 2.0, 2.0)
    bounds: BoundSettings = field(default_factory=BoundSettings)
    damping: float = 1e-6
    solver: str = "daqp"
    damper: DamperSettings = field(default_factory=DamperSettings)

    def __post_init__(self) -> None:
        alpha_vector(self.alpha)
        if not np.isfinite(self.damping) or self.damping < 0.0:
            raise SelfmotionError("damping must be a finite number >= 0")


class SafeQpResolver:
    """The QP with the margin / braking / one-step / velocity (/ rate) box."""

    def __init__(
        self,
        lower: FloatArray,
        upper: FloatArray,
        velocity_limit: FloatArray | None = None,
        settings: SafeQpSettings | None = None,
        name: str = "safe_qp",
    ) -> None:
        self.settings = settings or SafeQpSettings()
        self.lower, self.upper = check_limits(lower, upper)
        self.bounds = JointBounds(self.lower, self.upper, velocity_limit, self.settings.bounds)
        self.name = name
        self._alpha = alpha_vector(self.settings.alpha)
        self._compiled = self.settings.solver == COMPILED_SOLVER
        self._solve_qp = None if self._compiled else qp_solver(self.settings.solver)
        self._prev: FloatArray | None = None
        self.memory = np.zeros(memory_size(self.lower.size))
        self.clearance: ClearanceRows | None = None
        self.last_stage = ""  # solve_with_damper's stage of the last step with rows

    def use_clearance(self, rows: ClearanceRows | None) -> None:
        """Constrain the obstacle distances in these subtask rows (module docstring)."""
        self.clearance = rows

    def kernel_spec(self, n: int) -> KernelSpec:
        """resolve_safe_qp's p = [mu, margin, a, rate_limit, rate, max_iter, clearance,
        start, stop, d_safe, L, d_s, d_i, xi, q_min, q_max, qd_max] (its docstring)."""
        if n != self.lower.size:
            raise SelfmotionError(f"the resolver has {self.lower.size} joints, not {n}")
        s = self.settings
        b = s.bounds
        rows = self.clearance
        clear = [0.0, 0.0, 0.0, 0.0, 1.0] if rows is None else [
            1.0, float(rows.start), float(rows.stop), rows.d_safe, rows.length_scale
        ]
        head = [s.damping, b.margin, b.accel_max, float(b.rate_limit), b.rate]
        # the cap of the largest problem, the slack stage's (n + k variables, 2 (n + k) + k rows)
        k = 0 if rows is None else rows.stop - rows.start
        head += [float(max_iterations(n + k, 2 * (n + k) + k))]
        head += [*clear, s.damper.d_safe, s.damper.d_influence, s.damper.xi]
        assert len(head) == HEAD
        params = np.concatenate([head, self.lower, self.upper, self.bounds.velocity_limit])
        return KernelSpec(resolve_safe_qp, params, memory_size(n))

    def reset(self) -> None:
        self._prev = None
        self.memory[:] = 0.0

    def _resolve_compiled(self, inp: ResolverInput) -> Resolution:
        """The kernel on the Python path (solver COMPILED_SOLVER)."""
        v = task_velocity(inp, self._alpha)
        spec = self.kernel_spec(inp.q.size)
        status, qd_ref, w, e_n = call_kernel(spec.kernel, spec.params, self.memory, inp, v)
        if self.clearance is not None:
            self.last_stage = STAGES[int(self.memory[inp.q.size + 1])]
        if status != OK:
            return no_reference(inp, f"the QP solver {COMPILED_SOLVER!r} found no solution")
        return Resolution(qd_ref=qd_ref, w=w, e_n=e_n)

    def resolve(self, inp: ResolverInput) -> Resolution:
        if self._compiled:
            return self._resolve_compiled(inp)
        s = self.settings
        solve = self._solve_qp
        assert solve is not None  # a qpsolvers solver unless _compiled
        n = inp.q.size
        jac = inp.kin.jacobian
        previous = inp.qd if self._prev is None else self._prev
        lb, ub = self.bounds.box(inp.q, inp.dt, previous)
        hess = jac.T @ jac + s.damping * np.eye(n)
        lin = -jac.T @ task_velocity(inp, self._alpha)
        if self.clearance is None:
            sol = solve(hess, lin, lb=lb, ub=ub, solver=s.solver)
        else:
            g, h, _ = damper_rows(self.clearance, inp.subtasks, s.damper)
            sol, self.last_stage = solve_with_damper(solve, hess, lin, g, h, lb, ub, s.solver)
        if sol is None or not np.all(np.isfinite(sol)):
            return no_reference(inp, f"the QP solver {s.solver!r} found no solution")
        qd: FloatArray = np.clip(np.asarray(sol, dtype=float), lb, ub)
        self._prev = qd
        return Resolution(qd_ref=qd, w=np.ones(n), e_n=np.zeros(n))
