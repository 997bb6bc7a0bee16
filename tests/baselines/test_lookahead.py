"""The receding-horizon planner `lookahead`: its plans, warm start, fallback and the loop."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("casadi")

from selfmotion.control.build import build_controller
from selfmotion.methods import registry
from selfmotion.methods.lookahead import LookaheadResolver, LookaheadSettings
from selfmotion.scenarios import paper_scenario
from selfmotion.sim.loop import simulate_scenario
from selfmotion.sim.plant import RigidBodyPlant
from selfmotion.sim.safety import SafetyMonitor

# The window tests run without the global plan (its own test is below).
SHORT = {"horizon": 0.6, "knots": 6, "reconfigure": False, "global_plan": False}


def _resolver(**kw: object) -> LookaheadResolver:
    s = paper_scenario()
    settings = LookaheadSettings(**{**SHORT, **kw})  # type: ignore[arg-type]
    return LookaheadResolver(s.robot, s.trajectory, s.t_final, settings=settings)


def _run(name_or_resolver: str | LookaheadResolver, t_final: float):
    scenario = paper_scenario().with_(t_final=t_final)
    ctrl = build_controller(scenario, "lookahead")
    if isinstance(name_or_resolver, LookaheadResolver):
        ctrl.resolver = name_or_resolver
    robot = scenario.robot
    plant = RigidBodyPlant(robot, scenario.plant_substeps)
    monitor = SafetyMonitor(robot.lower, robot.upper)
    result = simulate_scenario(scenario, ctrl, plant, monitor, "dynamic", engine="python")
    return result, ctrl.resolver


def test_the_plan_keeps_the_margin_and_the_bounds():
    """From the paper's start, whose task drives q1 into its lower limit within 0.5 s, the
    plan (sampled every ms, between the knots too) stays a margin inside every limit and
    within the velocity and acceleration bounds."""
    r = _resolver(horizon=1.0, knots=10)
    s = paper_scenario()
    plan = r.plan(0.0, 0.0, s.q0, s.qd0, budget=10.0)
    assert plan is not None
    t = np.arange(0.0, plan.end, 1e-3)
    q = np.array([plan.at(ti)[0] for ti in t])
    qd = np.array([plan.at(ti)[1] for ti in t])
    m = r.settings.margin
    assert np.all(q >= r.lower + m - 1e-9) and np.all(q <= r.upper - m + 1e-9)
    assert np.all(np.abs(qd) <= r.v_max + 1e-9)
    assert np.all(np.abs(plan.u) <= r.settings.acceleration + 1e-9)
    # The plan starts where it was asked to and does move q1 toward (not past) its limit.
    np.testing.assert_allclose(q[0], s.q0, atol=1e-9)
    assert q[:, 0].min() < s.q0[0] - 0.05


def test_warm_start_needs_fewer_ipopt_iterations_than_a_cold_start():
    """Five consecutive windows, each solved on the same problem from the shifted
    previous solution (with its multipliers) and from the cold DLS guess."""
    r = _resolver()
    s = paper_scenario()
    pb = r.problem
    plan = r.plan(0.0, 0.0, s.q0, s.qd0, budget=10.0)
    assert plan is not None
    warm_iters, cold_iters = 0, 0
    for k in range(1, 6):
        start = 0.1 * k
        q0, qd0 = plan.at(start)
        q0 = np.clip(q0, *pb.box)
        qd0 = r.stoppable(q0, qd0, pb)
        xd = r.targets(start, pb)
        z_warm, mult, warm = r.guess(start, q0, qd0, pb)
        assert warm and mult is not None
        warm_plan, _, it_w, _ = r._attempt(start, q0, qd0, xd, z_warm, mult, pb)
        _, _, it_c, _ = r._attempt(start, q0, qd0, xd, r.cold_guess(start, q0, qd0, pb), None, pb)
        assert warm_plan is not None
        warm_iters += it_w
        cold_iters += it_c
        r.last_solution = plan = warm_plan
    assert warm_iters < 0.8 * cold_iters, (warm_iters, cold_iters)


def test_a_failing_solve_falls_back_to_the_safety_layer_and_is_logged():
    """With IPOPT capped at one iteration (and unconverged iterates refused, which are
    otherwise used when they pass the re-check) no solve succeeds: every event is a
    fallback, every step runs safe_qp's law, and the run still completes."""
    r = _resolver(max_iter=1, accept_unconverged=False)
    result, used = _run(r, 0.25)
    assert used is r
    assert result.status == "completed", result.stop
    assert r.events and all(e.fallback for e in r.events)
    assert r.fallback_count == len(r.events)
    assert all(e.status != "Solve_Succeeded" for e in r.events)
    assert r.fallback_steps == r.steps


def test_a_solve_over_its_budget_is_discarded_and_says_so_in_the_log(tmp_path, monkeypatch, caplog):
    log_file = tmp_path / "events.jsonl"
    monkeypatch.setenv("SELFMOTION_LOOKAHEAD_LOG", str(log_file))
    r = _resolver(budget=1e-6)
    caplog.set_level("WARNING", logger="selfmotion.lookahead")
    result, _ = _run(r, 0.25)
    assert result.status == "completed"
    later = [e for e in r.events if e.start > 0.0]
    assert later and all(e.fallback and e.status == "over_budget" for e in later)
    # The initial plan has its own budget and was used.
    assert not r.events[0].fallback and r.events[0].budget == r.settings.initial_budget
    # Every solve is a JSON line of the event log, every fallback a warning.
    lines = [json.loads(x) for x in log_file.read_text().splitlines()]
    assert [x["status"] for x in lines] == [e.status for e in r.events]
    warnings = [m for m in caplog.messages if "over_budget" in m and "safe_qp" in m]
    assert len(warnings) == len(later)


def test_the_registered_method_completes_the_start_of_the_paper_scenario():
    """The first 0.5 s of the paper's scenario (q1 is driven to its limit at about 0.5 s
    by the methods without look-ahead), default settings, the dynamic loop."""
    assert "lookahead" in registry.names()
    # registered after safe_qp, the fallback it tracks in
    assert registry.names().index("lookahead") > registry.names().index("safe_qp")
    result, r = _run("lookahead", 0.5)
    assert result.status == "completed", result.stop
    robot = paper_scenario().robot
    q = result.log.q
    assert np.min(np.minimum(q - robot.lower, robot.upper - q)) > 0.0
    assert isinstance(r, LookaheadResolver)
    assert len(r.events) >= 5
    # The start error is 0.46 m; at 0.5 s lookahead has 0.07 m left (safe_qp 0.20 m).
    err = np.linalg.norm(result.log.e, axis=1)
    assert err[-1] < 0.25 * err[0]


def _scored_run(scenario, ctrl):
    """The benchmark's dynamic run of ``ctrl`` on a generated scenario, scored."""
    from selfmotion.bench.metrics import score_run

    robot = scenario.robot
    plant = RigidBodyPlant(robot, scenario.plant_substeps)
    monitor = SafetyMonitor(robot.lower, robot.upper)
    result = simulate_scenario(scenario, ctrl, plant, monitor, "dynamic", engine="python")
    return score_run(
        result,
        robot.lower,
        robot.upper,
        scenario=scenario.name,
        family=scenario.name.split("-", 2)[-1],
        controller="lookahead",
        mode="dynamic",
    )


@pytest.mark.slow
def test_the_global_plan_wins_a_scenario_that_needs_an_elbow_flip():
    """wam7-0007-toward_limit (seed 0, 4 s): the line drives q4 onto its margin at about
    2.1 s, and the target needs q4 to move 2.5 rad the other way, longer than the 1.2 s
    window. Every one-step method and the windows alone end 1.6 cm short (safe_qp); with
    the plan over the whole known x_d solved before the motion the run succeeds inside
    the limits, in the benchmark's dynamic loop."""
    from selfmotion.bench.robots import load_robot
    from selfmotion.scenarios.generate import GeneratorSettings, generate_scenario

    robot = load_robot("wam")
    scenario = generate_scenario(robot, 0, 7, GeneratorSettings())
    assert scenario.name == "wam7-0007-toward_limit"
    ctrl = build_controller(scenario, "lookahead")
    m = _scored_run(scenario, ctrl)
    r = ctrl.resolver
    assert isinstance(r, LookaheadResolver)
    assert r.events[0].status.startswith("global:") and r.global_reaches
    assert r.global_final_error < 5e-3
    assert m.success and not m.limit_violation, (m.final_error, m.stop_reason)
    assert m.final_error < 0.005 and m.min_limit_margin > 0.004


def _global_knot_errors(resolver: LookaheadResolver, scenario) -> np.ndarray:
    plan = resolver.solve_global(0.0, scenario.q0, scenario.qd0)
    assert plan is not None
    x = np.array([resolver.robot.forward_kinematics(q) for q in plan.q.T])
    t = np.minimum(plan.start + plan.h * np.arange(plan.q.shape[1]), scenario.t_final)
    xd = np.array([scenario.trajectory(float(tk))[0] for tk in t])
    return np.linalg.norm(x - xd, axis=1)


def test_the_centred_rollout_keeps_the_global_plan_on_the_path():
    """panda-0153-near_singular (seed 0, 4 s): from the plain DLS rollout the global
    plan reaches x_d(T) but leaves the path by 5.9 cm at t = 3.8 s to swing round
    (the windows then followed neither, final error 3.3 cm); the same stage from the
    limit-centred rollout never moves more than 1 cm away from the path (the knot
    error above its running minimum: the start error decaying does not count)."""
    from dataclasses import replace

    from selfmotion.bench.robots import load_robot
    from selfmotion.scenarios.generate import GeneratorSettings, generate_scenario

    robot = load_robot("panda")
    scenario = generate_scenario(robot, 0, 153, GeneratorSettings())
    assert scenario.name == "panda-0153-near_singular"
    errs = {}
    for k in (0.0, 0.5):
        r = build_controller(scenario, "lookahead").resolver
        assert isinstance(r, LookaheadResolver)
        # follow_weight 0: no arrival stage, which would re-solve a departing plan
        r.settings = replace(r.settings, centring=k, follow_weight=0.0)
        err = _global_knot_errors(r, scenario)
        errs[k] = float(np.max(err - np.minimum.accumulate(err)))
    assert errs[0.0] > 0.03  # the plain rollout's plan leaves the path
    assert errs[0.5] < 0.01


def test_a_follow_window_tracks_the_joint_path_it_is_given():
    """The follow NLP (WindowProblem(follow=True)) puts w sum_k c_k |q_k - q_ref,k|^2 in
    the cost: asked to track its own hand targets along a joint path that differs from
    the plain window's solution in the null space, it ends on that path with a large
    w and not with w = 0."""
    from selfmotion.methods.lookahead import WindowProblem

    r = _resolver(horizon=0.6, knots=6)
    s = paper_scenario()
    pb = WindowProblem(s.robot, r.settings, 0.6, 6, follow=True)
    q0 = s.q0
    # a path that moves the elbow-plane joints (q1, q3) against each other: a hand path
    tau = np.linspace(0.0, 1.0, pb.knots + 1)
    dq = np.zeros(s.robot.n)
    dq[0], dq[2] = 0.15, -0.15
    path = np.clip(q0[:, None] + np.outer(dq, tau), pb.box[0][:, None], pb.box[1][:, None])
    xd = np.array([s.robot.forward_kinematics(q) for q in path.T]).T
    z0 = pb.pack(*r.rollout(0.0, q0, s.qd0, pb.knots, pb.h, pb.box))
    ends = {}
    for w in (0.0, 100.0):
        z, *_ = pb.solve(z0, xd, q0, s.qd0, pb.box, r.v_max, r.a_max, terminal=(path, w))
        q, _, _ = pb.unpack(z)
        ends[w] = float(np.max(np.abs(q[:, -1] - path[:, -1])))
    assert ends[100.0] < 0.01
    assert ends[0.0] > 3.0 * ends[100.0]


def test_the_transcription_bounds_the_final_velocity_when_asked():
    """Transcription.solve(v_final=...) bounds |qd| at the last knot (the arrival
    stage of a global plan that leaves the path); without it the plan ends moving."""
    from selfmotion.feasibility.transcription import Transcription

    s = paper_scenario().with_(t_final=0.5)
    r = _resolver()
    tr = Transcription(s.robot, 10, 0.5, 100, tol=1e-6, constr_viol_tol=1e-8)
    xd = r.targets(0.0, tr)
    z0 = tr.pack(*r.rollout(0.0, s.q0, s.qd0, 10, tr.h, r.plan_box))
    w = (1.0, 10.0, 1e-6)
    free, _, _ = tr.solve(z0, xd, w, s.q0, s.qd0, r.plan_box, r.v_max, r.a_max)
    held, _, ok = tr.solve(
        z0, xd, w, s.q0, s.qd0, r.plan_box, r.v_max, r.a_max, np.full(s.robot.n, 0.05)
    )
    assert ok
    assert np.max(np.abs(tr.unpack(free)[1][:, -1])) > 0.2
    assert np.max(np.abs(tr.unpack(held)[1][:, -1])) <= 0.05 + 1e-8


@pytest.mark.slow
def test_windows_that_follow_a_global_plan_off_the_path_finish_it():
    """wam7-0049-large_error (seed 1, 10 s): the global plan reaches x_d(T) only by
    leaving the path by ~27 cm near t = 9.5 s to swing the arm round. Windows that track
    x_d (or the plan's hand) end in another null-space configuration, and the plan
    arrives at full speed at T, so that run ended 2.2-22.6 cm short; with the windows
    following the plan's joint path and the plan re-solved to arrive at rest, the run
    succeeds inside the limits."""
    from dataclasses import replace

    from selfmotion.bench.robots import load_robot
    from selfmotion.scenarios.generate import GeneratorSettings, generate_scenario

    robot = load_robot("wam")
    scenario = generate_scenario(robot, 1, 49, GeneratorSettings(t_final=10.0))
    assert scenario.name == "wam7-0049-large_error"
    finals = {}
    for weight in (0.0, 100.0):
        ctrl = build_controller(scenario, "lookahead")
        r = ctrl.resolver
        assert isinstance(r, LookaheadResolver)
        r.settings = replace(r.settings, follow_weight=weight)
        m = _scored_run(scenario, ctrl)
        assert not m.limit_violation
        assert r.global_reaches and r.global_departure > 0.1
        assert r.following == (weight > 0.0)
        finals[weight] = (m.success, m.final_error)
        if weight > 0.0:
            assert r.global_ is not None
            assert np.max(np.abs(r.global_.qd[:, -1])) < 1e-6  # arrival_velocity 0
    assert not finals[0.0][0] and finals[0.0][1] > 0.01
    assert finals[100.0][0] and finals[100.0][1] < 0.005, finals


def test_settings_are_checked():
    from selfmotion.core.errors import SelfmotionError

    with pytest.raises(SelfmotionError, match="correction"):
        LookaheadSettings(correction="nope")
    with pytest.raises(SelfmotionError, match="replan_period"):
        LookaheadSettings(replan_period=2.0, horizon=1.0)
    with pytest.raises(SelfmotionError, match="knots"):
        LookaheadSettings(knots=1)
    with pytest.raises(SelfmotionError, match="terminal_weight"):
        LookaheadSettings(terminal_weight=-1.0)
    with pytest.raises(SelfmotionError, match="follow_weight"):
        LookaheadSettings(follow_weight=float("nan"))
    with pytest.raises(SelfmotionError, match="arrival_velocity"):
        LookaheadSettings(arrival_velocity=-1.0)
    with pytest.raises(SelfmotionError, match="centring"):
        LookaheadSettings(centring=-1.0)
    with pytest.raises(SelfmotionError, match="clock"):
        LookaheadSettings(clock="sundial")
    with pytest.raises(SelfmotionError, match="global_max_iter"):
        LookaheadSettings(global_max_iter=0)


def test_the_tracking_inverse_is_damped_only_near_a_singularity():
    """The sigma_min schedule of dls: zero (the undamped inverse, to the bit) at or above
    the threshold; below it the correction J^# (alpha e) stays bounded by |alpha e| /
    (2 lambda), where the undamped one grows as 1 / sigma_min (wam7-0199-pose_path:
    sigma_min 0.004 m/rad turned a 3 mm error into about 1 rad/s)."""
    from selfmotion.core.errors import SelfmotionError
    from selfmotion.methods.common import damped_inverse
    from selfmotion.methods.lookahead.resolver import tracking_damping

    rng = np.random.default_rng(3)
    u, _ = np.linalg.qr(rng.standard_normal((6, 6)))
    v, _ = np.linalg.qr(rng.standard_normal((7, 7)))
    for sigma_min, expect_zero in ((0.3, True), (0.0501, True), (0.004, False), (0.0, False)):
        sv = np.array([1.9, 1.7, 1.1, 0.55, 0.4, sigma_min])
        jac = u @ np.diag(sv) @ v[:6]
        lam = tracking_damping(jac, LookaheadSettings().tracking_schedule())
        assert (lam == 0.0) == expect_zero, (sigma_min, lam)
        if not expect_zero:
            assert lam == pytest.approx(0.05 * np.sqrt(1.0 - (sigma_min / 0.05) ** 2), rel=1e-6)
            e = 2.0 * 3e-3 * u[:, 5]  # alpha e along the weakest direction: 6 mm/s
            assert np.linalg.norm(damped_inverse(jac, lam) @ e) <= 6e-3 / (2 * lam) * (1 + 1e-9)
    off = LookaheadSettings(tracking_damping=0.0).tracking_schedule()
    assert off is None and tracking_damping(jac, off) == 0.0  # off: the law of before
    with pytest.raises(SelfmotionError):
        LookaheadSettings(tracking_damping=-0.1)
    with pytest.raises(SelfmotionError):
        LookaheadSettings(tracking_threshold=0.0)
