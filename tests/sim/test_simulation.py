"""The closed loop: convergence in dt, the safety stop, the log, both modes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from selfmotion.control.build import build_controller
from selfmotion.core.errors import SelfmotionError
from selfmotion.methods.options import ControllerOptions
from selfmotion.scenarios import paper_scenario
from selfmotion.sim import KinematicPlant, RigidBodyPlant, RunLog, SafetyMonitor, simulate
from selfmotion.sim.run import run_scenario


@pytest.fixture(scope="module")
def paper_runs() -> dict[tuple[str, float], object]:
    """The paper's run of both controllers at dt = 1 ms and 0.5 ms (dynamic mode)."""
    runs = {}
    for kind in ("conventional", "proposed"):
        for dt in (1e-3, 5e-4):
            runs[(kind, dt)] = run_scenario(paper_scenario(dt), kind, "dynamic")
    return runs


@pytest.mark.parametrize("kind", ["conventional", "proposed"])
def test_halving_dt_changes_the_joint_trajectory_by_less_than_1e_3_rad(
    paper_runs: dict, kind: str
) -> None:
    coarse, fine = paper_runs[(kind, 1e-3)], paper_runs[(kind, 5e-4)]
    # Compare on the samples both runs have (up to the earlier stop).
    rows = min(coarse.log.t.size - 1, (fine.log.t.size - 1) // 2)
    diff = np.abs(coarse.log.q[:rows] - fine.log.q[: 2 * rows : 2])
    assert rows > 400
    assert diff.max() < 1e-3
    assert coarse.status == fine.status


def test_the_conventional_controller_drives_q1_to_its_lower_limit(paper_runs: dict) -> None:
    """Section 5.1: the conventional APF controller stops when q1 reaches -2.6 rad."""
    run = paper_runs[("conventional", 1e-3)]
    assert run.status == "stopped"
    assert run.stop.reason == "joint_limit" and run.stop.joint == 1
    assert run.log.q[-1, 0] <= -2.6
    assert 0.3 < run.stop.time < 1.0


def test_filtered_error_decays_under_the_torque_law(paper_runs: dict) -> None:
    """Theorem 1: with an exact model, V1 = (e.e + r.M r)/2 (42) decreases."""
    sc = paper_scenario()
    log = paper_runs[("proposed", 1e-3)].log
    v1 = []
    for k in range(0, 400, 20):
        r = log.qd_ref[k] - log.qd[k]
        mass = sc.robot.mass_matrix(log.q[k])
        v1.append(0.5 * (log.e[k] @ log.e[k] + r @ mass @ r))
    assert np.all(np.diff(v1) < 0.0)


def test_kinematic_mode_follows_the_reference_and_has_small_e_n() -> None:
    """qd = q_r makes e_N = N r vanish up to the discretisation (design.md)."""
    sc = paper_scenario().with_(t_final=0.3)
    run = run_scenario(sc, "proposed", "kinematic")
    np.testing.assert_allclose(run.log.qd[1:], run.log.qd_ref[:-1], atol=1e-14)
    # qd(0) = 0 is off the reference, and W settles from I in the first steps;
    # after that e_N is O(dt), far below the fuzzy breakpoints (z1 >= 0.1 rad/s).
    assert np.abs(run.log.e_n[0]).max() > 0.1
    assert np.abs(run.log.e_n[5:]).max() < 2e-3
    assert np.all(np.isnan(run.log.tau))


def test_safety_monitor_interpolates_the_crossing_time() -> None:
    mon = SafetyMonitor(np.array([-1.0, -1.0]), np.array([1.0, 1.0]))
    ev = mon.check(0.0, np.array([0.9, 0.0]), 0.1, np.array([1.3, 0.0]), None)
    assert ev is not None and ev.reason == "joint_limit" and ev.joint == 1
    assert ev.time == pytest.approx(0.025)
    assert mon.check(0.0, np.zeros(2), 0.1, np.full(2, 0.5), None) is None


def test_safety_monitor_torque_limit_and_non_finite() -> None:
    mon = SafetyMonitor(-np.ones(2), np.ones(2), torque_limit=np.array([10.0, 1.0]))
    ev = mon.check(0.2, np.zeros(2), 0.3, np.zeros(2), np.array([5.0, -2.0]))
    assert ev is not None and ev.reason == "torque_limit" and ev.joint == 2 and ev.time == 0.2
    ev = mon.check(0.2, np.zeros(2), 0.3, np.array([np.nan, 0.0]), None)
    assert ev is not None and ev.reason == "non_finite"


def test_a_stopped_run_keeps_its_log_up_to_the_stop(tmp_path: Path) -> None:
    sc = paper_scenario()
    run = run_scenario(sc, "conventional", "kinematic")
    assert run.status == "stopped"
    log = run.log
    assert log.t[-1] == pytest.approx(log.t[-2] + sc.dt)
    assert np.all(np.isfinite(log.q))
    assert log.meta["stop"]["reason"] == "joint_limit"
    path = log.save(tmp_path / "run.npz")
    back = RunLog.load(path)
    np.testing.assert_array_equal(back.q, log.q)
    np.testing.assert_array_equal(back.w, log.w)
    assert back.meta == log.meta
    assert back.cost() == log.cost()


def test_cost_33_is_the_integral_of_the_weighted_velocity_norm() -> None:
    sc = paper_scenario().with_(t_final=0.2)
    log = run_scenario(sc, "proposed", "dynamic").log
    expected = sum(log.qd[k] @ np.diag(log.w[k]) @ log.qd[k] * sc.dt for k in range(log.t.size))
    assert log.cost() == pytest.approx(expected, rel=1e-12)


def test_loading_a_missing_log_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(SelfmotionError, match="cannot read run log"):
        RunLog.load(tmp_path / "missing.npz")


def test_a_singular_start_stops_with_a_status() -> None:
    sc = paper_scenario().with_(q0=np.zeros(7), t_final=0.1)
    run = run_scenario(sc, "proposed", "dynamic")
    assert run.status == "stopped" and run.stop.reason == "singular"
    assert run.log.t.size == 1


def test_plants_share_the_controller_interface() -> None:
    sc = paper_scenario().with_(t_final=0.05)
    for plant in (RigidBodyPlant(sc.robot), KinematicPlant(7)):
        c = build_controller(sc, "proposed", ControllerOptions())
        res = simulate(c, plant, sc.trajectory, sc.q0, sc.qd0, sc.t_final, sc.dt)
        assert res.status == "completed"
        assert res.log.t.size == 51


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"q0": np.array([np.nan, 0, 0, 0, 0, 0, 0])}, "NaN"),
        ({"q0": np.array([-3.0, 0, 0, 0, 0, 0, 0])}, "outside the joint limits"),
        ({"dt": 0.0}, "dt must be"),
        ({"qd0": np.zeros(3)}, "qd0 must have 7"),
    ],
)
def test_invalid_scenarios_are_rejected(change: dict, message: str) -> None:
    with pytest.raises(SelfmotionError, match=message):
        paper_scenario().with_(**change)
