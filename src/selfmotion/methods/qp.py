"""QP differential inverse kinematics with hard joint-position and
joint-velocity limits, in the formulation of pink and mink.

Decision variable: the displacement dq = qd dt over one control period (rad).

    minimise   || J dq - v dt ||^2 + mu || dq ||^2 + c_p || dq - k_p (a - q) dt ||^2
    subject to gamma (q^min - q) <= dq <= gamma (q^max - q)     (position limits)
               -qd^max dt <= dq <= qd^max dt                    (velocity limits)

and qd_ref = dq / dt. v = xd_d + alpha e (m/s) is the same closed-loop task
velocity as in the other methods (pink/mink write the task term as
||J dq + gain * error||^2 with error = current - target: the same thing with
gain = alpha dt and a feed-forward term added for a moving target). mu is a
Tikhonov damping (pink's ``damping``); gamma in (0, 1] is the
"configuration limit gain" (Kanoun 2012; 0.5 in pink, 0.95 in mink), which
lets a joint cover only the fraction gamma of its remaining distance to a
limit in one step, so q never crosses a limit in kinematic mode. The posture
term (c_p >= 0, default 0) is the optional "posture task" both libraries
offer, pulling toward the mid-range a. The two box constraints are merged
into one box, lb <= dq <= ub, and solved in the compiled kernel by an exact
primal active-set method (core.box_qp.box_qp; it agrees with daqp through
qpsolvers to 1e-9 on random problems, tests/baselines/test_box_qp.py).

Obstacles (``use_clearance``, set by the benchmark for scenarios with a
scene): the velocity damper of :mod:`selfmotion.methods.obstacle_constraint`
is added as G dq <= h dt (G = -grad d_k, h = xi (d_k - d_s) / (d_i - d_s), for
every pair nearer than d_i). The compiled box QP cannot take general
inequalities, so with clearance rows the resolver has no compiled form
(``kernel_spec`` returns None) and solves the same cost with daqp through
qpsolvers on the Python path; if that QP is infeasible (d_k < d_s and the box
forbids separating fast enough) it is solved again with h clipped at 0 (do not
approach), then the step fails (SOLVER_FAILED) if it still has no solution.

References: S. Caron et al., pink (Python inverse kinematics on Pinocchio),
``pink/solve_ik.py`` and ``pink/limits/configuration_limit.py``; K. Zakka,
mink (on MuJoCo), ``mink/solve_ik.py``; O. Kanoun, F. Lamiraux and P.-B.
Wieber, "Kinematic control of redundant manipulators: generalizing the
task-priority framework to inequality task", IEEE Trans. Robot. 27(4),
785-792, 2011. Known weaknesses: one-step look-ahead, so it can get stuck at
a limit while the task error grows; the velocity limit caps tracking speed;
in dynamic mode the limits hold for qd_ref only, not for the arm, which lags.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from selfmotion.core.box_qp import box_qp
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.jit import njit
from selfmotion.core.status import INVALID_STATE, OK, SOLVER_FAILED
from selfmotion.core.validation import FloatArray, check_positive
from selfmotion.methods.base import Resolution, ResolverInput, StepStatus
from selfmotion.methods.common import (
    alpha_vector,
    call_kernel,
    check_limits,
    no_reference,
    task_velocity,
)
from selfmotion.methods.kernel import KernelSpec
from selfmotion.methods.obstacle_constraint import (
    ClearanceRows,
    DamperSettings,
    damper_rows,
    solve_with_damper,
)

__all__ = ["MAX_ITER_PER_JOINT", "SOLVERS", "QpResolver", "QpSettings", "memory_size", "resolve_qp"]

# The compiled kernel's box-QP solver (core.box_qp.box_qp), the only one.
SOLVERS = ("active_set",)

# Iteration cap of box_qp: a primal active-set method on n bounds needs about
# n to 2 n iterations from a cold start, 1 warm-started.
MAX_ITER_PER_JOINT = 10


@dataclass(frozen=True)
class QpSettings:
    """alpha (1/s); damping mu (dimensionless); gamma: configuration-limit gain in (0, 1];
    posture_cost c_p (>= 0) and posture_gain k_p (1/s); solver: "active_set" (box_qp);
    damper: the obstacle velocity damper (used only with clearance rows)."""

    alpha: tuple[float, ...] = (2.0, 2.0, 2.0)
    damping: float = 1e-6
    gamma: float = 0.5
    posture_cost: float = 0.0
    posture_gain: float = 1.0
    solver: str = "active_set"
    damper: DamperSettings = field(default_factory=DamperSettings)

    def __post_init__(self) -> None:
        alpha_vector(self.alpha)
        if not np.isfinite(self.damping) or self.damping < 0.0:
            raise SelfmotionError("damping must be a finite number >= 0")
        if not 0.0 < self.gamma <= 1.0:
            raise SelfmotionError(f"gamma must be in (0, 1], got {self.gamma}")
        if not np.isfinite(self.posture_cost) or self.posture_cost < 0.0:
            raise SelfmotionError("posture_cost must be a finite number >= 0")
        check_positive(self.posture_gain, "posture_gain")




def memory_size(n: int) -> int:
    """[has_warm_start, active set of the last solve (n; -1 lb, 0 free, +1 ub), iterations]."""
    return n + 2


@njit(cache=True, error_model="numpy")
def resolve_qp(
    p: np.ndarray,
    mem: np.ndarray,
    ws: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    jac: np.ndarray,
    axes: np.ndarray,
    beta: np.ndarray,
    grad: np.ndarray,
    v: np.ndarray,
    dt: float,
    qd_ref: np.ndarray,
    w: np.ndarray,
    e_n: np.ndarray,
) -> int:
    """qd_ref = dq / dt (rad/s), dq (rad) the solution of

        min 1/2 dq^T H dq + f^T dq  s.t.  lb <= dq <= ub,
        H = J^T J + (mu + c_p) I,  f = -J^T v dt - c_p k_p dt (a - q),
        lb = max(gamma (q_min - q), -qd_max dt),  ub = min(gamma (q_max - q), qd_max dt),

    (the module's cost divided by 2; a = the mid-range), solved by
    core.box_qp.box_qp and clipped into [lb, ub]. p = [mu, gamma, c_p, k_p (1/s),
    max_iter, q_min (n), q_max (n), qd_max (n) (rad/s)]; mem = [has_warm_start,
    the last active set (n), the last iteration count]: each solve starts from
    the previous active set (the solution does not depend on it). w = ones,
    e_n = zeros. INVALID_STATE (before solving) if some lb_i > ub_i (q outside
    its limits); SOLVER_FAILED for a non-finite state or a failed solve.
    """
    m, n = jac.shape
    mu = p[0]
    gamma = p[1]
    cp = p[2]
    kp = p[3]
    max_iter = int(p[4])
    lower = p[5 : 5 + n]
    upper = p[5 + n : 5 + 2 * n]
    vmax = p[5 + 2 * n : 5 + 3 * n]
    for i in range(n):
        w[i] = 1.0
        e_n[i] = 0.0
        qd_ref[i] = 0.0
    h = ws[0 : n * n].reshape((n, n))
    f = ws[n * n : n * n + n]
    lb = ws[n * n + n : n * n + 2 * n]
    ub = ws[n * n + 2 * n : n * n + 3 * n]
    x = ws[n * n + 3 * n : n * n + 4 * n]
    target = ws[n * n + 4 * n : n * n + 4 * n + m]
    rest = ws[n * n + 4 * n + m :]
    finite = np.isfinite(dt)
    for i in range(m):
        target[i] = v[i] * dt
        finite = finite and np.isfinite(target[i])
    for i in range(n):
        finite = finite and np.isfinite(q[i])
        for j in range(m):
            finite = finite and np.isfinite(jac[j, i])
    if not finite:
        mem[0] = 0.0
        return SOLVER_FAILED
    for i in range(n):
        for j in range(n):
            s = 0.0
            for k in range(m):
                s += jac[k, i] * jac[k, j]
            h[i, j] = s
        h[i, i] += mu + cp
        s = 0.0
        for k in range(m):
            s += -jac[k, i] * target[k]
        f[i] = s
    if cp > 0.0:
        c = cp * kp * dt
        for i in range(n):
            f[i] = f[i] - c * (0.5 * (lower[i] + upper[i]) - q[i])
    for i in range(n):
        vm = vmax[i] * dt
        a = gamma * (lower[i] - q[i])
        lb[i] = a if a > -vm else -vm
        b = gamma * (upper[i] - q[i])
        ub[i] = b if b < vm else vm
    for i in range(n):
        if lb[i] > ub[i]:
            mem[0] = 0.0
            return INVALID_STATE
    state = mem[1 : 1 + n]
    status, iters = box_qp(h, f, lb, ub, x, state, mem[0] != 0.0, rest, max_iter)
    mem[1 + n] = iters
    if status != OK:
        mem[0] = 0.0
        return SOLVER_FAILED
    for i in range(n):
        if not np.isfinite(x[i]):
            mem[0] = 0.0
            return SOLVER_FAILED
    mem[0] = 1.0
    for i in range(n):
        xi = x[i]
        if xi < lb[i]:
            xi = lb[i]
        if xi > ub[i]:
            xi = ub[i]
        qd_ref[i] = xi / dt
    return OK


class QpResolver:
    """pink/mink-style differential IK as a resolver."""

    def __init__(
        self,
        lower: FloatArray,
        upper: FloatArray,
        velocity_limit: FloatArray,
        settings: QpSettings | None = None,
        name: str = "qp",
    ) -> None:
        self.settings = settings or QpSettings()
        self.lower, self.upper = check_limits(lower, upper)
        self.velocity_limit = np.asarray(velocity_limit, dtype=float)
        if self.velocity_limit.shape != self.lower.shape or not np.all(self.velocity_limit > 0):
            raise SelfmotionError("need one positive velocity limit per joint")
        self.name = name
        self._alpha = alpha_vector(self.settings.alpha)
        if self.settings.solver not in SOLVERS:
            raise SelfmotionError(
                f"QP solver {self.settings.solver!r} is not installed; available: "
                f"{', '.join(SOLVERS)} (the compiled kernel's; qpsolvers only tests it)"
            )
        self.memory = np.zeros(memory_size(self.lower.size))
        self._params = self._spec(self.lower.size).params
        self.clearance: ClearanceRows | None = None
        self.last_stage = ""  # solve_with_damper's stage of the last step with rows

    def use_clearance(self, rows: ClearanceRows | None) -> None:
        """Constrain the obstacle distances in these subtask rows (module docstring)."""
        self.clearance = rows

    def kernel_spec(self, n: int) -> KernelSpec | None:
        """resolve_qp's p = [mu, gamma, c_p, k_p, max_iter, q_min, q_max, qd_max];
        None (no compiled form) with clearance rows: the box QP cannot take them."""
        if self.clearance is not None:
            return None
        return self._spec(n)

    def _spec(self, n: int) -> KernelSpec:
        if n != self.lower.size:
            raise SelfmotionError(f"the resolver has {self.lower.size} joints, not {n}")
        s = self.settings
        head = [s.damping, s.gamma, s.posture_cost, s.posture_gain, MAX_ITER_PER_JOINT * n + 10]
        params = np.concatenate([head, self.lower, self.upper, self.velocity_limit])
        return KernelSpec(resolve_qp, params, memory_size(n))

    @property
    def last_iterations(self) -> int:
        """Active-set iterations of the last solve."""
        return int(self.memory[-1])

    def reset(self) -> None:
        """Forget the warm-start active set."""
        self.memory[:] = 0.0

    def bounds(self, q: FloatArray, dt: float) -> tuple[FloatArray, FloatArray]:
        """The merged box lb <= dq <= ub (rad) of the position and velocity limits."""
        g = self.settings.gamma
        vmax = self.velocity_limit * dt
        lb = np.maximum(g * (self.lower - q), -vmax)
        ub = np.minimum(g * (self.upper - q), vmax)
        return lb, ub

    def _resolve_clearance(self, inp: ResolverInput, v: FloatArray) -> Resolution:
        """The same QP plus the damper rows, by daqp (module docstring)."""
        from selfmotion.methods.safety_layer import qp_solver

        assert self.clearance is not None
        s = self.settings
        q, dt = np.asarray(inp.q, dtype=float), float(inp.dt)
        n = q.size
        jac = inp.kin.jacobian
        lb, ub = self.bounds(q, dt)
        if np.any(lb > ub):
            i = int(np.flatnonzero(lb > ub)[0])
            return no_reference(
                inp,
                f"q_{i + 1} is outside its limits: the QP is infeasible",
                status=StepStatus.INVALID_STATE,
            )
        hess = jac.T @ jac + (s.damping + s.posture_cost) * np.eye(n)
        lin = -jac.T @ (v * dt)
        if s.posture_cost > 0.0:
            lin = lin - s.posture_cost * s.posture_gain * dt * (0.5 * (self.lower + self.upper) - q)
        g, h, _ = damper_rows(self.clearance, inp.subtasks, s.damper)
        sol, self.last_stage = solve_with_damper(
            qp_solver("daqp"), hess, lin, g, h * dt, lb, ub, "daqp"
        )
        if sol is None:
            return no_reference(inp, "the QP with the obstacle damper has no solution (daqp)")
        dq = np.clip(np.asarray(sol, dtype=float), lb, ub)
        return Resolution(qd_ref=dq / dt, w=np.ones(n), e_n=np.zeros(n))

    def resolve(self, inp: ResolverInput) -> Resolution:
        v = task_velocity(inp, self._alpha)
        if self.clearance is not None:
            return self._resolve_clearance(inp, v)
        status, qd_ref, w, e_n = call_kernel(resolve_qp, self._params, self.memory, inp, v)
        if status == INVALID_STATE:
            lb, ub = self.bounds(inp.q, inp.dt)
            i = int(np.flatnonzero(lb > ub)[0])
            return no_reference(
                inp,
                f"q_{i + 1} is outside its limits: the QP is infeasible",
                status=StepStatus.INVALID_STATE,
            )
        if status != OK:
            return no_reference(inp, f"the QP solver {self.settings.solver!r} found no solution")
        return Resolution(qd_ref=qd_ref, w=w, e_n=e_n)
