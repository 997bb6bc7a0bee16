"""Is a benchmark scenario solvable at all? Direct transcription with IPOPT.

The question (docs/feasibility.md): does a joint trajectory q(t), t in [0, T],
exist with

    q(0) = q0, qd(0) = qd0,
    l + m <= q(t) <= u - m          (joint limits l, u shrunk by the margin m, rad)
    |qd_i(t)| <= v_i                (velocity bounds, rad/s)
    |qdd_i(t)| <= a_i               (acceleration bounds, rad/s^2)
    |x(q(T)) - x_d(T)| < tol        (the benchmark's success criterion, m)?

**Transcription.** N knots t_k = k h, h = T / N; states q_k, qd_k, controls
u_k (the acceleration, constant on [t_k, t_k+1)). The double integrator is
integrated exactly,

    q_{k+1} = q_k + h qd_k + h^2 u_k / 2,    qd_{k+1} = qd_k + h u_k,

so the continuous trajectory between knots is known in closed form. qd is
linear on an interval, so |qd| <= v at the knots holds everywhere. q is a
quadratic of curvature |u| <= a; it is constrained at the knots and at the
interval midpoints, points h/2 apart, and a quadratic of curvature a rises
at most a (h/2)^2 / 8 above the larger of two samples h/2 apart, so the box
at those points is shrunk by that pad: then l + m <= q(t) <= u - m for every t.

**Cost** (tracking, m^2, with a small regulariser):

    J = (1/T) sum_k c_k h |x(q_k) - x_d(t_k)|^2 + w_T |x(q_N) - x_d(T)|^2
        + rho (1/T) sum_k h |u_k|^2,

c_k the trapezoid weights. Stage 1 tracks (w_T = ``final_weight``); when its
final error is not below tol, stage 2 minimises the final error alone
(tracking weight 0), warm-started from stage 1; when that fails too and the
static bound (below) is under tol, stage 3 minimises the final error from a
smooth joint-space path q0 -> the bound's minimiser (3 tau^2 - 2 tau^3). A
trajectory found by stage 2 or 3 is polished by one more tracking solve with
w_T x 100 (kept only if it still passes the check). The first guess is a
kinematic damped-least-squares run qd = J^T (J J^T + lambda^2 I)^-1
(xd_d + alpha e), clipped to the velocity bounds and the box.

**Decision.** ``feasible`` only when the optimised controls u_k, integrated
again in numpy from (q0, qd0) and sampled every ``scenario.dt``, keep every
bound (position within ``check_tol`` of the margin box, velocity,
acceleration) and give a final error (Pinocchio FK) below tol.
``infeasible`` when the static bound of :mod:`.static_bound` over the joint box
intersected with the reachable box is at least tol (no start found a
configuration within tolerance); ``proved`` says whether the rigorous radial
bound of :mod:`.rigorous` confirms it. Otherwise ``unknown``.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from selfmotion.core.criteria import DEFAULT_TOLERANCE
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray, check_positive
from selfmotion.feasibility._casadi import require_casadi
from selfmotion.feasibility.casadi_fk import fk_expression
from selfmotion.feasibility.rigorous import radial_certificate
from selfmotion.feasibility.static_bound import StaticBound, StaticBoundSolver, reachable_box
from selfmotion.robot.limits import DEFAULT_VELOCITY_LIMIT, velocity_limits
from selfmotion.robot.model import RobotModel

if TYPE_CHECKING:
    from selfmotion.scenarios.paper import Scenario

STATUSES = ("feasible", "infeasible", "unknown")

# rad/s^2. Neither arm description gives one. 10 rad/s^2 takes a joint from rest to
# the 2 rad/s default velocity bound in 0.2 s, well inside a 4 s horizon, and is
# below the peak accelerations the benchmark's controllers reach in their initial
# transients, so it does not make the oracle more optimistic than the arm.
DEFAULT_ACCELERATION_LIMIT = 10.0


@dataclass(frozen=True)
class OracleSettings:
    """margin (rad); tolerance (m, the benchmark's); knots N; velocity_default (rad/s,
    where the model has no velocity limit); acceleration (rad/s^2); final_weight
    w_T and regulariser rho of the cost; dls_damping lambda (m) and dls_gain alpha
    (1/s) of the first guess; starts of the static bound; check_tol (rad) allowed
    on the margin box in the independent check; max_iter of IPOPT."""

    margin: float = 1e-3
    tolerance: float = DEFAULT_TOLERANCE
    knots: int = 60
    velocity_default: float = DEFAULT_VELOCITY_LIMIT
    acceleration: float = DEFAULT_ACCELERATION_LIMIT
    final_weight: float = 10.0
    regulariser: float = 1e-6
    dls_damping: float = 0.05
    dls_gain: float = 5.0
    starts: int = 32
    check_tol: float = 1e-7
    max_iter: int = 500

    def __post_init__(self) -> None:
        if not np.isfinite(self.margin) or self.margin < 0.0:
            raise SelfmotionError(f"margin must be a finite number >= 0 rad, got {self.margin}")
        for name in ("tolerance", "velocity_default", "acceleration", "final_weight", "dls_gain"):
            check_positive(getattr(self, name), name)
        if self.knots < 2:
            raise SelfmotionError(f"knots must be >= 2, got {self.knots}")
        if self.starts < 1:
            raise SelfmotionError(f"starts must be >= 1, got {self.starts}")
        if self.regulariser < 0.0 or self.dls_damping < 0.0 or self.check_tol < 0.0:
            raise SelfmotionError("regulariser, dls_damping and check_tol must be >= 0")

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class TrajectoryCheck:
    """The independent numpy/Pinocchio check of an optimised trajectory.

    final_error, rms_error (m, Pinocchio FK at every sample); min_margin (rad,
    smallest distance to a joint limit); peak_velocity_ratio, peak_acceleration_ratio
    (max_i |qd_i| / v_i, |qdd_i| / a_i); ok: every bound held and final_error < tol.
    """

    final_error: float
    rms_error: float
    min_margin: float
    peak_velocity_ratio: float
    peak_acceleration_ratio: float
    ok: bool


@dataclass
class OracleResult:
    """What the oracle says about one scenario (see the module docstring).

    final_error, rms_error (m) of the best trajectory found (independent check);
    margin (rad) used; solve_time (s, both stages and the bound); ipopt_status
    of the last stage run; static_bound (m, joint box) and reach_bound (m, joint
    box ∩ reachable box) with limiting joints (1-based) and the minimiser,
    computed when the trajectory did not succeed; for an infeasible verdict
    proved_bound (m), the rigorous radial lower bound of :mod:`.rigorous` over
    the margin box, and proved = proved_bound >= tolerance.
    """

    scenario: str
    status: str
    final_error: float
    rms_error: float
    margin: float
    min_margin: float
    solve_time: float
    ipopt_status: str
    stages: int
    static_bound: float = float("nan")
    reach_bound: float = float("nan")
    limiting_joints: tuple[int, ...] = ()
    bound_q: tuple[float, ...] = ()
    proved_bound: float = float("nan")
    proved: bool = False
    note: str = ""
    cached: bool = False
    extra: dict[str, Any] = field(default_factory=dict)

    def row(self) -> dict[str, Any]:
        d = asdict(self)
        d["limiting_joints"] = list(self.limiting_joints)
        d["bound_q"] = list(self.bound_q)
        return d

    @classmethod
    def from_row(cls, d: dict[str, Any]) -> OracleResult:
        d = dict(d)
        d["limiting_joints"] = tuple(d.get("limiting_joints", ()))
        d["bound_q"] = tuple(d.get("bound_q", ()))
        return cls(**d)


def acceleration_limits(robot: RobotModel, settings: OracleSettings) -> FloatArray:
    """a_i (rad/s^2): ``settings.acceleration`` for every joint."""
    return np.full(robot.n, settings.acceleration)


def joint_velocity_limits(robot: RobotModel, settings: OracleSettings) -> FloatArray:
    """v_i (rad/s): the model's where it has one, as in the QP baseline, else the default."""
    return velocity_limits(robot.model.velocityLimit, settings.velocity_default)


def pack_trajectory(q: FloatArray, qd: FloatArray, u: FloatArray) -> FloatArray:
    """The decision vector z of a transcription from its (n, N+1) q, (n, N+1) qd and
    (n, N) qdd arrays (column-major, like casadi's vec)."""
    return np.concatenate([q.ravel(order="F"), qd.ravel(order="F"), u.ravel(order="F")])


def unpack_trajectory(
    z: FloatArray, n: int, knots: int
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(q, qd, qdd) of :func:`pack_trajectory`'s z for n joints and ``knots`` intervals."""
    a, b = n * (knots + 1), 2 * n * (knots + 1)
    return (
        z[:a].reshape((n, knots + 1), order="F"),
        z[a:b].reshape((n, knots + 1), order="F"),
        z[b:].reshape((n, knots), order="F"),
    )


class Transcription:
    """The NLP of the module docstring for one arm, N and T, built once (casadi SX)."""

    def __init__(
        self,
        robot: RobotModel,
        knots: int,
        t_final: float,
        max_iter: int,
        tol: float = 1e-9,
        constr_viol_tol: float = 1e-10,
    ) -> None:
        """IPOPT's ``tol`` and ``constr_viol_tol``: the oracle's 1e-9 / 1e-10 by default;
        the lookahead planner's initial global plan uses looser ones (it is refined by
        the receding windows)."""
        ca = require_casadi()
        n, big_n = robot.n, knots
        self.robot, self.n, self.knots, self.t_final = robot, n, big_n, t_final
        h = t_final / big_n
        self.h = h
        q = ca.SX.sym("q", n, big_n + 1)
        qd = ca.SX.sym("qd", n, big_n + 1)
        u = ca.SX.sym("u", n, big_n)
        xd = ca.SX.sym("xd", 3, big_n + 1)
        w = ca.SX.sym("w", 3)  # tracking weight, final weight w_T, regulariser rho
        qs = ca.SX.sym("qs", n)
        x_of = ca.Function("x_of", [qs], [fk_expression(robot, qs)])
        x_all = x_of.map(big_n + 1)(q)
        err = x_all - xd
        c = np.full(big_n + 1, h / t_final)
        c[0] = c[-1] = 0.5 * h / t_final
        track = ca.sum2(ca.sum1(err**2) * ca.DM(c).T)
        final = ca.sumsqr(err[:, big_n])
        reg = ca.sumsqr(u) * h / t_final
        cost = w[0] * track + w[1] * final + w[2] * reg
        g_dyn = ca.vertcat(
            ca.vec(q[:, 1:] - q[:, :-1] - h * qd[:, :-1] - 0.5 * h**2 * u),
            ca.vec(qd[:, 1:] - qd[:, :-1] - h * u),
        )
        g_mid = ca.vec(q[:, :-1] + 0.5 * h * qd[:, :-1] + 0.125 * h**2 * u)
        z = ca.vertcat(ca.vec(q), ca.vec(qd), ca.vec(u))
        self.n_dyn = int(g_dyn.shape[0])
        self.n_mid = int(g_mid.shape[0])
        self.last_iterations = 0  # IPOPT's iterations in the last solve
        self._solver = ca.nlpsol(
            "transcription",
            "ipopt",
            {"x": z, "p": ca.vertcat(ca.vec(xd), w), "f": cost, "g": ca.vertcat(g_dyn, g_mid)},
            {
                "print_time": False,
                "ipopt.print_level": 0,
                "ipopt.sb": "yes",
                "ipopt.max_iter": max_iter,
                "ipopt.tol": tol,
                "ipopt.constr_viol_tol": constr_viol_tol,
            },
        )

    def pack(self, q: FloatArray, qd: FloatArray, u: FloatArray) -> FloatArray:
        return pack_trajectory(q, qd, u)

    def unpack(self, z: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        return unpack_trajectory(z, self.n, self.knots)

    def solve(
        self,
        z0: FloatArray,
        xd: FloatArray,
        weights: tuple[float, float, float],
        q0: FloatArray,
        qd0: FloatArray,
        box: tuple[FloatArray, FloatArray],
        v_max: FloatArray,
        a_max: FloatArray,
        v_final: FloatArray | None = None,
    ) -> tuple[FloatArray, str, bool]:
        """(z, IPOPT return status, success) for targets xd (3, N+1) at the knots;
        ``v_final`` (rad/s) bounds |qd| at the last knot tighter than v_max."""
        n, k = self.n, self.knots
        lo, hi = box
        q_lo = np.tile(lo[:, None], (1, k + 1))
        q_hi = np.tile(hi[:, None], (1, k + 1))
        q_lo[:, 0] = q_hi[:, 0] = q0
        v_lo = np.tile(-v_max[:, None], (1, k + 1))
        v_hi = np.tile(v_max[:, None], (1, k + 1))
        v_lo[:, 0] = v_hi[:, 0] = qd0
        if v_final is not None:
            v_hi[:, k] = np.minimum(v_hi[:, k], v_final)
            v_lo[:, k] = np.maximum(v_lo[:, k], -np.asarray(v_final))
        a_hi = np.tile(a_max[:, None], (1, k))
        lbx = self.pack(q_lo, v_lo, -a_hi)
        ubx = self.pack(q_hi, v_hi, a_hi)
        lbg = np.concatenate([np.zeros(self.n_dyn), np.tile(lo, k)])
        ubg = np.concatenate([np.zeros(self.n_dyn), np.tile(hi, k)])
        del n
        p = np.concatenate([xd.ravel(order="F"), np.asarray(weights, dtype=float)])
        sol = self._solver(x0=z0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        stats = self._solver.stats()
        self.last_iterations = int(stats.get("iter_count", -1))
        z = np.asarray(sol["x"], dtype=float).reshape(-1)
        return z, str(stats["return_status"]), bool(stats["success"])


def dls_guess(
    scenario: Scenario,
    t: FloatArray,
    box: tuple[FloatArray, FloatArray],
    v_max: FloatArray,
    settings: OracleSettings,
    substeps: int = 4,
) -> FloatArray:
    """q at the times ``t`` of a kinematic DLS run clipped to the velocity bounds and box."""
    robot = scenario.robot
    lam2 = settings.dls_damping**2
    q = np.clip(scenario.q0.copy(), *box)
    out = np.empty((robot.n, t.size))
    out[:, 0] = scenario.q0
    for k in range(1, t.size):
        dt = (t[k] - t[k - 1]) / substeps
        for j in range(substeps):
            tj = t[k - 1] + j * dt
            x_d, xd_d = scenario.trajectory(float(tj))
            kin = robot.kinematics(q)
            jac = kin.jacobian
            v = np.asarray(xd_d) + settings.dls_gain * (np.asarray(x_d) - kin.x)
            qd = jac.T @ np.linalg.solve(jac @ jac.T + lam2 * np.eye(3), v)
            q = np.clip(q + dt * np.clip(qd, -v_max, v_max), *box)
        out[:, k] = q
    return out


def first_guess(
    q: FloatArray, h: float, qd0: FloatArray, v_max: FloatArray, a_max: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(q, qd, u) knot arrays from knot positions: finite differences, clipped."""
    qd = np.empty_like(q)
    qd[:, 0] = qd0
    qd[:, 1:] = np.clip(np.diff(q, axis=1) / h, -v_max[:, None], v_max[:, None])
    u = np.clip(np.diff(qd, axis=1) / h, -a_max[:, None], a_max[:, None])
    return q, qd, u


def integrate(
    q0: FloatArray, qd0: FloatArray, u: FloatArray, h: float, t: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(q, qd, qdd) at times t (rows) of the double integrator driven by the
    piecewise-constant u (n, N) on knots h apart, integrated exactly from (q0, qd0)."""
    n, big_n = u.shape
    qk = np.empty((n, big_n + 1))
    vk = np.empty((n, big_n + 1))
    qk[:, 0], vk[:, 0] = q0, qd0
    for k in range(big_n):
        qk[:, k + 1] = qk[:, k] + h * vk[:, k] + 0.5 * h**2 * u[:, k]
        vk[:, k + 1] = vk[:, k] + h * u[:, k]
    idx = np.minimum((t / h).astype(int), big_n - 1)
    tau = t - idx * h
    acc = u[:, idx]
    q = qk[:, idx] + tau * vk[:, idx] + 0.5 * tau**2 * acc
    qd = vk[:, idx] + tau * acc
    return q.T, qd.T, acc.T


def check_trajectory(
    scenario: Scenario,
    u: FloatArray,
    h: float,
    v_max: FloatArray,
    a_max: FloatArray,
    settings: OracleSettings,
) -> TrajectoryCheck:
    """Re-check controls u independently: integrate, sample every scenario.dt, Pinocchio FK."""
    robot = scenario.robot
    t_final = scenario.t_final
    steps = round(t_final / scenario.dt)
    t = np.linspace(0.0, t_final, steps + 1)
    q, qd, qdd = integrate(scenario.q0, scenario.qd0, u, h, t)
    x = np.array([robot.forward_kinematics(qi) for qi in q])
    x_d = np.array([scenario.trajectory(float(ti))[0] for ti in t])
    err = np.linalg.norm(x - x_d, axis=1)
    margin = np.minimum(q - robot.lower, robot.upper - q)
    min_margin = float(np.min(margin))
    v_ratio = float(np.max(np.abs(qd) / v_max))
    a_ratio = float(np.max(np.abs(qdd) / a_max))
    slack = 1e-9
    ok = bool(
        min_margin >= settings.margin - settings.check_tol
        and v_ratio <= 1.0 + slack
        and a_ratio <= 1.0 + slack
        and err[-1] < settings.tolerance
    )
    return TrajectoryCheck(
        final_error=float(err[-1]),
        rms_error=float(np.sqrt(np.mean(err**2))),
        min_margin=min_margin,
        peak_velocity_ratio=v_ratio,
        peak_acceleration_ratio=a_ratio,
        ok=ok,
    )


def _rank(chk: TrajectoryCheck) -> tuple[bool, float]:
    """Order of preference: a trajectory that passes the check, then the lower RMS error;
    else the lower final error."""
    return (chk.ok, -chk.rms_error if chk.ok else -chk.final_error)


class Oracle:
    """Feasibility of scenarios of one arm (solvers built once, reused per scenario)."""

    def __init__(self, robot: RobotModel, settings: OracleSettings | None = None) -> None:
        self.robot = robot
        self.settings = settings or OracleSettings()
        self._transcriptions: dict[tuple[int, float], Transcription] = {}
        self._static: StaticBoundSolver | None = None

    def _transcription(self, t_final: float) -> Transcription:
        key = (self.settings.knots, t_final)
        if key not in self._transcriptions:
            self._transcriptions[key] = Transcription(
                self.robot, self.settings.knots, t_final, self.settings.max_iter
            )
        return self._transcriptions[key]

    def static_solver(self) -> StaticBoundSolver:
        if self._static is None:
            self._static = StaticBoundSolver(self.robot)
        return self._static

    def box(self, pad: float = 0.0) -> tuple[FloatArray, FloatArray]:
        """[l + m + pad, u - m - pad] (rad)."""
        m = self.settings.margin + pad
        lo, hi = self.robot.lower + m, self.robot.upper - m
        if np.any(lo >= hi):
            raise SelfmotionError(f"margin {m:.4g} rad leaves no room inside the joint limits")
        return lo, hi

    def check(self, scenario: Scenario) -> OracleResult:
        """The verdict on ``scenario`` (see the module docstring)."""
        if scenario.robot is not self.robot and scenario.robot.n != self.robot.n:
            raise SelfmotionError("the scenario's arm is not the oracle's")
        s = self.settings
        t0 = time.perf_counter()
        tr = self._transcription(float(scenario.t_final))
        h = tr.h
        v_max = joint_velocity_limits(self.robot, s)
        a_max = acceleration_limits(self.robot, s)
        pad = float(np.max(a_max)) * (0.5 * h) ** 2 / 8.0
        box = self.box(pad)
        notes: list[str] = []
        if np.any(scenario.q0 < box[0]) or np.any(scenario.q0 > box[1]):
            notes.append("q0 lies inside the margin band")
        if np.any(np.abs(scenario.qd0) > v_max):
            notes.append("|qd0| exceeds the velocity bound")
        t_knots: FloatArray = np.arange(tr.knots + 1, dtype=float) * h
        xd = np.array([scenario.trajectory(float(t))[0] for t in t_knots]).T
        q_guess = dls_guess(scenario, t_knots, box, v_max, s)
        z = tr.pack(*first_guess(q_guess, h, scenario.qd0, v_max, a_max))
        best: tuple[TrajectoryCheck, str] | None = None
        stages = 0

        def stage(z0: FloatArray, weights: tuple[float, float, float]) -> FloatArray:
            nonlocal best, stages
            stages += 1
            z1, ipopt_status, _ = tr.solve(
                z0, xd, weights, scenario.q0, scenario.qd0, box, v_max, a_max
            )
            chk = check_trajectory(scenario, tr.unpack(z1)[2], h, v_max, a_max, s)
            if best is None or _rank(chk) > _rank(best[0]):
                best = (chk, ipopt_status)
            return z1

        final_only = (0.0, 1.0, 1e-3 * s.regulariser)
        z = stage(z, (1.0, s.final_weight, s.regulariser))
        if not best or not best[0].ok:
            z = stage(z, final_only)
        bounds: tuple[StaticBound, StaticBound] | None = None
        if not best or not best[0].ok:
            bounds = self.certificate(scenario, v_max, a_max, tr.unpack(z)[0][:, -1])
            if bounds[1].distance < s.tolerance:
                # Stage 3: head for the static minimiser along a smooth joint-space path.
                q_goal = np.clip(bounds[1].q, *box)
                tau = t_knots / scenario.t_final
                blend = 3.0 * tau**2 - 2.0 * tau**3
                q_path = scenario.q0[:, None] + np.outer(q_goal - scenario.q0, blend)
                z = stage(tr.pack(*first_guess(q_path, h, scenario.qd0, v_max, a_max)), final_only)
        if best is not None and best[0].ok and stages > 1:
            # Polish: track again from the trajectory that reaches the target.
            stage(tr.pack(*tr.unpack(z)), (1.0, 100.0 * s.final_weight, s.regulariser))
        assert best is not None
        chk, ipopt_status = best
        result = OracleResult(
            scenario=scenario.name,
            status="feasible" if chk.ok else "unknown",
            final_error=chk.final_error,
            rms_error=chk.rms_error,
            margin=s.margin,
            min_margin=chk.min_margin,
            solve_time=0.0,
            ipopt_status=ipopt_status,
            stages=stages,
        )
        if bounds is not None:
            joint, reach = bounds
            result.static_bound = joint.distance
            result.reach_bound = reach.distance
            result.limiting_joints = reach.limiting
            result.bound_q = tuple(float(v) for v in reach.q)
            if not chk.ok and reach.distance >= s.tolerance:
                result.status = "infeasible"
                x_t = np.asarray(scenario.trajectory(float(scenario.t_final))[0], dtype=float)
                cert = radial_certificate(
                    self.robot, x_t, *self.box(), s.tolerance, goal=joint.distance
                )
                result.proved_bound = cert.lower_bound
                result.proved = cert.proved
        if not chk.ok and chk.final_error < s.tolerance:
            notes.append(
                "final error below tolerance but a bound was violated "
                f"(min margin {chk.min_margin:.3g} rad, velocity x{chk.peak_velocity_ratio:.3g},"
                f" acceleration x{chk.peak_acceleration_ratio:.3g})"
            )
        result.note = "; ".join(notes)
        result.solve_time = time.perf_counter() - t0
        return result

    def certificate(
        self, scenario: Scenario, v_max: FloatArray, a_max: FloatArray, q_end: FloatArray
    ) -> tuple[StaticBound, StaticBound]:
        """The static bound of x_d(T) over the margin box, and over the box ∩ reachable box."""
        s = self.settings
        solver = self.static_solver()
        x_t = np.asarray(scenario.trajectory(float(scenario.t_final))[0], dtype=float)
        lo, hi = self.box()
        guesses = (scenario.q0, q_end)
        joint = solver.solve(x_t, lo, hi, starts=s.starts, guesses=guesses)
        r_lo, r_hi = reachable_box(scenario.q0, scenario.qd0, scenario.t_final, v_max, a_max)
        lo2, hi2 = np.maximum(lo, r_lo), np.minimum(hi, r_hi)
        if np.allclose(lo2, lo) and np.allclose(hi2, hi):
            return joint, joint
        reach = solver.solve(x_t, lo2, hi2, starts=s.starts, guesses=(*guesses, joint.q))
        if reach.distance < joint.distance:  # a smaller box cannot bring the target closer
            reach = joint
        return joint, reach
