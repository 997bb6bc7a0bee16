"""lookahead's replans against the simulation's clock (issue 21, item 5): a solve that
took X s is applied X s after it started, the previous plan runs meanwhile, and the
next replan waits for the planner; the stepped model of before stays selectable."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("casadi")

from selfmotion.control.build import build_controller
from selfmotion.core.errors import SelfmotionError
from selfmotion.methods.lookahead import LookaheadResolver, LookaheadSettings
from selfmotion.scenarios import paper_scenario
from selfmotion.sim.loop import simulate_scenario
from selfmotion.sim.plant import RigidBodyPlant
from selfmotion.sim.safety import SafetyMonitor

SHORT = {"horizon": 0.6, "knots": 6, "reconfigure": False, "global_plan": False}
SLOW_SOLVE = 0.25  # s, the injected solve time of every replan


def _run(settings: LookaheadSettings, t_final: float):
    """The paper's scenario, every solve timed at SLOW_SOLVE s (a fake clock), and the
    plan in use at every control step."""
    scenario = paper_scenario().with_(t_final=t_final)
    ctrl = build_controller(scenario, "lookahead")
    r = LookaheadResolver(scenario.robot, scenario.trajectory, scenario.t_final, settings=settings)
    r._elapsed = lambda begin: (SLOW_SOLVE, SLOW_SOLVE)  # type: ignore[method-assign]
    used: list[tuple[float, object]] = []
    resolve = r.resolve

    def spy(inp):  # type: ignore[no-untyped-def]
        out = resolve(inp)
        used.append((inp.t, r.active))
        return out

    r.resolve = spy  # type: ignore[method-assign]
    ctrl.resolver = r
    robot = scenario.robot
    result = simulate_scenario(
        scenario,
        ctrl,
        RigidBodyPlant(robot, scenario.plant_substeps),
        SafetyMonitor(robot.lower, robot.upper),
        "dynamic",
        engine="python",
    )
    return result, r, used


def test_a_slow_replan_is_applied_late_and_the_previous_plan_runs_meanwhile() -> None:
    s = LookaheadSettings(**SHORT)  # type: ignore[arg-type]
    assert (s.timing, s.clock, s.budget) == ("measured", "wall", None)
    result, r, used = _run(s, 0.65)
    assert result.status == "completed", result.stop
    ev = r.events
    # the initial plan at once; then replans at t = 0, 0.3, 0.6 (one planner: each waits
    # for the previous solve, 0.25 s, rounded up to the 0.1 s period)
    np.testing.assert_allclose([e.t for e in ev], [0.0, 0.0, 0.3, 0.6], atol=1e-9)
    assert not any(e.fallback for e in ev)
    np.testing.assert_allclose([e.arrival for e in ev], [0.0, 0.25, 0.55, 0.85], atol=1e-9)
    np.testing.assert_allclose([e.start for e in ev[1:]], [0.1, 0.4, 0.7], atol=1e-9)
    # the plan in use: the initial one until the second arrives at 0.25 s (not at its
    # start, 0.1 s), that one until 0.55 s
    first = next(p for t, p in used if t == 0.0)
    by_time = [(t, p) for t, p in used]
    before = [p for t, p in by_time if t < 0.25 - 1e-9]
    between = [p for t, p in by_time if 0.25 + 1e-9 < t < 0.55 - 1e-9]
    assert before and all(p is first for p in before)
    assert between and all(p is not first and p is between[0] for p in between)
    assert between[0].start == pytest.approx(0.1)
    assert r.fallback_steps == 0


def test_the_stepped_cpu_model_drops_the_slow_plan_as_before() -> None:
    s = LookaheadSettings(**SHORT, timing="stepped")  # type: ignore[arg-type]
    assert s.clock == "cpu"
    result, r, _ = _run(s, 0.35)
    assert result.status == "completed", result.stop
    later = r.events[1:]
    assert later and all(e.fallback and e.status == "over_budget" for e in later)
    np.testing.assert_allclose([e.t for e in later], [0.0, 0.1, 0.2, 0.3], atol=1e-9)
    # (under "stepped" each failed replan moves the fallback's start one period on
    # before it is reached, so a run of late plans leaves the initial plan tracked)


def test_a_measured_solve_past_its_deadline_is_dropped_and_the_fallback_starts() -> None:
    s = LookaheadSettings(**SHORT, budget=0.05)  # type: ignore[arg-type]
    result, r, used = _run(s, 0.35)
    assert result.status == "completed", result.stop
    later = r.events[1:]
    assert later and all(e.fallback and e.status == "over_budget" for e in later)
    # the deadline frees the planner: one replan per period
    np.testing.assert_allclose([e.t for e in later], [0.0, 0.1, 0.2, 0.3], atol=1e-9)
    assert all(p is None for t, p in used if t >= 0.1 + 1e-9)
    assert all(p is not None for t, p in used if t < 0.1 - 1e-9)
    assert r.fallback_steps > 0


def test_timing_is_checked() -> None:
    with pytest.raises(SelfmotionError, match="timing"):
        LookaheadSettings(timing="sundial")
    assert LookaheadSettings(timing="stepped", clock="wall").clock == "wall"
