"""The pose oracle (issue 20, item 4): the casadi orientation error against Pinocchio's
log3, the pose FK, the verdicts on a reachable pose, an orientation out of reach, a
position met with the orientation off, the cache keys, bad input."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.feasibility.cache import scenario_key
from selfmotion.feasibility.casadi_orientation import (
    chordal_error,
    chordal_threshold,
    orientation_length,
    rotation_angle,
)
from selfmotion.feasibility.oracle import Oracle
from selfmotion.feasibility.oracle_settings import OracleSettings
from selfmotion.feasibility.pose_bound import orientation_reach_bound
from selfmotion.feasibility.trajectory_check import check_trajectory
from selfmotion.robot.model import RobotModel
from selfmotion.robot.urdf import panda
from selfmotion.robot.wam import wam7
from selfmotion.scenarios.generate import GeneratorSettings, generate_scenario
from selfmotion.scenarios.orientation import ConstantOrientation, PoseTrajectory
from selfmotion.scenarios.paper import Scenario
from selfmotion.scenarios.pose_families import HeldPoint
from selfmotion.tasks.pose import PoseTask
from selfmotion.tasks.so3 import exp3, matrix_to_quaternion

ca = pytest.importorskip("casadi")

FAST = OracleSettings(knots=20, starts=8)


def _random_rotation(rng: np.random.Generator, angle: float | None = None) -> np.ndarray:
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    theta = rng.uniform(0.0, math.pi) if angle is None else angle
    return exp3(theta * axis) @ exp3(rng.normal(size=3))


def test_casadi_angle_is_pinocchios_log3_norm_at_every_angle() -> None:
    r, rd = ca.SX.sym("r", 3, 3), ca.SX.sym("rd", 3, 3)
    angle = ca.Function("angle", [r, rd], [rotation_angle(r, rd)])
    psi = ca.Function("psi", [r, rd], [chordal_error(r, rd)])
    rng = np.random.default_rng(3)
    # Near pi the angle of a matrix is ill-conditioned (d theta = -d cos(theta) / sin
    # theta): entries rounded to 1e-16 leave ~1e-16 / sin(theta) of it undetermined for
    # either implementation, so the closest tested is pi - 1e-5 (1e-11 undetermined).
    angles = [None] * 40 + [1e-9, 1e-7, 1e-5, 1e-3, 0.5, math.pi - 1e-3, math.pi - 1e-5]
    for a in angles:
        rot_d = _random_rotation(rng)
        turn = _random_rotation(rng) if a is None else exp3(a * np.array([0.6, 0.0, 0.8]))
        rot = turn @ rot_d
        ref = float(np.linalg.norm(pin.log3(rot_d @ rot.T)))  # Pinocchio, success's angle
        got = float(angle(rot, rot_d))
        assert abs(got - ref) <= 1e-9, (a, got, ref)
        # psi = 4 sin^2(theta / 2): the smooth form in the NLP, its threshold exact
        assert float(psi(rot, rot_d)) == pytest.approx(4.0 * math.sin(ref / 2) ** 2, abs=1e-13)
    for tol in (0.1, 1.0, 10.0, 180.0):
        assert chordal_threshold(tol) == pytest.approx(4 * math.sin(math.radians(tol) / 2) ** 2)
    assert orientation_length(0.01, 1.0) == pytest.approx(0.01 / math.radians(1.0))


@pytest.mark.parametrize("make", [wam7, panda], ids=["wam", "panda"])
def test_casadi_pose_matches_pinocchio(make: type[RobotModel]) -> None:
    from selfmotion.feasibility.casadi_fk import pose_expression

    robot = make()
    qs = ca.SX.sym("q", robot.n)
    fn = ca.Function("pose", [qs], list(pose_expression(robot, qs)))
    rng = np.random.default_rng(5)
    for _ in range(10):
        q = rng.uniform(robot.lower, robot.upper)
        x, rot = (np.asarray(v, dtype=float) for v in fn(q))
        kin = robot.kinematics(q)
        np.testing.assert_allclose(x.reshape(3), kin.x, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(rot, kin.rotation, rtol=0.0, atol=1e-12)


def _held(
    wam: RobotModel,
    q0: np.ndarray,
    q_t: np.ndarray,
    turn: np.ndarray,
    t_final: float,
) -> Scenario:
    """Hold the pose of q_t, its orientation turned by the rotation vector ``turn`` (world)."""
    kin = wam.kinematics(q_t)
    quat = matrix_to_quaternion(exp3(turn) @ kin.rotation)
    return Scenario(
        name="pose-test",
        robot=wam,
        trajectory=PoseTrajectory(
            HeldPoint(tuple(float(v) for v in kin.x)),  # type: ignore[arg-type]
            ConstantOrientation(tuple(float(v) for v in quat)),  # type: ignore[arg-type]
        ),
        q0=q0,
        qd0=np.zeros(wam.n),
        t_final=t_final,
        task=PoseTask("pose"),
    ).validated()


def test_a_reachable_pose_is_feasible(wam: RobotModel) -> None:
    q0 = 0.5 * (wam.lower + wam.upper) + 0.3
    res = Oracle(wam, FAST).check(_held(wam, q0, q0 + 0.2, np.zeros(3), 1.0))
    assert res.status == "feasible", res.note
    assert res.final_error < 0.01 and res.final_orientation_error < 1.0
    assert "final_orientation_error" in res.row()


def test_a_flipped_orientation_out_of_reach_is_proved_not_feasible(wam: RobotModel) -> None:
    # The position is the start's own; the orientation is turned by 179 deg, but in
    # 0.2 s at 2 rad/s the seven joints turn the hand by at most 7 x 0.4 = 2.8 rad.
    q0 = 0.5 * (wam.lower + wam.upper) + 0.3
    sc = _held(wam, q0, q0, np.radians(179.0) * np.array([1.0, 0.0, 0.0]), 0.2)
    slow = OracleSettings(knots=20, starts=8, velocity_limits=(2.0,) * wam.n)
    res = Oracle(wam, slow).check(sc)
    assert res.status == "infeasible" and res.proved, res.note
    assert res.extra["orientation_bound"] >= 179.0 - math.degrees(2.8) - 1e-9
    assert "orientation out of reach" in res.note
    # without a velocity limit the hand can turn that far in 0.2 s: the same target is met
    assert Oracle(wam, FAST).check(sc).status == "feasible"


def test_without_a_proof_an_orientation_not_reached_is_unknown(
    wam: RobotModel, monkeypatch: pytest.MonkeyPatch
) -> None:
    from selfmotion.feasibility import pose_bound

    monkeypatch.setattr(pose_bound, "orientation_reach_bound", lambda *a, **k: -math.inf)
    q0 = 0.5 * (wam.lower + wam.upper) + 0.3
    sc = _held(wam, q0, q0, np.radians(179.0) * np.array([1.0, 0.0, 0.0]), 0.2)
    res = Oracle(wam, OracleSettings(knots=20, starts=8, velocity_limits=(2.0,) * wam.n)).check(sc)
    assert res.status == "unknown" and not res.proved
    assert "no start reached the pose within tolerance" in res.note
    assert res.final_orientation_error > 1.0


def test_the_orientation_bound_is_a_lower_bound(wam: RobotModel) -> None:
    rng = np.random.default_rng(2)
    q0 = 0.5 * (wam.lower + wam.upper)
    rot_t = _random_rotation(rng)
    lo, hi = q0 - 0.1, q0 + 0.1
    bound = orientation_reach_bound(wam, q0, rot_t, lo, hi)
    for _ in range(200):
        kin = wam.kinematics(rng.uniform(lo, hi))
        assert np.degrees(np.linalg.norm(pin.log3(rot_t @ kin.rotation.T))) >= bound - 1e-9


def test_position_met_orientation_off_is_judged_on_the_angle(wam: RobotModel) -> None:
    # A smooth joint path to q_t ends at q_t's position exactly; the target orientation is
    # q_t's turned by 2 deg, so only the angle tolerance decides.
    q0 = 0.5 * (wam.lower + wam.upper)
    q_t = q0 + 0.15
    sc = _held(wam, q0, q_t, np.radians(2.0) * np.array([0.0, 0.6, 0.8]), 1.0)
    knots, h = 20, 1.0 / 20
    # piecewise-constant accelerations of a bang-bang move q0 -> q_t, at rest at both ends
    u = np.where(np.arange(knots) < knots // 2, 1.0, -1.0)[None, :] * (q_t - q0)[:, None] * 4.0
    v = np.full(wam.n, 2.0)
    a = np.full(wam.n, np.inf)
    chk = check_trajectory(sc, u, h, v, a, OracleSettings())
    assert chk.final_error < 1e-12
    assert chk.final_orientation_error == pytest.approx(2.0, abs=1e-9)
    assert not chk.ok
    assert check_trajectory(sc, u, h, v, a, OracleSettings(orientation_tolerance=2.5)).ok
    position = Scenario(name="p", robot=wam, trajectory=sc.trajectory.position, q0=q0,
                        qd0=np.zeros(wam.n), t_final=1.0).validated()  # fmt: skip
    assert check_trajectory(position, u, h, v, a, OracleSettings()).ok


def test_pose_and_position_verdicts_never_share_a_key(wam: RobotModel) -> None:
    g = GeneratorSettings(t_final=1.0)
    position = generate_scenario(wam, 0, 0, g)
    s = OracleSettings()
    key = scenario_key(position, 0, 0, g, s)
    # a position scenario ignores the angle tolerance: its key is what it was
    assert scenario_key(position, 0, 0, g, OracleSettings(orientation_tolerance=5.0)) == key
    assert "orientation_tolerance" not in s.as_dict()
    gp = GeneratorSettings(t_final=1.0, families=("pose_hold",))
    pose = generate_scenario(wam, 0, 0, gp)
    k1 = scenario_key(pose, 0, 0, gp, s)
    assert k1 != scenario_key(pose, 0, 0, gp, OracleSettings(orientation_tolerance=2.0))
    turned = Scenario(**{**pose.__dict__, "trajectory": PoseTrajectory(
        pose.trajectory.position, ConstantOrientation((1.0, 0.0, 0.0, 0.0)))})  # fmt: skip
    assert scenario_key(turned, 0, 0, gp, s) != k1
    as_position = Scenario(**{**pose.__dict__, "task": PoseTask()})
    assert scenario_key(as_position, 0, 0, gp, s) != k1


@pytest.mark.parametrize("bad", [0.0, -1.0, 181.0, float("nan"), True])
def test_a_bad_orientation_tolerance_is_one_line(bad: float) -> None:
    with pytest.raises(SelfmotionError, match="orientation_tolerance must be in"):
        OracleSettings(orientation_tolerance=bad)
    with pytest.raises(SelfmotionError, match="orientation tolerance"):
        chordal_threshold(-1.0)
