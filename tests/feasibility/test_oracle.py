"""The oracle: a feasible small scenario, an infeasible one with its certificate, the cache."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from selfmotion.bench import feasibility_batch as batch
from selfmotion.feasibility.cache import ENV_VAR, cache_dir
from selfmotion.feasibility.oracle import Oracle
from selfmotion.feasibility.oracle_settings import OracleSettings
from selfmotion.feasibility.static_bound import reachable_box
from selfmotion.robot.model import RobotModel
from selfmotion.scenarios.generate import GeneratorSettings, generate_scenario
from selfmotion.scenarios.paper import Scenario
from selfmotion.scenarios.trajectory import Lissajous

pytest.importorskip("casadi")

FAST = OracleSettings(knots=20, starts=8)


def _scenario(wam: RobotModel, centre: np.ndarray, amp: float) -> Scenario:
    q0 = 0.5 * (wam.lower + wam.upper) + 0.3
    c = (float(centre[0]), float(centre[1]), float(centre[2]))
    return Scenario(
        name="test",
        robot=wam,
        trajectory=Lissajous(centre=c, amplitude=(amp, amp, 0.0), omega=(np.pi, 2 * np.pi, 0.0)),
        q0=q0,
        qd0=np.zeros(wam.n),
        t_final=1.0,
    ).validated()


def test_small_figure_eight_is_feasible(wam: RobotModel) -> None:
    q0 = 0.5 * (wam.lower + wam.upper) + 0.3
    res = Oracle(wam, FAST).check(_scenario(wam, wam.forward_kinematics(q0), 0.02))
    assert res.status == "feasible"
    assert res.final_error < 1e-3
    assert res.rms_error < 0.01
    assert res.min_margin >= FAST.margin - FAST.check_tol
    assert np.isnan(res.reach_bound)  # no certificate needed


def test_target_three_metres_away_is_infeasible_with_certificate(wam: RobotModel) -> None:
    q0 = 0.5 * (wam.lower + wam.upper) + 0.3
    far = wam.forward_kinematics(q0) + np.array([3.0, 0.0, 0.0])
    res = Oracle(wam, FAST).check(_scenario(wam, far, 0.01))
    assert res.status == "infeasible"
    assert res.static_bound > 1.5
    assert res.reach_bound >= res.static_bound - 1e-9
    assert res.final_error >= res.reach_bound - 1e-6  # no trajectory beats the bound
    assert len(res.bound_q) == wam.n
    assert res.proved and 0.01 <= res.proved_bound <= res.static_bound + 1e-12


def test_reachable_box_matches_bang_coast_travel() -> None:
    lo, hi = reachable_box(
        np.zeros(2), np.array([0.0, 1.0]), 1.0, np.full(2, 2.0), np.full(2, 10.0)
    )
    # joint 1 from rest: 0.2 s at 10 rad/s^2 (0.2 rad), then 0.8 s at 2 rad/s (1.6 rad)
    np.testing.assert_allclose(hi[0], 1.8)
    np.testing.assert_allclose(lo[0], -1.8)
    # joint 2 moving at +1: up, 0.1 s to 2 rad/s (0.15 rad) then 1.8 rad; down, 0.3 s to -2
    np.testing.assert_allclose(hi[1], 0.15 + 1.8)
    np.testing.assert_allclose(lo[1], -(-0.3 + 0.45 + 1.4))


def test_cache_returns_without_solving(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    gen = GeneratorSettings(t_final=0.5)
    jobs = batch.make_jobs("wam", None, 1, 0, gen, FAST, tmp_path, True)
    first = batch.check_one(jobs[0])
    assert first["cached"] is False
    assert len(list(tmp_path.glob("*.json"))) == 1

    def boom(self: Oracle, scenario: Scenario) -> None:
        raise AssertionError("solved again")

    monkeypatch.setattr(Oracle, "check", boom)
    again = batch.check_one(jobs[0])
    assert again["cached"] is True
    assert again["status"] == first["status"]
    assert again["final_error"] == first["final_error"]
    # another margin is another key: it must solve (and so hit the patched check)
    other = batch.make_jobs(
        "wam", None, 1, 0, gen, OracleSettings(knots=20, margin=0.01), tmp_path, True
    )
    with pytest.raises(AssertionError, match="solved again"):
        batch.check_one(other[0])


def test_cache_dir_argument_then_environment(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(ENV_VAR, str(tmp_path / "env"))
    assert cache_dir() == tmp_path / "env"
    assert cache_dir(tmp_path / "arg") == tmp_path / "arg"
    monkeypatch.delenv(ENV_VAR)
    assert cache_dir().parts[-3:] == (".cache", "selfmotion", "feasibility")


def test_generator_limit_reach_check_redraws_a_target_in_the_hole(wam: RobotModel) -> None:
    # WAM seed 0 scenario 92: its final target lies in the hole the elbow limit leaves.
    plain = generate_scenario(wam, 0, 92, GeneratorSettings())
    checked = generate_scenario(wam, 0, 92, GeneratorSettings(limit_reach_check=True))
    assert not np.allclose(plain.q0, checked.q0)
    solver = Oracle(wam, FAST).static_solver()
    lo, hi = solver.box(1e-3)
    for sc, far in ((plain, True), (checked, False)):
        x_t = sc.trajectory(sc.t_final)[0]
        d = solver.solve(x_t, lo, hi, starts=8, guesses=(sc.q0,)).distance
        assert (d >= 0.01) is far


def test_rigorous_radial_bound_proves_the_elbow_hole(wam: RobotModel) -> None:
    from selfmotion.feasibility.rigorous import radial_certificate, radial_geometry

    s, k, lip = radial_geometry(wam)
    np.testing.assert_allclose(s, 0.0, atol=1e-12)  # the WAM's spherical shoulder
    assert k == 3 and lip[-1] < 1e-12  # the task point is on the last axis
    sc = generate_scenario(wam, 0, 92)
    x_t = sc.trajectory(sc.t_final)[0]
    lo, hi = wam.lower + 1e-3, wam.upper - 1e-3
    est = Oracle(wam, FAST).static_solver().solve(x_t, lo, hi, starts=8, guesses=(sc.q0,))
    cert = radial_certificate(wam, x_t, lo, hi, 0.01, goal=est.distance)
    assert cert.proved and 0.01 <= cert.lower_bound <= est.distance
    # a reachable target cannot be proved out of reach
    assert not radial_certificate(wam, wam.forward_kinematics(sc.q0), lo, hi, 0.01).proved
