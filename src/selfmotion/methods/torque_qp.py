"""safe_qp with the arm's torque limits as constraints: a method that keeps
position, velocity and torque limits in the dynamic loop.

Decision variable x = qd_ref (rad/s), the QP of methods/safe_qp.py

    minimise   1/2 |J x - v|^2 + mu/2 |x|^2,      v = xd_d + alpha e
    subject to lb(q) <= x <= ub(q)                 (the safe joint box, joint_bounds.py)
               -c <= R (A x + b) <= c              (the torque rows)

where tau = A x + b is the torque law (41) of this step as an affine map of
its qd_ref (control/torque_map.py: M qdd_ref + Vm qd_cmd + G + F + K (qd_cmd -
qd) + J^T e with the backward-difference qdd_ref and the reference hold of
docs/discrete_time.md, given the measured state and the previous reference).
R and c are the arm's limits (robot/limits.py ``ArmLimits``): the identity
rows with c = effort_i for every joint with a finite effort limit (the
Panda's URDF), and on an arm with motor-current data (the WAM) the rows of
``current_map`` with c = the current limit, |I| = |current_map tau| <= I_max
at every step (which keeps the fault rule's lagged current below it too,
robot/current_box.py). Each row is divided by its c (rows dimensionless) and
c is ``effort_fraction`` (0.99) of the limit: the logged torque is exactly
A x + b, so the fraction only has to absorb the solver's tolerance and the
final clip into the box (docs/torque_qp.md). The box is also narrowed so that
the command the hold sends, qd_cmd = (1 + c) x - c qd_ref,k-1 with the
midpoint hold, stays within ``velocity_fraction`` (0.99) of the velocity
limit: the box bounds x, and the midpoint hold's extrapolation can carry the
command (and the arm) past it otherwise (safe_qp's panda-0030: 1.002).

Stages, so that every step has a command (``last_stage``, ``stage_counts``;
the Resolution's message names the stage when it is not the first):

1. ``exact``: the box with the rate window, the torque rows (and the
   obstacle damper rows as given, if ``use_clearance``);
2. ``clipped`` (only with damper rows): their h clipped at 0, as in safe_qp;
3. ``free_rate``: the position box without the rate window (the rate limit is
   a smoothness choice, the torque limit a hard one: when the two conflict,
   for instance a lagging arm whose K r term needs a faster change of the
   command than the rate allows, the rate gives way);
4. ``slack``: the position box, every general row softened by a slack s >= 0
   at the cost (rho/2) |s|^2, rho = SLACK_WEIGHT (1e6, obstacle_constraint.py)
   times the largest diagonal entry of the Hessian; a torque row's slack is a
   share of its limit, so an excess of 1 % of the limit costs as much as a
   task-velocity error of about 10 m/s: the torque limit is exceeded as
   little as the box allows;
5. ``failed``: the box itself is empty or the solver failed (SOLVER_FAILED).

A state or map with a NaN or an infinity gives the status NON_FINITE.
Without a TorqueMap (kinematic mode: there is no torque; or a caller that
does not supply one) the step is safe_qp's, bit for bit (``SafeQpResolver``).
Compiled form (``kernel_spec``): methods/torque_qp_kernel.py, the same box,
rows and stages solved by core.qp_dense (Goldfarb-Idnani) in numba, with the
map formed by the compiled step (control/torque_map.py, ``torque_map_stage``),
so the compiled loop and the real-time step run torque_qp. The Python path
keeps ``solver`` (daqp through qpsolvers by default, its results unchanged);
``solver="goldfarb_idnani"`` runs the kernel on the Python path too, on the
map the Python controller forms (docs/torque_qp.md).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.qp_dense import max_iterations
from selfmotion.core.status import NON_FINITE, OK
from selfmotion.core.validation import FloatArray
from selfmotion.core.workspace import workspace_size
from selfmotion.methods.base import Resolution, ResolverInput, StepStatus, TorqueMap
from selfmotion.methods.common import (
    alpha_vector,
    call_kernel,
    check_limits,
    no_reference,
    task_velocity,
)
from selfmotion.methods.kernel import KernelSpec, torque_map_size
from selfmotion.methods.obstacle_constraint import SLACK_WEIGHT, ClearanceRows, damper_rows
from selfmotion.methods.safe_qp import COMPILED_SOLVER, SafeQpResolver, SafeQpSettings
from selfmotion.methods.safety_layer import qp_solver
from selfmotion.methods.torque_qp_kernel import (
    FAILED,
    memory_size,
    resolve_torque_qp,
    torque_qp_scratch,
)
from selfmotion.robot.limits import ArmLimits

__all__ = ["STAGES", "TorqueQpResolver", "TorqueQpSettings", "torque_rows"]

STAGES = ("exact", "clipped", "free_rate", "slack", "failed")

# The share of each torque (current) limit the rows allow: the logged torque is
# A x + b itself, so this only absorbs the QP's tolerance and the clip into the box.
DEFAULT_EFFORT_FRACTION = 0.99
# The share of the velocity limit the held command may reach: the arm's speed
# follows the command with a small lag and overshoot (docs/torque_qp.md).
DEFAULT_VELOCITY_FRACTION = 0.99


@dataclass(frozen=True)
class TorqueQpSettings:
    """qp: safe_qp's settings (alpha, box, damping mu, solver, damper); effort_fraction:
    the share of each limit the torque rows allow; velocity_fraction: the share of
    each velocity limit the held command qd_cmd may reach; both in (0, 1]."""

    qp: SafeQpSettings = field(default_factory=SafeQpSettings)
    effort_fraction: float = DEFAULT_EFFORT_FRACTION
    velocity_fraction: float = DEFAULT_VELOCITY_FRACTION

    def __post_init__(self) -> None:
        for name in ("effort_fraction", "velocity_fraction"):
            v = getattr(self, name)
            if not (np.isfinite(v) and 0.0 < v <= 1.0):
                raise SelfmotionError(f"{name} must be in (0, 1], got {v!r}")


def torque_rows(limits: ArmLimits, fraction: float) -> FloatArray:
    """R / c (rows, n): |(R / c) tau| <= 1 keeps ``limits`` (module docstring), 1/(N m)."""
    n = limits.n
    effort = np.asarray(limits.effort, dtype=float)
    finite = np.isfinite(effort)
    rows = [np.eye(n)[finite] / (fraction * effort[finite])[:, None]]
    if limits.current_map is not None and limits.current is not None:
        cmap = np.asarray(limits.current_map, dtype=float)
        cur = np.asarray(limits.current, dtype=float)
        rows.append(cmap / (fraction * cur)[:, None])
    out: FloatArray = np.vstack(rows)
    return out


class TorqueQpResolver:
    """safe_qp plus the torque rows of this step (module docstring)."""

    needs_torque_map = True  # the torque controller supplies ResolverInput.torque

    def __init__(
        self,
        lower: FloatArray,
        upper: FloatArray,
        velocity_limit: FloatArray | None,
        limits: ArmLimits,
        settings: TorqueQpSettings | None = None,
        name: str = "torque_qp",
    ) -> None:
        self.settings = settings or TorqueQpSettings()
        self.lower, self.upper = check_limits(lower, upper)
        self.name = name
        # Kinematic mode (no TorqueMap) is safe_qp's step itself.
        self.safe = SafeQpResolver(lower, upper, velocity_limit, self.settings.qp, name=name)
        self.bounds = self.safe.bounds
        self._alpha = alpha_vector(self.settings.qp.alpha)
        self._compiled = self.settings.qp.solver == COMPILED_SOLVER
        self._solve = None if self._compiled else qp_solver(self.settings.qp.solver)
        self.use_limits(limits)
        self._prev: FloatArray | None = None
        self.clearance: ClearanceRows | None = None
        self.last_stage = ""
        self.stage_counts: Counter[str] = Counter()
        self.memory = np.zeros(memory_size(self.lower.size))

    @property
    def task_alpha(self) -> tuple[float, ...]:
        """The task gain alpha (1/s) of (34), safe_qp's (what the compiled step packs)."""
        return self.settings.qp.alpha

    @property
    def memory(self) -> FloatArray:
        """The kernel's memory (torque_qp_kernel's layout): the compiled loop hands its
        final memory back here, and ``last_stage``, ``stage_counts`` are read from it."""
        return self._memory

    @memory.setter
    def memory(self, value: FloatArray) -> None:
        self._memory = value
        n = self.lower.size
        counts = value[n + 3 : n + 4 + FAILED] if value.size == memory_size(n) else np.zeros(0)
        if counts.size and counts.sum() > 0:  # a torque step ran (not only kinematic ones)
            self.stage_counts = Counter({STAGES[i]: int(c) for i, c in enumerate(counts) if c})
            self.last_stage = STAGES[int(value[n + 1])]

    def kernel_spec(self, n: int) -> KernelSpec:
        """resolve_torque_qp's p = [safe_qp's p | k, velocity_fraction, max_iter | R/c]
        (torque_qp_kernel's docstring); the kernel takes the step's torque map."""
        base = self.safe.kernel_spec(n)  # checks n, carries the damper rows
        k = self.rows.shape[0]
        damper = 0 if self.clearance is None else self.clearance.stop - self.clearance.start
        rows = 2 * k + damper  # the slack stage's problem is the largest
        head = [float(k), self.settings.velocity_fraction,
                float(max_iterations(n + rows, 2 * (n + rows) + rows))]  # fmt: skip
        params = np.concatenate([base.params, head, self.rows.ravel()])
        return KernelSpec(resolve_torque_qp, params, memory_size(n), torque_map=True,
                          scratch=torque_qp_scratch(n, k, damper))  # fmt: skip

    def use_limits(self, limits: ArmLimits) -> None:
        """Keep these limits (e.g. a run's ``--effort-limit`` override)."""
        if limits.n != self.lower.size:
            raise SelfmotionError(f"the limits have {limits.n} joints, not {self.lower.size}")
        self.limits = limits
        self.rows = torque_rows(limits, self.settings.effort_fraction)

    def use_clearance(self, rows: ClearanceRows | None) -> None:
        """Constrain the obstacle distances in these subtask rows (safe_qp's damper)."""
        self.clearance = rows
        self.safe.use_clearance(rows)

    def reset(self) -> None:
        self._prev = None
        self.safe.reset()
        self._memory[:] = 0.0
        self.last_stage = ""
        self.stage_counts.clear()

    def resolve(self, inp: ResolverInput) -> Resolution:
        if inp.torque is None:
            return self.safe.resolve(inp)
        if self._compiled:
            return self._resolve_compiled(inp, inp.torque)
        bad = _non_finite(inp, inp.torque)
        if bad:
            return no_reference(inp, f"non-finite {bad}", status=StepStatus.NON_FINITE)
        s = self.settings.qp
        n = inp.q.size
        jac = inp.kin.jacobian
        hess = jac.T @ jac + s.damping * np.eye(n)
        lin = -jac.T @ task_velocity(inp, self._alpha)
        previous = inp.qd if self._prev is None else self._prev
        qd = self.project(inp, inp.torque, hess, lin, previous)
        if qd is None:
            msg = f"the QP solver {s.solver!r} found no solution"
            return no_reference(inp, msg, status=StepStatus.SOLVER_FAILED)
        self._prev = qd
        stage = self.last_stage
        msg = "" if stage == "exact" else f"torque_qp stage {stage}"
        return Resolution(qd_ref=qd, w=np.ones(n), e_n=np.zeros(n), message=msg)

    def project(
        self,
        inp: ResolverInput,
        tmap: TorqueMap,
        hess: FloatArray,
        lin: FloatArray,
        previous: FloatArray,
    ) -> FloatArray | None:
        """argmin 1/2 x^T H x + c^T x in this step's safe box (its rate window from
        ``previous``, rad/s), the command box and the torque rows of ``tmap``, in the
        module docstring's stages; None when every stage fails. Records the stage
        (``last_stage``, ``stage_counts``). ``resolve`` calls it with safe_qp's H and c;
        the lookahead planner's tracking law with its own (methods/lookahead)."""
        n = inp.q.size
        ra = self.rows @ tmap.a
        rb = self.rows @ tmap.b
        g = np.vstack([ra, -ra])
        h = np.concatenate([1.0 - rb, 1.0 + rb])
        if self.clearance is not None:
            gd, hd, _ = damper_rows(self.clearance, inp.subtasks, self.settings.qp.damper)
        else:
            gd, hd = np.zeros((0, n)), np.zeros(0)
        box = self._command_box(self.bounds.box(inp.q, inp.dt, previous), tmap)
        pos = self._command_box(self.bounds.position_box(inp.q, inp.dt), tmap)
        sol, stage, (lb, ub) = self._stages(hess, lin, g, h, gd, hd, box, pos)
        self.last_stage = stage
        self.stage_counts[stage] += 1
        if sol is None:
            return None
        qd: FloatArray = np.clip(sol, lb, ub)
        return qd

    def _resolve_compiled(self, inp: ResolverInput, tmap: TorqueMap) -> Resolution:
        """The kernel on the Python path (solver COMPILED_SOLVER), on this step's map."""
        n = inp.q.size
        spec = self.kernel_spec(n)
        nb = np.size(inp.subtasks.beta)
        ws = np.zeros(max(workspace_size(n, nb, inp.kin.jacobian.shape[0]), spec.scratch))
        ws[:torque_map_size(n)] = _map_head(tmap)
        v = task_velocity(inp, self._alpha)
        status, qd_ref, w, e_n = call_kernel(spec.kernel, spec.params, self._memory, inp, v, ws)
        self.memory = self._memory  # last_stage, stage_counts
        if status == NON_FINITE:
            return no_reference(inp, "non-finite input", status=StepStatus.NON_FINITE)
        if status != OK:
            msg = f"the QP solver {COMPILED_SOLVER!r} found no solution"
            return no_reference(inp, msg, status=StepStatus.SOLVER_FAILED)
        msg = "" if self.last_stage == "exact" else f"torque_qp stage {self.last_stage}"
        return Resolution(qd_ref=qd_ref, w=w, e_n=e_n, message=msg)

    def _command_box(
        self, box: tuple[FloatArray, FloatArray], tmap: TorqueMap
    ) -> tuple[FloatArray, FloatArray]:
        """``box`` narrowed so that the held command |qd_cmd| = |hold_gain x + hold_offset|
        stays within velocity_fraction of the velocity limit; where the two do not
        meet, ``box`` is kept (its position bound wins, as in joint_bounds)."""
        vmax = self.settings.velocity_fraction * self.bounds.velocity_limit
        off = np.zeros_like(vmax) if tmap.hold_offset is None else tmap.hold_offset
        lo = np.maximum(box[0], (-vmax - off) / tmap.hold_gain)
        hi = np.minimum(box[1], (vmax - off) / tmap.hold_gain)
        keep = lo > hi
        return np.where(keep, box[0], lo), np.where(keep, box[1], hi)

    def _stages(
        self,
        hess: FloatArray,
        lin: FloatArray,
        g: FloatArray,
        h: FloatArray,
        gd: FloatArray,
        hd: FloatArray,
        box: tuple[FloatArray, FloatArray],
        pos: tuple[FloatArray, FloatArray],
    ) -> tuple[FloatArray | None, str, tuple[FloatArray, FloatArray]]:
        """The module docstring's stages in order: (solution or None, stage, its box)."""
        solver = self.settings.qp.solver
        solve = self._solve
        assert solve is not None  # a qpsolvers solver unless _compiled
        hd0 = np.maximum(hd, 0.0)
        tries = [("exact", hd, box)]
        if hd.size:
            tries.append(("clipped", hd0, box))
        tries.append(("free_rate", hd0, pos))
        big_g = np.vstack([g, gd])
        for stage, rhs, (lb, ub) in tries:
            sol = _finite(
                solve(hess, lin, G=big_g, h=np.concatenate([h, rhs]), lb=lb, ub=ub,
                      solver=solver)
            )  # fmt: skip
            if sol is not None:
                return sol, stage, (lb, ub)
        sol = _slack(solve, hess, lin, big_g, np.concatenate([h, hd0]), pos, solver)
        return sol, "slack" if sol is not None else "failed", pos


def _slack(
    solve: object,
    hess: FloatArray,
    lin: FloatArray,
    g: FloatArray,
    h: FloatArray,
    box: tuple[FloatArray, FloatArray],
    solver: str,
) -> FloatArray | None:
    """min 1/2 x^T H x + c^T x + (rho/2)|s|^2 s.t. the box, G x - s <= h, s >= 0."""
    n, k = hess.shape[0], g.shape[0]
    rho = SLACK_WEIGHT * float(np.max(np.diag(hess)))
    big_h = np.zeros((n + k, n + k))
    big_h[:n, :n] = hess
    big_h[n:, n:] = rho * np.eye(k)
    lb, ub = box
    sol = _finite(
        solve(  # type: ignore[operator]
            big_h, np.concatenate([lin, np.zeros(k)]), G=np.hstack([g, -np.eye(k)]), h=h,
            lb=np.concatenate([lb, np.zeros(k)]), ub=np.concatenate([ub, np.full(k, np.inf)]),
            solver=solver,
        )
    )  # fmt: skip
    return None if sol is None else sol[:n]


def _map_head(tmap: TorqueMap) -> FloatArray:
    """The map in the kernel's layout (methods.kernel): [1 | hold_gain | A | b | hold_offset]."""
    n = tmap.b.size
    off = np.zeros(n) if tmap.hold_offset is None else tmap.hold_offset
    head: FloatArray = np.concatenate([[1.0, tmap.hold_gain], np.ravel(tmap.a), tmap.b, off])
    return head


def _finite(x: FloatArray | None) -> FloatArray | None:
    if x is None:
        return None
    x = np.asarray(x, dtype=float)
    return x if bool(np.all(np.isfinite(x))) else None


def _non_finite(inp: ResolverInput, tmap: TorqueMap) -> str:
    """The name of the first input that holds a NaN or an infinity ("" if none)."""
    for name, value in (
        ("q", inp.q), ("qd", inp.qd), ("Jacobian", inp.kin.jacobian), ("task error", inp.e),
        ("desired velocity", inp.xd_d), ("torque map A", tmap.a), ("torque map b", tmap.b),
    ):  # fmt: skip
        if not np.all(np.isfinite(value)):
            return name
    return ""
