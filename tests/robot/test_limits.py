"""The arm's limits in one place (issue 21): read from a URDF, and the WAM's transcription."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.robot import wam
from selfmotion.robot.limit_load import torque_load, velocity_load
from selfmotion.robot.limits import arm_limits, check_criterion, parse_limit_values
from selfmotion.robot.urdf import load_urdf, packaged_urdf
from tests.bench.arm_urdf import URDF


def _file_limits(text: str, joints: list[str]) -> dict[str, np.ndarray]:
    """The <limit> attributes of ``joints``, read with ElementTree (not Pinocchio)."""
    by_name = {j.get("name"): j for j in ET.fromstring(text).iter("joint")}
    out: dict[str, list[float]] = {k: [] for k in ("lower", "upper", "velocity", "effort")}
    for name in joints:
        lim = by_name[name].find("limit")
        assert lim is not None
        for k in out:
            out[k].append(float(lim.get(k, "nan")))
    return {k: np.array(v) for k, v in out.items()}


def test_the_limits_of_a_urdf_are_the_file_values(tmp_path: Path) -> None:
    path = tmp_path / "arm.urdf"
    path.write_text(URDF)
    limits = arm_limits(load_urdf(path, "tool"))
    want = _file_limits(URDF, ["j1", "j2", "j3", "j4"])  # the finger is locked
    for k in ("lower", "upper", "velocity", "effort"):
        np.testing.assert_array_equal(getattr(limits, k), want[k], err_msg=k)
    assert np.all(np.isinf(limits.acceleration)) and limits.current is None
    assert "robot description" in limits.sources["effort"]


def test_a_urdf_with_zero_velocity_or_effort_has_no_such_limit(tmp_path: Path) -> None:
    # the URDF format requires both attributes on a revolute joint; 0 is the usual
    # placeholder for "not known", and no arm can move with a 0 limit
    text = URDF.replace(' effort="30" velocity="2"', ' effort="0" velocity="0"')
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    limits = arm_limits(load_urdf(path, "tool"))
    assert np.isinf(limits.velocity[2]) and np.isinf(limits.effort[2])
    assert limits.velocity[0] == 1.5 and limits.effort[3] == 10.0


def test_the_panda_limits_are_its_urdf_values() -> None:
    from selfmotion.robot.urdf import panda

    try:
        path = packaged_urdf("panda")[0]
    except SelfmotionError:
        pytest.skip("example-robot-data is not installed")
    want = _file_limits(Path(path).read_text(), [f"panda_joint{i}" for i in range(1, 8)])
    limits = arm_limits(panda())
    for k in ("lower", "upper", "velocity", "effort"):
        np.testing.assert_array_equal(getattr(limits, k), want[k], err_msg=k)


def test_the_wam_transcription() -> None:
    limits = arm_limits(wam.wam7())
    # The parameter sheet's worked examples: 3.91 A on M1 is 75.0 N m at J1, on M4
    # 32.2 N m at J4 (Kt 0.457 N m/A, ratios 42 and 18).
    assert limits.effort[0] == pytest.approx(0.457 * 3.91 * 42.0)
    assert limits.effort[3] == pytest.approx(0.457 * 3.91 * 18.0)
    assert limits.effort[6] == pytest.approx(0.067 * 3.91 * 14.93)
    assert round(float(limits.effort[0]), 1) == 75.0 and round(float(limits.effort[3]), 1) == 32.2
    # The current map is the one joint_to_motor_current applies.
    rng = np.random.default_rng(3)
    tau = rng.normal(size=7) * 10.0
    assert limits.current_map is not None
    np.testing.assert_allclose(limits.current_map @ tau, wam.joint_to_motor_current(tau))
    # Each joint's effort alone drives its most loaded motor exactly to the fault.
    for j in range(7):
        e = np.zeros(7)
        e[j] = limits.effort[j]
        assert np.abs(wam.joint_to_motor_current(e)).max() == pytest.approx(wam.FAULT_CURRENT_A)
    # The sheet's continuous joint torques are |j2mp^T| @ the continuous motor torques.
    motor = np.array([1.49] * 4 + [0.356] * 2 + [0.091])
    np.testing.assert_allclose(
        np.abs(np.array(wam.J2MP)).T @ motor, wam.CONTINUOUS_JOINT_TORQUE, rtol=1e-3
    )
    assert np.all(limits.velocity == 2.0) and np.all(np.isinf(limits.acceleration))
    np.testing.assert_array_equal(limits.lower, wam.LOWER)


def test_a_differential_pair_faults_on_current_not_on_either_joint_alone() -> None:
    limits = arm_limits(wam.wam7()).with_overrides(current_filter=0.0)  # instantaneous
    # J2 and J3 each at 60 % of their single-joint limit: the joint checks pass,
    # but one of the pair's motors carries 1.2 times the fault current.
    tau = np.zeros((2, 7))
    tau[1, 1] = 0.6 * limits.effort[1]
    tau[1, 2] = 0.6 * limits.effort[2]
    load = torque_load(limits, np.array([0.0, 0.001]), tau)
    assert load.ratio == pytest.approx(1.2) and load.time == 0.001
    assert load.joint in (2, 3)  # motor 2 or 3, the pair's motors


def test_the_fault_rule_filters_the_current_as_the_mujoco_safety_system() -> None:
    limits = arm_limits(wam.wam7())
    assert limits.current_filter == 0.05
    dt, steps = 0.001, 200
    t = np.arange(steps) * dt
    tau = np.zeros((steps, 7))
    tau[:, 0] = 2.0 * limits.effort[0]  # twice the fault current on motor 1, held
    load = torque_load(limits, t, tau)
    # f_k = 2 (1 - (1 - a)^(k+1)) of the fault, a = dt / (0.05 + dt): above 1 first when
    # (1 - a)^(k+1) < 1/2
    a = dt / (0.05 + dt)
    k = int(np.ceil(np.log(0.5) / np.log(1.0 - a))) - 1
    assert load.time == pytest.approx(t[k]) and load.joint == 1
    assert load.ratio == pytest.approx(2.0 * (1.0 - (1.0 - a) ** steps))
    # a 10 ms pulse of the same current does not trip the filtered rule, but the literal one
    pulse = tau.copy()
    pulse[10:] = 0.0
    assert not torque_load(limits, t, pulse).exceeded
    literal = torque_load(limits.with_overrides(current_filter=0.0), t, pulse)
    assert literal.time == 0.0 and literal.ratio == pytest.approx(2.0)


def test_overrides_and_their_bad_input() -> None:
    limits = arm_limits(wam.wam7())
    mine = limits.with_overrides(velocity=[1.0], effort=[50.0] * 7)
    assert np.all(mine.velocity == 1.0) and np.all(mine.effort == 50.0)
    assert mine.current is None and "overridden" in mine.sources["effort"]
    for bad, msg in (([-1.0], "> 0"), ([float("nan")], "> 0"), ([1.0, 2.0], "1 value or 7")):
        with pytest.raises(SelfmotionError, match=msg):
            limits.with_overrides(velocity=bad)
    with pytest.raises(SelfmotionError, match="joint 3"):
        limits.with_overrides(effort=[1, 1, 0, 1, 1, 1, 1])
    assert parse_limit_values("87,12,inf", "--effort-limit") == (87.0, 12.0, float("inf"))
    for text in ("nan", "-2", "a,b"):
        with pytest.raises(SelfmotionError, match="--effort-limit"):
            parse_limit_values(text, "--effort-limit")
    with pytest.raises(SelfmotionError, match="--fault-filter"):
        limits.with_overrides(current_filter=-1.0)
    with pytest.raises(SelfmotionError, match="unknown --limits 'torque'"):
        check_criterion("torque")


def test_a_speed_load_is_the_worst_joint_and_first_excess() -> None:
    limits = arm_limits(wam.wam7())
    t = np.arange(4) * 0.001
    qd = np.zeros((4, 7))
    qd[1, 4] = 1.0  # 0.5 of 2 rad/s
    qd[2, 5] = -2.5  # 1.25: over
    qd[3, 5] = np.nan  # an unwritten row is skipped
    load = velocity_load(limits, t, qd)
    assert load.ratio == pytest.approx(1.25) and load.joint == 6 and load.time == 0.002
    calm = velocity_load(limits, t[:2], qd[:2])
    assert calm.ratio == pytest.approx(0.5) and not calm.exceeded
