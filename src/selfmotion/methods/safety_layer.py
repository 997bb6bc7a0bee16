"""A safety layer around any velocity-level resolver: the closest command, in the
task, that keeps the actual joint positions a margin inside their limits.

Given the inner method's reference qd_in (rad/s) at the measured state, the
layer returns

    qd = argmin  |J (qd - qd_in)|^2 + mu |qd - qd_in|^2
         s.t.    lb(q) <= qd <= ub(q)

with the box of :mod:`selfmotion.methods.joint_bounds`: per joint a margin
inside the limits, the braking-distance bound sqrt(2 a d) on the actual
position, the one-step bound d / dt, the velocity limit and (by default) the
rate limit |qd_k - qd_{k-1}| <= a dt on the layer's own output, so that the
M qdd_ref feed-forward of (41) stays below M a.

Why this objective: the first term keeps the end-effector velocity J qd as
close as the box allows to the one the inner method asked for (the task is
what the benchmark scores); when a joint is clipped the others take over its
share of the task through the redundancy. The second term (mu = 1e-3 m^2 by
default, small against the eigenvalues of J^T J, 0.003-1 m^2 on the WAM) makes
the problem strictly convex and, among the commands with the same task
velocity, picks the one nearest the inner's, so the inner's null-space motion
(its joint-limit or manipulability term) is kept where it is feasible. When
qd_in is inside the box the solution is qd_in itself, and the layer is the
identity (no QP is solved). The QP has n variables and box constraints only;
it is solved by qpsolvers with daqp, as the QP baseline is. Should the solver
fail, the command is qd_in clipped into the box (safety before the task).

Obstacles (``use_clearance``): the velocity damper of
:mod:`selfmotion.methods.obstacle_constraint`, G qd <= h (G = -grad d_k,
h = xi (d_k - d_s) / (d_i - d_s) for the pairs nearer than d_i), joins the
box; the layer is the identity when qd_in meets both. If the QP is
infeasible it is solved again with h clipped at 0 (do not approach), then with
a slack on the rows (obstacle_constraint.solve_with_damper); if that fails too
(an empty box), qd_in clipped into the box (as without obstacles).

The rate limit starts, at the first step after ``reset``, from the measured
joint velocity. The inner's weights w and null-space error e_n are passed
through; a non-OK inner answer (singular, invalid state) is passed through
unchanged, so the run stops as it would without the layer.

Compiled form (``kernel_spec``): methods/safety_layer_kernel.py, the inner
method's kernel and then the same box, identity test and QP (with the damper
rows and their stages) solved by core.qp_dense (Goldfarb-Idnani) in numba, for
an inner resolver whose kernel has a layer kernel (WLN, the APF resolvers:
safe_wln, safe_proposed). The Python path keeps ``solver`` (daqp through
qpsolvers by default, its results unchanged); ``solver=COMPILED_SOLVER`` runs
the kernel on the Python path too. docs/safe_qp_compiled.md ("the safety
layer") gives the measured agreement.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.qp_dense import max_iterations
from selfmotion.core.status import INVALID_STATE, NO_RULE, OK
from selfmotion.core.validation import FloatArray
from selfmotion.methods.base import Resolution, Resolver, ResolverInput, StepStatus
from selfmotion.methods.common import call_kernel, task_gain
from selfmotion.methods.joint_bounds import BoundSettings, JointBounds
from selfmotion.methods.kernel import KernelSpec
from selfmotion.methods.obstacle_constraint import (
    ClearanceRows,
    DamperSettings,
    damper_rows,
    solve_with_damper,
)
from selfmotion.methods.safety_layer_kernel import (
    HEAD,
    LAYER_KERNELS,
    NO_STAGE,
    layer_memory_size,
)

__all__ = ["COMPILED_SOLVER", "SafeResolver", "SafetyLayerSettings", "qp_solver"]

# The solver name that runs the compiled kernels (core.qp_dense) on the Python path too.
COMPILED_SOLVER = "goldfarb_idnani"

# The stage names of solve_with_damper, by the code the layer kernel keeps in memory.
_STAGES = ("exact", "clipped", "slack", "failed")


@dataclass(frozen=True)
class SafetyLayerSettings:
    """bounds: margin, braking acceleration, rate limit; damping mu (m^2, > 0);
    solver: a qpsolvers name for the Python path, or COMPILED_SOLVER (the kernel's);
    the compiled path always uses the kernel's."""

    bounds: BoundSettings = field(default_factory=BoundSettings)
    damping: float = 1e-3
    solver: str = "daqp"
    damper: DamperSettings = field(default_factory=DamperSettings)

    def __post_init__(self) -> None:
        if not np.isfinite(self.damping) or self.damping <= 0.0:
            raise SelfmotionError("damping must be a finite number > 0")


def qp_solver(name: str):  # type: ignore[no-untyped-def]
    """qpsolvers.solve_qp, after checking that solver ``name`` is installed."""
    try:
        import qpsolvers
    except ImportError:  # pragma: no cover - qpsolvers is a dependency
        raise SelfmotionError("the safety layer needs the 'qpsolvers' package") from None
    if name not in qpsolvers.available_solvers:
        raise SelfmotionError(
            f"QP solver {name!r} is not installed; available: "
            f"{', '.join(sorted(qpsolvers.available_solvers))}"
        )
    return qpsolvers.solve_qp


class SafeResolver:
    """``inner`` with its command projected into the safe box (module docstring)."""

    def __init__(
        self,
        inner: Resolver,
        lower: FloatArray,
        upper: FloatArray,
        settings: SafetyLayerSettings | None = None,
        velocity_limit: FloatArray | None = None,
        name: str | None = None,
    ) -> None:
        self.inner = inner
        self.settings = settings or SafetyLayerSettings()
        self.bounds = JointBounds(lower, upper, velocity_limit, self.settings.bounds)
        self.name = name or f"safe_{inner.name}"
        self._compiled = self.settings.solver == COMPILED_SOLVER
        self._solve_qp = None if self._compiled else qp_solver(self.settings.solver)
        self._prev: FloatArray | None = None
        # the kernel's memory (layer_memory_size, then the inner kernel's), used by the
        # COMPILED_SOLVER path; the compiled loop hands its final memory back here
        self.memory = np.zeros(0)
        self.last_active = np.zeros(self.bounds.lower.size, dtype=bool)
        self.clearance: ClearanceRows | None = None
        self.last_stage = ""  # solve_with_damper's stage of the last step with rows

    @property
    def task_alpha(self) -> tuple[float, ...] | None:
        """The inner's task gain alpha (1/s), which the layer's compiled form tracks
        with (None if the inner has none)."""
        return getattr(getattr(self.inner, "settings", None), "alpha", None)

    def use_clearance(self, rows: ClearanceRows | None) -> None:
        """Constrain the obstacle distances in these subtask rows (module docstring);
        an inner resolver that takes them is given them too."""
        self.clearance = rows
        inner_use = getattr(self.inner, "use_clearance", None)
        if inner_use is not None:
            inner_use(rows)

    def reset(self) -> None:
        self.inner.reset()
        self._prev = None
        self.memory[:] = 0.0

    def kernel_spec(self, n: int) -> KernelSpec | None:
        """The layer kernel around the inner's (safety_layer_kernel: p = [HEAD scalars,
        q_min, q_max, qd_max, the inner's p], memory [the layer's, the inner's]); None
        when the inner has no compiled form or no layer kernel is written for it."""
        inner_fn = getattr(self.inner, "kernel_spec", None)
        inner = None if inner_fn is None else inner_fn(n)
        kernel = None if inner is None else LAYER_KERNELS.get(inner.kernel)
        if inner is None or kernel is None:
            return None
        b = self.bounds
        s = self.settings
        rows = self.clearance
        if n != b.lower.size:
            raise SelfmotionError(f"the layer has {b.lower.size} joints, not {n}")
        clear = [0.0, 0.0, 0.0, 0.0, 1.0] if rows is None else [
            1.0, float(rows.start), float(rows.stop), rows.d_safe, rows.length_scale
        ]
        k = 0 if rows is None else rows.stop - rows.start
        head = [s.damping, b.settings.margin, b.settings.accel_max,
                float(b.settings.rate_limit), b.settings.rate]  # fmt: skip
        # the cap of the largest problem, the slack stage's (n + k variables, 2 (n + k) + k rows)
        head += [float(max_iterations(n + k, 2 * (n + k) + k))]
        head += [*clear, s.damper.d_safe, s.damper.d_influence, s.damper.xi]
        assert len(head) == HEAD
        params = np.concatenate(
            [head, b.lower, b.upper, b.velocity_limit, np.asarray(inner.params, dtype=float)]
        )
        return KernelSpec(kernel, params, layer_memory_size(n) + inner.memory_size)

    def _resolve_compiled(self, inp: ResolverInput) -> Resolution:
        """The layer kernel on the Python path (solver COMPILED_SOLVER)."""
        n = inp.q.size
        spec = self.kernel_spec(n)
        if spec is None:
            raise SelfmotionError(
                f"solver {COMPILED_SOLVER!r}: the inner method {self.inner.name!r} has no "
                "compiled layer kernel"
            )
        if self.memory.size != spec.memory_size:
            self.memory = np.zeros(spec.memory_size)
        alpha = np.asarray(self.task_alpha, dtype=float)
        v = inp.xd_d + task_gain(alpha, inp.e.size) * inp.e
        previous = inp.qd if self.memory[0] == 0.0 else self.memory[1 : 1 + n].copy()
        status, qd, w, e_n = call_kernel(spec.kernel, spec.params, self.memory, inp, v)
        if status in (INVALID_STATE, NO_RULE):
            raise SelfmotionError(f"the inner method {self.inner.name!r} failed (status {status})")
        if status != OK:
            return Resolution(qd_ref=qd, w=w, e_n=e_n, status=StepStatus.SINGULAR,
                              message="the Jacobian is singular: J W^-1 J^T is not positive "
                              "definite")  # fmt: skip
        if self.memory[n + 1] != NO_STAGE:
            self.last_stage = _STAGES[int(self.memory[n + 1])]
        lb, ub = self.bounds.box(inp.q, inp.dt, previous)
        self.last_active = (qd <= lb) | (qd >= ub)
        return Resolution(qd_ref=qd, w=w, e_n=e_n)

    def project(
        self,
        qd_in: FloatArray,
        jac: FloatArray,
        lb: FloatArray,
        ub: FloatArray,
        g: FloatArray | None = None,
        h: FloatArray | None = None,
    ) -> FloatArray:
        """The closest command to qd_in in the box (and G qd <= h when given), in the
        task metric (rad/s)."""
        in_box = bool(np.all(qd_in >= lb) and np.all(qd_in <= ub))
        rows = g is not None and h is not None and g.size > 0
        if in_box and (not rows or bool(np.all(g @ qd_in <= h))):  # type: ignore[operator]
            return qd_in.copy()
        n = qd_in.size
        hess = jac.T @ jac + self.settings.damping * np.eye(n)
        lin = -hess @ qd_in
        if not rows:  # no damper rows: solve_with_damper solves the box QP alone
            g, h = np.empty((0, n)), np.empty(0)
        assert g is not None and h is not None
        solver = self.settings.solver
        assert self._solve_qp is not None  # a qpsolvers solver unless _compiled
        sol, stage = solve_with_damper(self._solve_qp, hess, lin, g, h, lb, ub, solver)
        if rows:
            self.last_stage = stage
        if sol is None:
            sol = qd_in
        # The solver meets the box to its tolerance only.
        out: FloatArray = np.clip(np.asarray(sol, dtype=float), lb, ub)
        return out

    def resolve(self, inp: ResolverInput) -> Resolution:
        if self._compiled:
            return self._resolve_compiled(inp)
        res = self.inner.resolve(inp)
        if res.status is not StepStatus.OK:
            return res
        previous = inp.qd if self._prev is None else self._prev
        lb, ub = self.bounds.box(inp.q, inp.dt, previous)
        qd_in = np.asarray(res.qd_ref, dtype=float)
        g = h = None
        if self.clearance is not None:
            g, h, _ = damper_rows(self.clearance, inp.subtasks, self.settings.damper)
        qd = self.project(qd_in, inp.kin.jacobian, lb, ub, g, h)
        self.last_active = (qd <= lb) | (qd >= ub)
        self._prev = qd
        return Resolution(qd_ref=qd, w=res.w, e_n=res.e_n, status=res.status, message=res.message)
