"""What one benchmark run is scored on (one row of the per-run table).

success_position = completed (t_final reached, no stop) AND every logged q inside its
limits AND every beta_i > 0 at every logged step AND |e(t_end)| < tolerance.
With a scene (the ``obstacle`` family, selfmotion.sim.scene_setup) success
also requires no contact (``contact``: the run stopped with ``collision``);
beta_i there means the paper's subtasks (62), (63) only: the obstacle
subtask's beta = d - d_safe is scored as ``min_clearance`` (m, the smallest
link-obstacle distance, at the pair ``clearance_pair``), since dipping below
d_safe is not a contact. ``obstacle_feasible`` is the family's construction
verdict (selfmotion.bench.obstacle_family), "" without a scene.

rms_error = sqrt(mean_k |e_k|^2) (m) over the logged steps; cost_w is the
paper's (33) C = int qd^T W qd dt with each method's own W (as logged, so it
is not comparable across methods whose W differ in scale); cost_qd is the
same integral with W = I (rad^2/s), comparable across methods; peak_torque
is max_k,i |tau_i| (N m, NaN in kinematic mode); min_manipulability is
min_k sqrt(det(J J^T)) (m^3, the last beta column of the paper's subtasks).
peak_torque_ratio = max_i max_k |tau_i| / tau_i^max over the joints with a finite
effort limit in the model (the Panda's URDF has them, the WAM's description none:
NaN), and peak_torque_joint the 1-based joint where it occurs (0 if none);
task_error_integral = int |e| dt (m s, rectangle rule over the logged steps), the
integrated task error.
On a task with an orientation (selfmotion.tasks.pose) the log has e_rot:
final_orientation_error and rms_orientation_error are |e_rot| (deg) at the
end and its RMS over the logged steps, and success also requires the final
orientation error below ``orientation_tolerance`` (deg, 1 by default);
final_error and rms_error stay the position error (m). Both orientation
columns are NaN on a position task.
Limits (issue 21; docs/benchmark.md "Success"). ``limits`` names what
success counted (selfmotion.core.criteria.LIMIT_CRITERIA): ``position``
is the success above, the criterion of every table before issue 21, kept
in ``success_position`` whatever the criterion; ``position+velocity`` also
requires every logged |qd_i| <= velocity_i; ``all`` also requires, in dynamic
mode, every logged |tau_i| <= effort_i (and on the WAM every motor current
<= 3.91 A). ``velocity_ratio`` / ``velocity_joint`` / ``velocity_time`` and
``torque_ratio`` / ``torque_joint`` / ``torque_time`` are the peak load, where
it is and the first time it exceeds 1 (selfmotion.robot.limit_load; NaN, 0,
NaN when unknown or never), whatever the criterion. The first counted excess
marks the run failed at that step: ``limit_fault`` is ``velocity_limit`` or
``torque_limit`` (the earlier of the two counted; "" if none) and
``fault_time`` its time. The simulation does not stop there (the log is the
same under every criterion), so one run can be scored under each.
``loop`` is the simulation loop that made the run ("python" or "compiled");
the timing columns' meaning depends on it (see selfmotion.bench.single_run).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from selfmotion.core.criteria import (
    DEFAULT_ORIENTATION_TOLERANCE,
    DEFAULT_TOLERANCE,
    check_criterion,
)
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray
from selfmotion.methods.obstacle_constraint import ClearanceRows
from selfmotion.robot.limit_load import LimitLoad, torque_load, velocity_load
from selfmotion.robot.limits import ArmLimits, limit_margin
from selfmotion.sim.loop import RunResult

if TYPE_CHECKING:
    from selfmotion.sim.scene_setup import ClearanceScore

__all__ = ["RunMetrics", "score_run"]


@dataclass(frozen=True)
class RunMetrics:
    """The scores of one run; see the module docstring."""

    scenario: str
    family: str
    controller: str
    mode: str
    loop: str
    status: str
    stop_reason: str
    stop_time: float
    stop_joint: int
    t_end: float
    completed: bool
    within_limits: bool
    beta_positive: bool
    final_error: float
    rms_error: float
    success: bool
    limit_violation: bool
    min_limit_margin: float
    min_beta: float
    min_manipulability: float
    cost_w: float
    cost_qd: float
    peak_torque: float
    peak_torque_ratio: float
    peak_torque_joint: int
    task_error_integral: float
    resolve_us_median: float
    resolve_us_p95: float
    step_us_median: float
    step_us_p95: float
    wall_time: float
    contact: bool = False
    min_clearance: float = float("nan")
    clearance_pair: str = ""
    obstacle_feasible: str = ""
    final_orientation_error: float = float("nan")
    rms_orientation_error: float = float("nan")
    limits: str = "position"
    success_position: bool = False
    velocity_ratio: float = float("nan")
    velocity_joint: int = 0
    velocity_time: float = float("nan")
    torque_ratio: float = float("nan")
    torque_joint: int = 0
    torque_time: float = float("nan")
    limit_fault: str = ""
    fault_time: float = float("nan")

    def row(self) -> dict[str, Any]:
        return asdict(self)


def score_run(
    result: RunResult,
    lower: FloatArray,
    upper: FloatArray,
    *,
    scenario: str,
    family: str,
    controller: str,
    mode: str,
    loop: str = "python",
    tolerance: float = DEFAULT_TOLERANCE,
    resolve_us: tuple[float, float] = (float("nan"), float("nan")),
    step_us: tuple[float, float] = (float("nan"), float("nan")),
    clearance: tuple[ClearanceRows, ClearanceScore] | None = None,
    obstacle_feasible: str = "",
    effort_limit: FloatArray | None = None,
    orientation_tolerance: float = DEFAULT_ORIENTATION_TOLERANCE,
    arm: ArmLimits | None = None,
    criterion: str = "position",
) -> RunMetrics:
    """RunMetrics of ``result`` (a run of ``controller`` on ``scenario``); with
    ``clearance`` (the obstacle rows and their score) the run had a scene;
    ``effort_limit`` (N m per joint; values >= 1e300 or non-finite mean none) for
    peak_torque_ratio; ``orientation_tolerance`` (deg) for a pose task's success;
    ``arm`` the arm's limits for the velocity and torque loads
    and ``criterion`` what success counts (module docstring; without ``arm`` no
    load is known, so only the position criterion can be asked for)."""
    check_criterion(criterion)
    if arm is None and criterion != "position":
        raise SelfmotionError(f"--limits {criterion} needs the arm's limits (ArmLimits)")
    log = result.log
    stop = result.stop
    q = log.q[np.isfinite(log.q).all(axis=1)]
    margin = float(np.min(limit_margin(q, lower, upper))) if q.size else float("nan")
    paper = log.beta
    if clearance is not None:
        rows = clearance[0]
        paper = np.delete(log.beta, np.arange(rows.start, rows.stop), axis=1)
    beta = paper[np.isfinite(paper).all(axis=1)]
    min_beta = float(np.min(beta)) if beta.size else float("nan")
    e = log.e[np.isfinite(log.e).all(axis=1)]
    err = np.linalg.norm(e, axis=1)
    final_error = float(err[-1]) if err.size else float("nan")
    rms = float(np.sqrt(np.mean(err**2))) if err.size else float("nan")
    qd = log.qd[np.isfinite(log.qd).all(axis=1)]
    cost_qd = float(np.einsum("ki,ki->", qd, qd) * log.dt)
    tau = log.tau[np.isfinite(log.tau).all(axis=1)]
    peak = float(np.max(np.abs(tau))) if tau.size else float("nan")
    ratio, ratio_joint = float("nan"), 0
    if tau.size and effort_limit is not None:
        lim = np.asarray(effort_limit, dtype=float)
        has = np.isfinite(lim) & (lim > 0.0) & (lim < 1e300)
        if np.any(has):
            per_joint = np.where(has, np.max(np.abs(tau), axis=0) / np.where(has, lim, 1.0), -1.0)
            ratio_joint = int(np.argmax(per_joint)) + 1
            ratio = float(per_joint[ratio_joint - 1])
    iae = float(np.sum(err) * log.dt) if err.size else float("nan")
    final_rot = rms_rot = float("nan")
    oriented = True
    if log.e_rot is not None:
        rot = np.degrees(np.linalg.norm(log.e_rot[np.isfinite(log.e_rot).all(axis=1)], axis=1))
        final_rot = float(rot[-1]) if rot.size else float("nan")
        rms_rot = float(np.sqrt(np.mean(rot**2))) if rot.size else float("nan")
        oriented = bool(final_rot < orientation_tolerance)
    completed = result.status == "completed"
    within = bool(margin >= 0.0)
    positive = bool(min_beta > 0.0)
    contact = clearance is not None and clearance[1].contact
    success_position = bool(
        completed and within and positive and final_error < tolerance and not contact
        and oriented
    )
    vel = tor = LimitLoad()
    if arm is not None:
        vel = velocity_load(arm, log.t, log.qd)
        tor = torque_load(arm, log.t, log.tau)
    fault, fault_time = _first_fault(criterion, vel, tor)
    return RunMetrics(
        scenario=scenario,
        family=family,
        controller=controller,
        mode=mode,
        loop=loop,
        status=result.status,
        stop_reason="" if stop is None else stop.reason,
        stop_time=float("nan") if stop is None else float(stop.time),
        stop_joint=0 if stop is None or stop.joint is None else int(stop.joint),
        t_end=float(log.t[-1]),
        completed=completed,
        within_limits=within,
        beta_positive=positive,
        final_error=final_error,
        rms_error=rms,
        success=success_position and not fault,
        limit_violation=stop is not None and stop.reason == "joint_limit",
        min_limit_margin=margin,
        min_beta=min_beta,
        min_manipulability=float(np.min(beta[:, -1])) if beta.size else float("nan"),
        cost_w=log.cost(),
        cost_qd=cost_qd,
        peak_torque=peak,
        peak_torque_ratio=ratio,
        peak_torque_joint=ratio_joint,
        task_error_integral=iae,
        resolve_us_median=resolve_us[0],
        resolve_us_p95=resolve_us[1],
        step_us_median=step_us[0],
        step_us_p95=step_us[1],
        wall_time=float(result.wall_time),
        contact=bool(contact),
        min_clearance=float("nan") if clearance is None else clearance[1].min_clearance,
        clearance_pair="" if clearance is None else clearance[1].pair,
        obstacle_feasible=obstacle_feasible,
        final_orientation_error=final_rot,
        rms_orientation_error=rms_rot,
        limits=criterion,
        success_position=success_position,
        velocity_ratio=vel.ratio,
        velocity_joint=vel.joint,
        velocity_time=vel.time,
        torque_ratio=tor.ratio,
        torque_joint=tor.joint,
        torque_time=tor.time,
        limit_fault=fault,
        fault_time=fault_time,
    )


def _first_fault(criterion: str, vel: LimitLoad, tor: LimitLoad) -> tuple[str, float]:
    """The first limit ``criterion`` counts that the run exceeded, and when ("", NaN if none).
    A kinematic run's torque load is unknown (NaN), so ``all`` counts velocity there."""
    counted: list[tuple[float, str]] = []
    if criterion in ("position+velocity", "all") and vel.exceeded:
        counted.append((vel.time, "velocity_limit"))
    if criterion == "all" and tor.exceeded:
        counted.append((tor.time, "torque_limit"))
    if not counted:
        return "", float("nan")
    time, name = min(counted)
    return name, time
