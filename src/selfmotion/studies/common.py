"""What the studies share: the summary metrics of a run (summary.json), and a
failure during a run as a stop, not an exception."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from selfmotion.control.build import paper_subtasks
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray
from selfmotion.methods.obstacle_constraint import ClearanceRows
from selfmotion.robot.limits import limit_margin
from selfmotion.scenarios.paper import Scenario
from selfmotion.sim.log import RunLog
from selfmotion.sim.loop import RunResult
from selfmotion.sim.safety import StopEvent

__all__ = ["RUN_ERROR", "failed_run", "summarize"]

RUN_ERROR = "run_error"
"""Stop reason of a run that raised (bad input is checked before any run starts)."""


def failed_run(scenario: Scenario, controller: str, mode: str, exc: SelfmotionError) -> RunResult:
    """A run that raised ``exc`` while stepping, as a stopped run at t = 0.

    The log holds one row (t = 0, q0, qd0, x_d(0); everything else NaN) and
    the stop reason is ``"run_error"`` with the message as its detail, so a
    report shows it like any other stop and the command exits 0 (exit code 2
    is for bad input only).
    """
    n = scenario.robot.n
    n_beta = sum(s.size for s in paper_subtasks(scenario))
    log = RunLog.allocate(1, n, n_beta)
    log.t[0] = 0.0
    log.q[0] = scenario.q0
    log.qd[0] = scenario.qd0
    log.x_d[0] = scenario.trajectory(0.0)[0]
    stop = StopEvent(0.0, RUN_ERROR, None, None, str(exc))
    log.meta.update(
        controller=controller,
        mode=mode,
        dt=scenario.dt,
        t_final=scenario.t_final,
        stop=stop.to_dict(),
        n=n,
        engine=None,
    )
    return RunResult(log=log, status="stopped", stop=stop, wall_time=0.0)




def summarize(
    result: RunResult,
    lower: FloatArray,
    upper: FloatArray,
    clearance: ClearanceRows | None = None,
) -> dict[str, Any]:
    """The fields of summary.json for one controller.

    status, stop_time (s or None), stop_reason, stop_joint (1-based or None),
    min_beta (per beta_i, min over the run), min_limit_margin (rad),
    final_error (m, |e| at the last logged sample), cost_C (33), wall_time (s);
    with the obstacle rows ``clearance`` of a scene also ``clearance``:
    contact (a collision stop), min_clearance (m) and its body|obstacle pair.
    """
    log = result.log
    stop = result.stop
    out: dict[str, Any] = {
        "status": result.status,
        "stop_time": None if stop is None else float(stop.time),
        "stop_reason": None if stop is None else stop.reason,
        "stop_joint": None if stop is None else stop.joint,
        "min_beta": [float(v) for v in np.nanmin(log.beta, axis=0)],
        "min_limit_margin": float(np.nanmin(limit_margin(log.q, lower, upper))),
        "final_error": float(np.linalg.norm(log.e[-1])),
        "cost_C": log.cost(),
        "t_end": float(log.t[-1]),
        "wall_time": float(result.wall_time),
    }
    if clearance is not None and log.beta.shape[1] >= clearance.stop:
        from selfmotion.sim.scene_setup import score_clearance

        out["clearance"] = dataclasses.asdict(score_clearance(result, clearance))
    return out
