"""torque_lookahead (methods/lookahead with ``torque_limits``): plans and tracking
inside the arm's torque (motor-current) limits.

* the NLP's torque rows (casadi's recursion) equal Pinocchio's rnea + B qd, the
  independent form the plan's re-check uses, on random trajectories;
* a window plan keeps |R tau| + |R| F_c within plan_effort_fraction at every
  millisecond (between the knots too), where the plain plan on the same state
  does not;
* the warm start shifts the torque rows' multipliers with the rest;
* without a torque map (kinematic mode) it runs on the box alone;
* closed loop: the Panda scenario (seed 0, 4) on which lookahead exceeds an
  effort limit is a success with every limit kept;
* bad settings and limits the friction alone uses up are one-line errors.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

pytest.importorskip("casadi")

import casadi as ca

from selfmotion.bench.robots import load_robot
from selfmotion.bench.scenarios import benchmark_scenario
from selfmotion.bench.single_run import run_single
from selfmotion.core.errors import SelfmotionError
from selfmotion.feasibility.transcription import torque_row_constraints
from selfmotion.methods import registry
from selfmotion.methods.lookahead import LookaheadResolver, LookaheadSettings
from selfmotion.methods.torque_qp import torque_rows
from selfmotion.robot.limits import arm_limits
from selfmotion.robot.model import RobotModel
from selfmotion.scenarios.generate import GeneratorSettings

SHORT = {"horizon": 0.6, "knots": 6, "reconfigure": False, "global_plan": False}


@pytest.fixture(scope="module")
def panda() -> RobotModel:
    return load_robot("panda", None, None)


def _scenario(robot: RobotModel, index: int = 4):
    return benchmark_scenario(robot, 0, index, GeneratorSettings(t_final=4.0))


def _resolver(robot: RobotModel, torque: bool, effort_scale: float = 1.0, **kw: object):
    s = _scenario(robot)
    settings = LookaheadSettings(**{**SHORT, "torque_limits": torque, **kw})  # type: ignore[arg-type]
    limits = arm_limits(robot)
    limits = replace(limits, effort=limits.effort * effort_scale)
    name = "torque_lookahead" if torque else "lookahead"
    r = LookaheadResolver(
        s.robot, s.trajectory, s.t_final, settings=settings, limits=limits, name=name
    )
    return r, s, limits


def _ratio_every_ms(robot: RobotModel, plan, rows: np.ndarray) -> float:
    """max |R tau(t)| + |R| F_c over the plan sampled every ms (Pinocchio's rnea)."""
    worst = 0.0
    coulomb = np.abs(rows) @ robot.coulomb
    for t in np.arange(plan.start, plan.end - 1e-9, 1e-3):
        q, qd = plan.at(t)
        j = min(int((t - plan.start) / plan.h + 1e-9), plan.u.shape[1] - 1)
        tau = pin.rnea(robot.model, robot.data, q, qd, plan.u[:, j]) + robot.viscous * qd
        worst = max(worst, float(np.max(np.abs(rows @ tau) + coulomb)))
    return worst


def test_the_nlp_rows_equal_pinocchio_on_random_trajectories(panda: RobotModel) -> None:
    rng = np.random.default_rng(3)
    n, big_n, h = panda.n, 4, 0.1
    rows = torque_rows(arm_limits(panda), 1.0)
    q, qd, u = ca.SX.sym("q", n, big_n + 1), ca.SX.sym("qd", n, big_n + 1), ca.SX.sym("u", n, big_n)
    f = ca.Function("g", [q, qd, u], [torque_row_constraints(panda, rows, q, qd, u, h)])
    for _ in range(3):
        qv = rng.uniform(panda.lower, panda.upper, (big_n + 1, n)).T
        vv = rng.uniform(-2.0, 2.0, (n, big_n + 1))
        uv = rng.uniform(-10.0, 10.0, (n, big_n))
        got = np.asarray(f(qv, vv, uv)).reshape(3, big_n, -1)  # [point][interval][row]
        for j in range(big_n):
            qm = qv[:, j] + 0.5 * h * vv[:, j] + 0.125 * h * h * uv[:, j]
            vm = vv[:, j] + 0.5 * h * uv[:, j]
            points = ((qv[:, j], vv[:, j]), (qm, vm), (qv[:, j + 1], vv[:, j + 1]))
            for p, (qq, vq) in enumerate(points):
                tau = pin.rnea(panda.model, panda.data, qq, vq, uv[:, j]) + panda.viscous * vq
                np.testing.assert_allclose(got[p, j], rows @ tau, rtol=1e-9, atol=1e-9)


def test_a_window_plan_keeps_the_torque_rows_where_the_plain_one_does_not(
    panda: RobotModel,
) -> None:
    # Limits at 0.45 of the URDF's: the plain plan of this large_error start needs more.
    scale = 0.45
    plain, s, limits = _resolver(panda, False, scale)
    kept, _, _ = _resolver(panda, True, scale)
    rows = torque_rows(limits, 1.0)
    p0 = plain.plan(0.0, 0.0, s.q0, s.qd0, budget=30.0)
    p1 = kept.plan(0.0, 0.0, s.q0, s.qd0, budget=30.0)
    assert p0 is not None and p1 is not None
    assert _ratio_every_ms(panda, p0, rows) > 1.0  # the case bites
    fraction = kept.settings.plan_effort_fraction
    # the NLP bounds the rows at the interval ends and midpoints; between them the
    # torque is smooth in t, so a small excess over the fraction is allowed, not the limit
    assert _ratio_every_ms(panda, p1, rows) <= fraction + 0.02
    assert kept.plan_torque_ratio(p1.q, p1.qd, p1.u, p1.h) <= 1.0
    # and the plan's speeds stay inside plan_velocity_fraction of the limit
    vmax = kept.settings.plan_velocity_fraction * plain.v_max
    assert np.all(np.abs(p1.qd) <= vmax[:, None] + 1e-6)


def test_the_warm_start_shifts_the_torque_rows_multipliers(panda: RobotModel) -> None:
    r, s, _ = _resolver(panda, True)
    pb = r.problem
    assert pb.n_rows == torque_rows(r.torque_law.limits, 1.0).shape[0] > 0
    plan = r.plan(0.0, 0.0, s.q0, s.qd0, budget=30.0)
    assert plan is not None and plan.lam_g.size == pb.n_g
    _, mult, warm = r.guess(0.1, *plan.at(0.1), pb)
    assert warm and mult is not None
    assert mult[1].size == pb.n_g
    # the shifted torque multipliers are the old ones one interval on (block by block)
    k, nr, n = pb.knots, pb.n_rows, pb.n
    old = plan.lam_g[3 * n * k :].reshape(3, k, nr)
    new = mult[1][3 * n * k :].reshape(3, k, nr)
    np.testing.assert_array_equal(new[:, : k - 1], old[:, 1:])
    np.testing.assert_array_equal(new[:, k - 1], 0.0)


@pytest.mark.slow
def test_without_a_torque_map_it_runs_on_the_box_alone(panda: RobotModel) -> None:
    # kinematic mode has no torque map: the tracking law projects into the box only
    s = _scenario(panda, 0).with_(t_final=1.0)
    row = run_single(s, "torque_lookahead", "kinematic", 0.01, "python").row()
    assert row["completed"] and row["within_limits"] and row["velocity_ratio"] <= 1.0
    assert row["final_error"] < 0.01


@pytest.mark.slow
def test_registered_and_keeps_the_limits_where_lookahead_does_not(panda: RobotModel) -> None:
    assert "torque_lookahead" in registry.names()
    s = _scenario(panda, 4)
    plain = run_single(s, "lookahead", "dynamic", 0.01, "python").row()
    kept = run_single(s, "torque_lookahead", "dynamic", 0.01, "python").row()
    assert plain["limit_fault"] == "torque_limit" and plain["torque_ratio"] > 1.0
    assert kept["success"] and kept["limit_fault"] == ""
    assert kept["torque_ratio"] <= 1.0 and kept["velocity_ratio"] <= 1.0


def test_bad_settings_and_limits_are_one_line_errors(panda: RobotModel, monkeypatch) -> None:
    for bad in (0.0, 1.5, float("nan")):
        with pytest.raises(SelfmotionError, match="plan_effort_fraction"):
            LookaheadSettings(plan_effort_fraction=bad)
        with pytest.raises(SelfmotionError, match="plan_velocity_fraction"):
            LookaheadSettings(plan_velocity_fraction=bad)
    # a Coulomb friction (neither built-in arm models one) that takes 0.9 of joint 5's
    # limit, more than the plan's 0.85
    limits = arm_limits(panda)
    monkeypatch.setattr(panda, "coulomb", np.array([0, 0, 0, 0, 0.9 * 12.0, 0, 0]))
    tiny = limits
    s = _scenario(panda)
    settings = LookaheadSettings(**{**SHORT, "torque_limits": True})  # type: ignore[arg-type]
    message = r"torque row 5: the Coulomb friction alone takes 0\.9"
    with pytest.raises(SelfmotionError, match=message):
        LookaheadResolver(s.robot, s.trajectory, s.t_final, settings=settings, limits=tiny)


def test_its_event_log_lines_name_the_method(panda: RobotModel, tmp_path, monkeypatch) -> None:
    import json

    log = tmp_path / "events.jsonl"
    monkeypatch.setenv("SELFMOTION_LOOKAHEAD_LOG", str(log))
    for torque in (False, True):
        r, s, _ = _resolver(panda, torque)
        r.label = s.name
        assert r.plan(0.0, 0.0, s.q0, s.qd0, budget=30.0) is not None
    plain, kept = (json.loads(line) for line in log.read_text().splitlines())
    assert "method" not in plain  # lookahead's lines are as they were
    assert kept["method"] == "torque_lookahead" and kept["run"] == plain["run"] == s.name
