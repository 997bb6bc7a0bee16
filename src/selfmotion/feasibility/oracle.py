"""Is a benchmark scenario solvable at all? Direct transcription with IPOPT.

The question (docs/feasibility.md): does a joint trajectory q(t), t in [0, T],
exist with

    q(0) = q0, qd(0) = qd0,
    l + m <= q(t) <= u - m          (joint limits l, u shrunk by the margin m, rad)
    |qd_i(t)| <= v_i                (velocity bounds, rad/s)
    |qdd_i(t)| <= a_i               (acceleration bounds, rad/s^2)
    |x(q(T)) - x_d(T)| < tol        (the benchmark's success criterion, m)?

**Transcription** (:mod:`.transcription`): N knots h = T / N apart, the double
integrator integrated exactly, the box at the knots and midpoints shrunk by the
pad a (h/2)^2 / 8, and the cost

    J = (1/T) sum_k c_k h |x(q_k) - x_d(t_k)|^2 + w_T |x(q_N) - x_d(T)|^2
        + rho (1/T) sum_k h |u_k|^2.

**Stages** (:meth:`Oracle.check`). Stage 1 tracks (w_T = ``final_weight``); when its
final error is not below tol, stage 2 minimises the final error alone
(tracking weight 0), warm-started from stage 1; when that fails too and the
static bound (below) is under tol, stage 3 minimises the final error from a
smooth joint-space path q0 -> the bound's minimiser (3 tau^2 - 2 tau^3). A
trajectory found by stage 2 or 3 is polished by one more tracking solve with
w_T x 100 (kept only if it still passes the check). The first guess is a
kinematic damped-least-squares run qd = J^T (J J^T + lambda^2 I)^-1
(xd_d + alpha e), clipped to the velocity bounds and the box (:func:`dls_guess`).

**Decision.** ``feasible`` only when the optimised controls u_k, integrated
again in numpy from (q0, qd0) and sampled every ``scenario.dt``, keep every
bound (position within ``check_tol`` of the margin box, velocity,
acceleration) and give a final error (Pinocchio FK) below tol
(:mod:`.trajectory_check`). ``infeasible`` when the static bound of
:mod:`.static_bound` over the joint box intersected with the reachable box is
at least tol (no start found a configuration within tolerance); ``proved``
says whether the rigorous radial bound of :mod:`.rigorous` confirms it.
Otherwise ``unknown``. The settings are :mod:`.oracle_settings`', the verdict
an :class:`~selfmotion.feasibility.oracle_result.OracleResult`.

That is the ``kinematic-legacy`` criterion. Under the default ``limits`` criterion
(issue 21) the question is the success criterion's: no margin, no acceleration
bound, the velocity limits v_i and the effort limits tau_i^max with the inverse
dynamics of model (3) inside the transcription (:mod:`.casadi_dynamics`). The NLP
works ``nlp_margin`` inside the joint box and ``nlp_inset`` inside v and tau^max
(tau^max also less the Coulomb friction F_c, which covers either sign of qd), and
the check judges on the true limits. ``infeasible`` only when the radial bound
proves it (over the true joint box); a multi-start bound >= tol that is not proved
is ``unknown``, with the bound kept in the row. Each stage first solves the NLP
without the torque; once the check rejects the best trajectory for its torque, the
stage is solved again with the torque bounded (from that trajectory) and so are the
stages after it: the torque NLP costs several times more, and most trajectories
stay inside the effort limits.

**Pose tasks** (a scenario whose task has an orientation, issue 20; docs/feasibility.md
"Pose tasks"): the question adds success's orientation criterion, the final
|log3(R_d(T) R(q(T))^T)| under ``orientation_tolerance`` (deg). The transcription's
squared error per knot becomes |x - x_d|^2 + L^2 psi(R, R_d), psi the chordal form
of the angle (:mod:`.casadi_orientation`, L = tol / theta_tol), the first guess a
six-row DLS run (:mod:`.pose_targets`), stage 3 starts from the nearest static pose
(:mod:`.pose_bound`) instead of the position minimiser, and the check judges the
angle with log3 as success does. ``infeasible`` needs a proof as before: the radial
bound on the position, or the orientation reach bound of :mod:`.pose_bound`.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray
from selfmotion.feasibility.casadi_orientation import orientation_length
from selfmotion.feasibility.oracle_result import OracleResult
from selfmotion.feasibility.oracle_settings import (
    OracleSettings,
    acceleration_limits,
    joint_effort_limits,
    joint_velocity_limits,
)
from selfmotion.feasibility.pose_bound import PoseBound, PoseBoundSolver
from selfmotion.feasibility.pose_targets import knot_targets, pose_at, pose_dls_guess
from selfmotion.feasibility.rigorous import radial_certificate
from selfmotion.feasibility.static_bound import StaticBound, StaticBoundSolver, reachable_box
from selfmotion.feasibility.trajectory_check import TrajectoryCheck, check_trajectory
from selfmotion.feasibility.transcription import Transcription, first_guess
from selfmotion.robot.model import RobotModel

if TYPE_CHECKING:
    from selfmotion.scenarios.paper import Scenario

__all__ = ["Oracle", "dls_guess"]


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


def _rank(chk: TrajectoryCheck, settings: OracleSettings) -> tuple[bool, float]:
    """Order of preference: a trajectory that passes the check, then the lower RMS error;
    else the lower final error (on a pose task the larger of the final position and
    orientation errors, each over its tolerance)."""
    if chk.ok:
        return (True, -chk.rms_error)
    if np.isnan(chk.final_orientation_error):
        return (False, -chk.final_error)
    return (False, -max(chk.final_error / settings.tolerance,
                        chk.final_orientation_error / settings.orientation_tolerance))  # fmt: skip


class Oracle:
    """Feasibility of scenarios of one arm (solvers built once, reused per scenario)."""

    def __init__(self, robot: RobotModel, settings: OracleSettings | None = None) -> None:
        self.robot = robot
        self.settings = settings or OracleSettings()
        self._transcriptions: dict[
            tuple[int, float, tuple[int, ...], float | None], Transcription
        ] = {}
        self._static: StaticBoundSolver | None = None
        self._pose: dict[float, PoseBoundSolver] = {}

    def torque_joints(self) -> tuple[int, ...]:
        """The joints (0-based) whose torque the criterion bounds (a finite effort limit)."""
        tau = joint_effort_limits(self.robot, self.settings)
        return tuple(int(i) for i in np.flatnonzero(np.isfinite(tau)))

    def _transcription(
        self, t_final: float, torque: bool = False, length: float | None = None
    ) -> Transcription:
        """The NLP for horizon ``t_final``; with ``torque``, the one that bounds the
        torque of :meth:`torque_joints` (built only when a scenario needs it); with
        ``length`` L (m/rad), the pose task's (selfmotion.feasibility.pose_targets)."""
        joints = self.torque_joints() if torque else ()
        key = (self.settings.knots, t_final, joints, length)
        if key not in self._transcriptions:
            self._transcriptions[key] = Transcription(
                self.robot,
                self.settings.knots,
                t_final,
                self.settings.max_iter,
                exact_box=not self.settings.legacy,
                torque_joints=joints,
                orientation_length=length,
            )
        return self._transcriptions[key]

    def pose_solver(self, length: float) -> PoseBoundSolver:
        """The nearest-static-pose solver for L = ``length`` (m/rad), built once."""
        if length not in self._pose:
            self._pose[length] = PoseBoundSolver(self.robot, length)
        return self._pose[length]

    def static_solver(self) -> StaticBoundSolver:
        if self._static is None:
            self._static = StaticBoundSolver(self.robot)
        return self._static

    def box(self, pad: float = 0.0) -> tuple[FloatArray, FloatArray]:
        """[l + m + pad, u - m - pad] (rad)."""
        m = self.settings.box_margin + pad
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
        pose = scenario.task.has_orientation
        length = orientation_length(s.tolerance, s.orientation_tolerance) if pose else None
        tr = self._transcription(float(scenario.t_final), length=length)
        h = tr.h
        v_true = joint_velocity_limits(self.robot, s)
        a_max = acceleration_limits(self.robot, s)
        tau_true = joint_effort_limits(self.robot, s)
        if s.legacy:
            v_max = v_true
            tau_nlp = None
            pad = float(np.max(a_max)) * (0.5 * h) ** 2 / 8.0
        else:
            # The NLP's numerical inset; the check below judges on the true limits.
            v_max = v_true * (1.0 - s.nlp_inset)
            tau_nlp = np.maximum(tau_true - self.robot.coulomb, 0.0) * (1.0 - s.nlp_inset)
            pad = s.nlp_margin
        box = self.box(pad)
        notes: list[str] = []
        if np.any(scenario.q0 < box[0]) or np.any(scenario.q0 > box[1]):
            notes.append("q0 lies inside the margin band")
        if np.any(np.abs(scenario.qd0) > v_true):
            notes.append("|qd0| exceeds the velocity bound")
        t_knots: FloatArray = np.arange(tr.knots + 1, dtype=float) * h
        xd = knot_targets(scenario, t_knots)
        if length is None:
            q_guess = dls_guess(scenario, t_knots, box, v_max, s)
        else:
            q_guess = pose_dls_guess(scenario, t_knots, box, v_max, s, length)
        z = tr.pack(*first_guess(q_guess, h, scenario.qd0, v_max, a_max))
        best: tuple[TrajectoryCheck, str] | None = None
        stages = 0

        torque_later = bool(self.torque_joints())

        def solve(z0: FloatArray, weights: tuple[float, float, float]) -> FloatArray:
            nonlocal best, stages
            stages += 1
            z1, ipopt_status, _ = tr.solve(
                z0, xd, weights, scenario.q0, scenario.qd0, box, v_max, a_max, tau_max=tau_nlp
            )
            chk = check_trajectory(scenario, tr.unpack(z1)[2], h, v_true, a_max, s, tau_true)
            if best is None or _rank(chk, s) > _rank(best[0], s):
                best = (chk, ipopt_status)
            return z1

        def stage(z0: FloatArray, weights: tuple[float, float, float]) -> FloatArray:
            nonlocal tr, torque_later
            z1 = solve(z0, weights)
            assert best is not None
            if torque_later and not best[0].ok and best[0].peak_torque_ratio > 1.0:
                # The NLP without torque found a trajectory the torque limits reject:
                # from here on solve the one that bounds the torque, from that trajectory.
                # (Most trajectories stay inside the effort limits, and the torque NLP
                # costs several times more to build and to solve.)
                tr = self._transcription(float(scenario.t_final), True, length)
                torque_later = False
                z1 = solve(z1, weights)
            return z1

        final_only = (0.0, 1.0, 1e-3 * s.regulariser)
        z = stage(z, (1.0, s.final_weight, s.regulariser))
        if not best or not best[0].ok:
            z = stage(z, final_only)
        bounds: tuple[StaticBound, StaticBound] | None = None
        pose_bound: PoseBound | None = None
        if not best or not best[0].ok:
            q_end = tr.unpack(z)[0][:, -1]
            bounds = self.certificate(scenario, v_true, a_max, q_end)
            goal: FloatArray | None = None
            if bounds[1].distance < s.tolerance:
                goal = bounds[1].q
                if pose:
                    # The position is within reach: look for a static pose within both
                    # tolerances (the position minimiser says nothing about orientation).
                    pose_bound = self.nearest_pose(scenario, v_true, a_max, (q_end, goal))
                    goal = pose_bound.q if pose_bound.within(
                        s.tolerance, s.orientation_tolerance) else None  # fmt: skip
            if goal is not None:
                # Stage 3: head for the static minimiser along a smooth joint-space path.
                q_goal = np.clip(goal, *box)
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
            margin=s.box_margin,
            min_margin=chk.min_margin,
            solve_time=0.0,
            ipopt_status=ipopt_status,
            stages=stages,
            peak_velocity_ratio=chk.peak_velocity_ratio,
            peak_torque_ratio=chk.peak_torque_ratio,
            final_orientation_error=chk.final_orientation_error,
            rms_orientation_error=chk.rms_orientation_error,
        )
        if pose_bound is not None:
            result.extra["pose_bound"] = {
                "position_error": pose_bound.position_error,
                "orientation_error": pose_bound.orientation_error,
                "q": [float(v) for v in pose_bound.q],
            }
            result.extra["orientation_bound"] = pose_bound.orientation_bound
            if chk.ok or pose_bound.within(s.tolerance, s.orientation_tolerance):
                pass
            elif pose_bound.orientation_bound >= s.orientation_tolerance:
                # Proved: no configuration the horizon can reach is within the angle.
                result.status, result.proved = "infeasible", True
                notes.append(
                    "orientation out of reach: every reachable q is at least "
                    f"{pose_bound.orientation_bound:.3g} deg from the target (proved)"
                )
            else:
                notes.append(
                    "no start reached the pose within tolerance (nearest static pose "
                    f"{pose_bound.position_error:.3g} m, {pose_bound.orientation_error:.3g} deg)"
                    ", but not proved"
                )
        if bounds is not None:
            joint, reach = bounds
            result.static_bound = joint.distance
            result.reach_bound = reach.distance
            result.limiting_joints = reach.limiting
            result.bound_q = tuple(float(v) for v in reach.q)
            if not chk.ok and reach.distance >= s.tolerance:
                result.status = "infeasible"
                x_t = np.asarray(scenario.trajectory(float(scenario.t_final))[0], dtype=float)[:3]
                cert = radial_certificate(
                    self.robot, x_t, *self.box(), s.tolerance, goal=joint.distance
                )
                result.proved_bound = cert.lower_bound
                result.proved = cert.proved
                if not s.legacy and not cert.proved:
                    # Only a proof makes a verdict of infeasibility under this criterion.
                    result.status = "unknown"
                    notes.append("no start came within tolerance, but not proved")
        oriented = not pose or chk.final_orientation_error < s.orientation_tolerance
        if not chk.ok and chk.final_error < s.tolerance and oriented:
            notes.append(
                "final error below tolerance but a bound was violated "
                f"(min margin {chk.min_margin:.3g} rad, velocity x{chk.peak_velocity_ratio:.3g},"
                f" acceleration x{chk.peak_acceleration_ratio:.3g}"
                + ("" if s.legacy else f", torque x{chk.peak_torque_ratio:.3g}")
                + ")"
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
        x_t = np.asarray(scenario.trajectory(float(scenario.t_final))[0], dtype=float)[:3]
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

    def nearest_pose(
        self,
        scenario: Scenario,
        v_max: FloatArray,
        a_max: FloatArray,
        guesses: tuple[FloatArray, ...],
    ) -> PoseBound:
        """The nearest static pose to x_d(T) over the joint box ∩ the reachable box
        (selfmotion.feasibility.pose_bound), from q0, ``guesses`` and ``starts`` in all."""
        s = self.settings
        lo, hi = self.box()
        r_lo, r_hi = reachable_box(scenario.q0, scenario.qd0, scenario.t_final, v_max, a_max)
        lo2, hi2 = np.maximum(lo, r_lo), np.minimum(hi, r_hi)
        p, rot = pose_at(scenario, float(scenario.t_final))
        solver = self.pose_solver(orientation_length(s.tolerance, s.orientation_tolerance))
        return solver.solve(p, rot, lo2, hi2, starts=s.starts, guesses=(scenario.q0, *guesses))
