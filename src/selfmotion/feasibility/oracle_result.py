"""What the oracle (selfmotion.feasibility.oracle) says about one scenario: its
verdict (one of ``STATUSES``: feasible, infeasible, unknown), the errors of the best
trajectory found, the static and rigorous bounds behind an infeasible verdict, and
the row it is stored as (selfmotion.feasibility.cache, the benchmark's tables)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

__all__ = ["STATUSES", "OracleResult"]


STATUSES = ("feasible", "infeasible", "unknown")


@dataclass
class OracleResult:
    """What the oracle says about one scenario (see selfmotion.feasibility.oracle).

    final_error, rms_error (m) of the best trajectory found (independent check);
    margin (rad) used; solve_time (s, both stages and the bound); ipopt_status
    of the last stage run; static_bound (m, joint box) and reach_bound (m, joint
    box ∩ reachable box) with limiting joints (1-based) and the minimiser,
    computed when the trajectory did not succeed; for an infeasible verdict
    proved_bound (m), the rigorous radial lower bound of :mod:`.rigorous` over
    the margin box, and proved = proved_bound >= tolerance; peak_velocity_ratio and
    peak_torque_ratio (max_i |qd_i| / v_i, |tau_i| / tau_i^max of the best trajectory,
    NaN where no joint has a finite limit or, for the torque, under the legacy
    criterion); final_orientation_error, rms_orientation_error (deg, |log3(R_d R^T)|
    of the best trajectory) on a pose task, NaN on a position task.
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
    peak_velocity_ratio: float = float("nan")
    peak_torque_ratio: float = float("nan")
    extra: dict[str, Any] = field(default_factory=dict)
    final_orientation_error: float = float("nan")
    rms_orientation_error: float = float("nan")

    def row(self) -> dict[str, Any]:
        """The stored row; a position scenario's has no orientation keys (its rows are
        what they were before the pose oracle)."""
        d = asdict(self)
        if math.isnan(self.final_orientation_error) and math.isnan(self.rms_orientation_error):
            del d["final_orientation_error"], d["rms_orientation_error"]
        d["limiting_joints"] = list(self.limiting_joints)
        d["bound_q"] = list(self.bound_q)
        return d

    @classmethod
    def from_row(cls, d: dict[str, Any]) -> OracleResult:
        d = dict(d)
        d["limiting_joints"] = tuple(d.get("limiting_joints", ()))
        d["bound_q"] = tuple(d.get("bound_q", ()))
        return cls(**d)
