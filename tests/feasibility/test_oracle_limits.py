"""The oracle on success's criterion (issue 21): torque limits decide, infeasible only
when proved, the legacy criterion still selectable, the cache keeps them apart."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from selfmotion.bench import feasibility_batch as batch
from selfmotion.bench.scenarios import benchmark_scenario
from selfmotion.core.errors import SelfmotionError
from selfmotion.feasibility import oracle as oracle_module
from selfmotion.feasibility.cache import scenario_key
from selfmotion.feasibility.oracle import Oracle
from selfmotion.feasibility.oracle_settings import OracleSettings, joint_effort_limits
from selfmotion.feasibility.rigorous import RadialCertificate
from selfmotion.feasibility.static_bound import reachable_box
from selfmotion.robot.model import RobotModel
from selfmotion.scenarios.generate import GeneratorSettings
from selfmotion.scenarios.paper import Scenario
from selfmotion.scenarios.trajectory import Lissajous

pytest.importorskip("casadi")

FAST = OracleSettings(knots=20, starts=8)
LEGACY = OracleSettings(criterion="kinematic-legacy", knots=20, starts=8)


def _scenario(wam: RobotModel, offset: np.ndarray, amp: float) -> Scenario:
    q0 = 0.5 * (wam.lower + wam.upper) + 0.3
    c = wam.forward_kinematics(q0) + offset
    return Scenario(
        name="test",
        robot=wam,
        trajectory=Lissajous(
            centre=(float(c[0]), float(c[1]), float(c[2])),
            amplitude=(amp, amp, 0.0),
            omega=(np.pi, 2 * np.pi, 0.0),
        ),
        q0=q0,
        qd0=np.zeros(wam.n),
        t_final=1.0,
    ).validated()


def test_defaults_are_success_criterion_and_legacy_keeps_its_bounds(wam: RobotModel) -> None:
    s = OracleSettings()
    assert s.criterion == "limits" and s.margin == 0.0
    assert s.velocity_default == np.inf and s.acceleration == np.inf
    old = OracleSettings(criterion="kinematic-legacy")
    assert (old.margin, old.velocity_default, old.acceleration) == (1e-3, 2.0, 10.0)
    assert "criterion" not in old.as_dict()  # its cache keys are the pre-issue-21 ones
    with pytest.raises(SelfmotionError, match="criterion must be one of"):
        OracleSettings(criterion="torque")
    with pytest.raises(SelfmotionError, match="7 values"):
        joint_effort_limits(wam, OracleSettings(effort_limits=(1.0, 2.0)))


@pytest.mark.slow
def test_torque_need_above_a_lowered_effort_limit_is_not_feasible(wam: RobotModel) -> None:
    sc = _scenario(wam, np.zeros(3), 0.02)
    g2 = abs(float(wam.gravity(sc.q0)[1]))
    assert g2 > 10.0  # holding the shoulder against gravity alone needs this much
    raised = replace(FAST, effort_limits=(np.inf, 200.0) + (np.inf,) * 5)
    ok = Oracle(wam, raised).check(sc)
    assert ok.status == "feasible"
    # the witness's own torque, recomputed by Pinocchio, is inside the raised limit but
    # far above the lowered one
    assert g2 / 200.0 * 0.5 < ok.peak_torque_ratio <= 1.0
    # (fewer iterations: only "not feasible" is asserted, and the check decides that)
    lowered = replace(FAST, effort_limits=(np.inf, 1.0) + (np.inf,) * 5, max_iter=100)
    low = Oracle(wam, lowered).check(sc)
    assert low.status in ("infeasible", "unknown")
    # without the effort limit the same scenario is feasible and its torque is not checked
    free = Oracle(wam, FAST).check(sc)
    assert free.status == "feasible" and np.isnan(free.peak_torque_ratio)


@pytest.mark.slow
def test_an_unproved_bound_is_unknown_not_infeasible(
    wam: RobotModel, monkeypatch: pytest.MonkeyPatch
) -> None:
    far = _scenario(wam, np.array([3.0, 0.0, 0.0]), 0.01)
    assert Oracle(wam, FAST).check(far).status == "infeasible"  # proved by the radial bound

    def no_proof(*args: object, **kwargs: object) -> RadialCertificate:
        return RadialCertificate(
            lower_bound=0.0, proved=False, centre=np.zeros(3), free=(), evaluations=0
        )

    monkeypatch.setattr(oracle_module, "radial_certificate", no_proof)
    res = Oracle(wam, FAST).check(far)
    assert res.status == "unknown" and not res.proved and res.reach_bound > 1.5
    # the legacy criterion said "infeasible" from the multi-start bound alone
    assert Oracle(wam, LEGACY).check(far).status == "infeasible"


def test_reachable_box_without_an_acceleration_bound() -> None:
    v = np.array([1.0, np.inf])
    lo, hi = reachable_box(np.zeros(2), np.zeros(2), 2.0, v, np.full(2, np.inf))
    np.testing.assert_allclose([lo[0], hi[0]], [-2.0, 2.0])
    assert lo[1] == -np.inf and hi[1] == np.inf


def test_cache_separates_criteria_and_limits(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    gen = GeneratorSettings(t_final=0.5)
    new = batch.make_jobs("wam", None, 1, 0, gen, FAST, tmp_path, True)
    old = batch.make_jobs("wam", None, 1, 0, gen, LEGACY, tmp_path, True)
    first = batch.check_one(new[0])
    assert first["cached"] is False

    def boom(self: Oracle, scenario: Scenario) -> None:
        raise AssertionError("solved again")

    monkeypatch.setattr(Oracle, "check", boom)
    assert batch.check_one(new[0])["cached"] is True
    with pytest.raises(AssertionError, match="solved again"):
        batch.check_one(old[0])
    # another effort limit is another key too
    scenario = benchmark_scenario(batch._robot("wam", None), 0, 0, gen)
    keys = {
        scenario_key(scenario, 0, 0, gen, s)
        for s in (FAST, LEGACY, replace(FAST, effort_limits=(50.0,) * 7))
    }
    assert len(keys) == 3


def test_the_ceiling_reports_proved_infeasible_apart() -> None:
    from selfmotion.bench.feasibility_summary import feasibility_markdown, feasibility_summary

    verdicts = {0: "feasible", 1: "infeasible", 2: "infeasible", 3: "unknown"}
    f = feasibility_summary([], [], 4, verdicts, {"infeasible_proved": 1})
    head = feasibility_markdown(f)[1]
    assert "1 feasible, 2 infeasible (1 proved), 1 unknown of 4 scenarios" in head
