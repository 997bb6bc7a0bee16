"""Summary metrics of a run, as written to summary.json."""

from __future__ import annotations

from typing import Any

import numpy as np

from selfmotion.sim.loop import RunResult
from selfmotion.validation import FloatArray


def limit_margin(q: FloatArray, lower: FloatArray, upper: FloatArray) -> FloatArray:
    """Distance to the nearer joint limit (rad) per sample and joint; negative if crossed."""
    return np.minimum(q - lower, upper - q)


def summarize(result: RunResult, lower: FloatArray, upper: FloatArray) -> dict[str, Any]:
    """The fields of summary.json for one controller.

    status, stop_time (s or None), stop_reason, stop_joint (1-based or None),
    min_beta (per beta_i, min over the run), min_limit_margin (rad),
    final_error (m, |e| at the last logged sample), cost_C (33), wall_time (s).
    """
    log = result.log
    stop = result.stop
    return {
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
