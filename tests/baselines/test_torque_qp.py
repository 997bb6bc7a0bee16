"""torque_qp (methods/torque_qp.py): safe_qp with the torque law's effort rows.

* without a TorqueMap (kinematic mode) every step is safe_qp's, bit for bit;
* a step whose safe_qp command would exceed an effort limit gets one inside
  it (the torque computed by the law itself, from the map), stage "exact";
* the held command stays inside velocity_fraction of the velocity limit;
* an effort box no command can meet gives the slack stage, status OK, a
  message naming it, and the least excess the box allows;
* NaN input gives NON_FINITE with the input's name; the WAM's rows are its
  motor currents;
* closed loop: a Panda scenario on which safe_qp exceeds the effort limit
  (panda seed 0, scenario 62) succeeds under --limits all.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from selfmotion.bench.robots import load_robot
from selfmotion.bench.scenarios import benchmark_scenario
from selfmotion.bench.single_run import run_single
from selfmotion.control.torque_map import torque_map
from selfmotion.core.errors import SelfmotionError
from selfmotion.methods import registry
from selfmotion.methods.base import ResolverInput, StepStatus
from selfmotion.methods.joint_bounds import BoundSettings
from selfmotion.methods.safe_qp import SafeQpResolver, SafeQpSettings
from selfmotion.methods.torque_qp import TorqueQpResolver, TorqueQpSettings, torque_rows
from selfmotion.robot.limits import arm_limits, velocity_limits
from selfmotion.robot.model import RobotModel
from selfmotion.scenarios.generate import GeneratorSettings
from selfmotion.subtasks.base import SubtaskValues

DT = 1e-3
K = 40.0


@pytest.fixture(scope="module")
def panda() -> RobotModel:
    return load_robot("panda", None, None)


def _input(robot: RobotModel, q: np.ndarray, qd: np.ndarray, v: np.ndarray) -> ResolverInput:
    kin = robot.kinematics(q)
    n = robot.n
    sub = SubtaskValues(beta=np.ones(1), gradient=np.zeros((1, n)))
    return ResolverInput(
        t=0.0, q=q, qd=qd, kin=kin, x_d=kin.x, xd_d=v, e=np.zeros(3), subtasks=sub, dt=DT
    )


def _with_map(robot: RobotModel, inp: ResolverInput, memory: np.ndarray) -> ResolverInput:
    tmap = torque_map(
        robot, inp.q, inp.qd, inp.kin.jacobian, inp.e, np.full(robot.n, K), memory, DT,
        True, True,
    )  # fmt: skip
    return replace(inp, torque=tmap)


def _resolvers(
    robot: RobotModel, rate_limit: bool = True
) -> tuple[SafeQpResolver, TorqueQpResolver]:
    qp = SafeQpSettings(bounds=BoundSettings(rate_limit=rate_limit))
    vmax = velocity_limits(robot.model.velocityLimit)
    safe = SafeQpResolver(robot.lower, robot.upper, vmax, qp)
    limits = arm_limits(robot)
    return safe, TorqueQpResolver(robot.lower, robot.upper, vmax, limits, TorqueQpSettings(qp=qp))


def test_without_a_torque_map_it_is_safe_qp_bit_for_bit(panda: RobotModel) -> None:
    rng = np.random.default_rng(1)
    safe, tq = _resolvers(panda)
    q = 0.5 * (panda.lower + panda.upper)
    qd = np.zeros(panda.n)
    for _ in range(20):
        inp = _input(panda, q, qd, rng.uniform(-0.5, 0.5, 3))
        a, b = safe.resolve(inp), tq.resolve(inp)
        assert b.status is a.status and np.array_equal(a.qd_ref, b.qd_ref)
        qd = a.qd_ref
        q = q + DT * qd


def test_a_command_that_would_exceed_the_effort_limit_is_kept_inside_it(panda: RobotModel) -> None:
    """First step from rest, no rate window: safe_qp asks for ~2 rad/s, K qd_ref alone
    is ~80 N m against the wrist's 12 N m; torque_qp's command keeps every joint inside."""
    safe, tq = _resolvers(panda, rate_limit=False)
    q = 0.5 * (panda.lower + panda.upper)
    inp = _with_map(panda, _input(panda, q, np.zeros(panda.n), np.array([0.0, 2.0, 1.5])),
                    np.zeros(panda.n + 1))  # fmt: skip
    assert inp.torque is not None
    effort = arm_limits(panda).effort
    tau_safe = inp.torque.a @ safe.resolve(inp).qd_ref + inp.torque.b
    assert np.max(np.abs(tau_safe) / effort) > 1.5  # the case is a real test
    res = tq.resolve(inp)
    assert res.status is StepStatus.OK and tq.last_stage == "exact" and res.message == ""
    tau = inp.torque.a @ res.qd_ref + inp.torque.b
    assert np.all(np.abs(tau) <= 0.99 * effort + 1e-6)
    # and it still tracks: the task velocity it gives points the same way
    jv = inp.kin.jacobian @ res.qd_ref
    assert float(jv @ inp.xd_d) > 0.0


def test_the_held_command_stays_inside_the_velocity_fraction(panda: RobotModel) -> None:
    """With a previous reference at the speed limit, the midpoint hold's 1.5 x - 0.5 p
    is kept within 0.99 of it (the box alone bounds only x)."""
    _, tq = _resolvers(panda)
    vmax = velocity_limits(panda.model.velocityLimit)
    q = 0.5 * (panda.lower + panda.upper)
    prev = 0.98 * vmax * np.array([1, -1, 1, -1, 1, -1, 1])
    memory = np.concatenate([prev, [1.0]])
    tq._prev = prev  # the rate window around the previous command
    inp = _with_map(panda, _input(panda, q, prev, np.array([0.5, -0.5, 0.5])), memory)
    res = tq.resolve(inp)
    assert res.status is StepStatus.OK
    assert inp.torque is not None and inp.torque.hold_offset is not None
    cmd = inp.torque.hold_gain * res.qd_ref + inp.torque.hold_offset
    assert np.all(np.abs(cmd) <= 0.99 * vmax + 1e-12)


def _gravity_case(panda: RobotModel, q: np.ndarray, factor: float) -> tuple[TorqueQpResolver, int]:
    """torque_qp with the effort limit of the joint of largest |G(q)| at factor |G_j|."""
    _, tq = _resolvers(panda)
    grav = panda.gravity(q)
    joint = int(np.argmax(np.abs(grav)))
    effort = arm_limits(panda).effort.copy()
    effort[joint] = factor * abs(grav[joint])
    tq.use_limits(replace(arm_limits(panda), effort=effort))
    return tq, joint


def test_a_rate_window_that_cannot_meet_the_effort_box_gives_way(panda: RobotModel) -> None:
    """At rest, an effort limit at half the gravity torque: the rate window (0.01 rad/s,
    0.4 N m of K x) cannot hold it, the position box can: stage free_rate, inside."""
    q = 0.5 * (panda.lower + panda.upper)
    tq, _ = _gravity_case(panda, q, 0.5)
    inp = _with_map(panda, _input(panda, q, np.zeros(panda.n), np.zeros(3)), np.zeros(panda.n + 1))
    res = tq.resolve(inp)
    assert res.status is StepStatus.OK and tq.last_stage == "free_rate"
    assert inp.torque is not None
    tau = inp.torque.a @ res.qd_ref + inp.torque.b
    assert np.all(np.abs(tau) <= 0.99 * tq.limits.effort + 1e-6)


def test_an_effort_box_no_command_meets_gives_the_slack_stage(panda: RobotModel) -> None:
    """A joint parked at its margin on the side the gravity torque would have to move it
    to (its box is [-v, 0] or [0, v]) with an effort limit at half that torque: no
    command meets it. The step still has a command (status OK, stage slack, named in
    the message) with the least excess the box allows, |tau_j| = |b_j| at x_j = 0."""
    margin = BoundSettings().margin
    q = 0.5 * (panda.lower + panda.upper)
    joint = int(np.argmax(np.abs(panda.gravity(q))))
    q[joint] = panda.upper[joint] - margin  # x_j <= 0 here
    if panda.gravity(q)[joint] > 0.0:  # tau_j = K x_j + G_j needs x_j > 0 only if G_j < 0
        q[joint] = panda.lower[joint] + margin
    tq, j = _gravity_case(panda, q, 0.5)
    assert j == joint or abs(panda.gravity(q)[joint]) > 0.5 * abs(panda.gravity(q)[j])
    inp = _with_map(panda, _input(panda, q, np.zeros(panda.n), np.zeros(3)), np.zeros(panda.n + 1))
    res = tq.resolve(inp)
    assert res.status is StepStatus.OK
    assert tq.last_stage == "slack" and "slack" in res.message
    assert tq.stage_counts["slack"] == 1
    lb, ub = tq.bounds.position_box(q, DT)
    assert np.all(res.qd_ref >= lb) and np.all(res.qd_ref <= ub)
    assert inp.torque is not None
    tau = inp.torque.a @ res.qd_ref + inp.torque.b
    assert abs(tau[j]) <= abs(inp.torque.b[j]) * (1.0 + 1e-6)
    others = np.arange(panda.n) != j
    assert np.all(np.abs(tau[others]) <= 0.99 * tq.limits.effort[others] + 1e-6)


def test_nan_input_gives_a_status_naming_it(panda: RobotModel) -> None:
    _, tq = _resolvers(panda)
    q = 0.5 * (panda.lower + panda.upper)
    inp = _with_map(panda, _input(panda, q, np.zeros(panda.n), np.zeros(3)), np.zeros(panda.n + 1))
    qd = np.zeros(panda.n)
    qd[2] = np.nan
    res = tq.resolve(replace(inp, qd=qd))
    assert res.status is StepStatus.NON_FINITE and "qd" in res.message
    assert np.array_equal(res.qd_ref, np.zeros(panda.n))


def test_bad_settings_are_one_line_errors() -> None:
    with pytest.raises(SelfmotionError, match="effort_fraction"):
        TorqueQpSettings(effort_fraction=1.5)
    with pytest.raises(SelfmotionError, match="velocity_fraction"):
        TorqueQpSettings(velocity_fraction=float("nan"))


def test_the_wam_rows_are_its_motor_currents() -> None:
    """|rows tau| <= 1 exactly when every joint torque and motor current is within
    the fraction of its limit (random torques around the limits)."""
    wam = load_robot("wam", None, None)
    lim = arm_limits(wam)
    assert lim.current_map is not None and lim.current is not None
    rows = torque_rows(lim, 0.99)
    rng = np.random.default_rng(2)
    agree = 0
    for _ in range(500):
        tau = rng.uniform(-1.2, 1.2, wam.n) * np.minimum(lim.effort, 60.0)
        inside = bool(np.all(np.abs(rows @ tau) <= 1.0))
        direct = bool(
            np.all(np.abs(tau) <= 0.99 * lim.effort)
            and np.all(np.abs(lim.current_map @ tau) <= 0.99 * lim.current)
        )
        assert inside == direct
        agree += inside
    assert 0 < agree < 500  # both outcomes occurred


@pytest.mark.slow
def test_registered_and_keeps_the_limits_in_a_closed_loop_run(panda: RobotModel) -> None:
    assert "torque_qp" in registry.names()
    scenario = benchmark_scenario(panda, 0, 62, GeneratorSettings(t_final=4.0))
    row = run_single(scenario, "torque_qp", "dynamic", 0.01, "python").row()
    assert row["torque_ratio"] <= 1.0 and row["velocity_ratio"] <= 1.0
    assert row["success"] and row["limit_fault"] == ""
