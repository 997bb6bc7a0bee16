"""The planner's log (selfmotion.methods.lookahead): one :class:`PlanEvent` per
solve, kept in ``LookaheadResolver.events``, a warning on the
``selfmotion.lookahead`` logger (``LOG``) when the solve leaves the resolver on
the safety layer, and one JSON line in the file named by
``$SELFMOTION_LOOKAHEAD_LOG`` (``EVENT_LOG_ENV``) when that is set."""

from __future__ import annotations

import logging
from dataclasses import dataclass

__all__ = ["EVENT_LOG_ENV", "LOG", "PlanEvent"]


LOG = logging.getLogger("selfmotion.lookahead")


# When set, every PlanEvent is appended to this file as one JSON line (with the
# resolver's label, e.g. the scenario name), from any process: how a benchmark run
# (whose rows have no column for the planner) keeps the planner's log.
EVENT_LOG_ENV = "SELFMOTION_LOOKAHEAD_LOG"


@dataclass(frozen=True)
class PlanEvent:
    """One solve: t (s, simulation time at which it started), solve_time (s, wall),
    status (IPOPT's return status, or why the plan was discarded: "over_budget",
    "check_failed"), fallback (True when this solve left the resolver on the safety
    layer), iterations (IPOPT's, both solves), start (s, the plan's first knot), warm
    (warm-started), reconfigured (the plan kept came from the reconfiguration start),
    budget (s, the time it was allowed: the replan period, or the initial budget),
    wall_time (s, its wall time; solve_time is the clock the budget is judged on,
    ``LookaheadSettings.clock``: wall time by default); following (a global plan's
    event: it leaves the path, and the windows follow its joint path); arrival (s,
    simulation time from which the plan is used: its start, or under
    ``timing="measured"`` t + solve_time when that is later; NaN for a discarded one)."""

    t: float
    solve_time: float
    status: str
    fallback: bool
    iterations: int
    start: float
    warm: bool
    reconfigured: bool = False
    budget: float = float("nan")
    wall_time: float = float("nan")
    following: bool = False
    arrival: float = float("nan")
