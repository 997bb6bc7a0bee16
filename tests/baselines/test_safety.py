"""The safe joint-velocity box, the safety layer, SNS and safe_qp."""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.control.build import build_controller, paper_subtasks
from selfmotion.core.errors import SelfmotionError
from selfmotion.methods.base import Resolution, ResolverInput, StepStatus
from selfmotion.methods.joint_bounds import (
    BoundSettings,
    JointBounds,
    braking_bound,
    margin_from_log,
    tracking_drift,
)
from selfmotion.methods.safe_qp import SafeQpResolver
from selfmotion.methods.safety_layer import SafeResolver, SafetyLayerSettings
from selfmotion.methods.sns import SnsResolver, SnsSettings, sns
from selfmotion.methods.wln import WlnResolver
from selfmotion.robot.limits import velocity_limits
from selfmotion.robot.model import RobotModel
from selfmotion.scenarios import paper_scenario
from selfmotion.sim.loop import simulate_scenario
from selfmotion.sim.plant import KinematicPlant, RigidBodyPlant
from selfmotion.sim.safety import SafetyMonitor
from selfmotion.subtasks.base import evaluate_subtasks

DT = 1e-3
MARGIN = 5e-3
ACCEL = 10.0
NEW_METHODS = ["safe_qp", "sns", "safe_wln", "safe_proposed"]
TOL = 1e-9


class RandomInner:
    """An inner method that asks for large random joint velocities."""

    name = "random"

    def __init__(self, rng: np.random.Generator, scale: float = 3.0) -> None:
        self.rng = rng
        self.scale = scale

    def reset(self) -> None:
        pass

    def resolve(self, inp: ResolverInput) -> Resolution:
        n = inp.q.size
        return Resolution(self.scale * self.rng.normal(size=n), np.ones(n), np.zeros(n))


def _input(robot: RobotModel, q, rng, qd=None, task=0.02, speed=0.1) -> ResolverInput:
    kin = robot.kinematics(q)
    sub = evaluate_subtasks(paper_subtasks(paper_scenario()), q, kin)
    x_d = kin.x + task * rng.normal(size=3)
    xd_d = speed * rng.normal(size=3)
    return ResolverInput(
        t=0.0,
        q=q,
        qd=np.zeros(robot.n) if qd is None else qd,
        kin=kin,
        x_d=x_d,
        xd_d=xd_d,
        e=x_d - kin.x,
        subtasks=sub,
        dt=DT,
    )


def _edge_states(robot: RobotModel, rng: np.random.Generator, count: int) -> list[np.ndarray]:
    """Random configurations with joints inside, at and past the margin (and past the limit)."""
    lo, hi = robot.lower, robot.upper
    offsets = [0.0, 1e-6, -1e-6, 0.5 * MARGIN, MARGIN, 1.5 * MARGIN, -2e-5, -0.05]
    states = []
    for k in range(count):
        q = lo + (hi - lo) * rng.uniform(0.1, 0.9, size=robot.n)
        for i in rng.choice(robot.n, size=1 + k % 3, replace=False):
            # offset past the margin: > 0 beyond (limit - margin), < 0 inside it
            off = offsets[rng.integers(len(offsets))]
            q[i] = hi[i] - MARGIN + off if rng.random() < 0.5 else lo[i] + MARGIN - off
        states.append(q)
    return states


def _assert_safe(q, qd, robot: RobotModel, vmax) -> None:
    """The command neither crosses (limit - margin) within a step nor breaks the braking
    bound; past the margin it moves back at the braking speed; |qd| <= vmax."""
    d_up = robot.upper - MARGIN - q
    d_lo = q - robot.lower - MARGIN
    assert np.all(np.abs(qd) <= vmax + TOL)
    for d, v in ((d_up, qd), (d_lo, -qd)):
        inside = d >= 0.0
        assert np.all(v[inside] * DT <= d[inside] + TOL)
        assert np.all(v[inside] <= np.sqrt(2 * ACCEL * d[inside]) + TOL)
        past = ~inside
        assert np.all(v[past] <= -np.minimum(vmax[past], np.sqrt(2 * ACCEL * -d[past])) + TOL)


@pytest.fixture
def vmax(wam):
    return velocity_limits(wam.model.velocityLimit)


# ---------------------------------------------------------------- the box
def test_braking_bound_is_continuous_and_monotone():
    d = np.linspace(-0.01, 0.01, 2001)
    b = braking_bound(d, ACCEL, np.full(d.size, 2.0), DT)
    assert b[1000] == 0.0
    assert np.all(np.diff(b) >= 0.0)
    assert np.max(np.abs(np.diff(b))) < 0.02  # no jump at the margin


def test_box_rate_window_gives_way_to_the_position_bound(wam, vmax):
    bounds = JointBounds(wam.lower, wam.upper, vmax, BoundSettings(margin=MARGIN))
    q = 0.5 * (wam.lower + wam.upper)
    q[0] = wam.upper[0] - MARGIN - 1e-4  # ub_0 = sqrt(2 a 1e-4) = 0.045 rad/s
    prev = np.full(wam.n, 1.0)
    lb, ub = bounds.box(q, DT, prev)
    assert lb[0] == ub[0] == pytest.approx(np.sqrt(2 * ACCEL * 1e-4))
    np.testing.assert_allclose(lb[1:], prev[1:] - ACCEL * DT)
    np.testing.assert_allclose(ub[1:], prev[1:] + ACCEL * DT)


def test_bound_settings_are_checked(wam):
    with pytest.raises(SelfmotionError):
        BoundSettings(margin=-1.0)
    with pytest.raises(SelfmotionError):
        BoundSettings(accel_max=0.0)
    with pytest.raises(SelfmotionError, match="twice the margin"):
        JointBounds(wam.lower, wam.upper, settings=BoundSettings(margin=10.0))


# ---------------------------------------------------------------- the layer
@pytest.mark.parametrize("rate_limit", [False, True])
def test_layer_never_commands_an_unsafe_velocity(wam, rng, vmax, rate_limit):
    settings = BoundSettings(margin=MARGIN, accel_max=ACCEL, rate_limit=rate_limit)
    layer = SafeResolver(
        RandomInner(rng), wam.lower, wam.upper, SafetyLayerSettings(bounds=settings), vmax
    )
    for q in _edge_states(wam, rng, 60):
        layer.reset()
        qd = rng.normal(size=wam.n)  # the rate window starts at the measured velocity
        res = layer.resolve(_input(wam, q, rng, qd=qd))
        _assert_safe(q, res.qd_ref, wam, vmax)
        res = layer.resolve(_input(wam, q, rng, qd=qd))  # second step: window at own output
        _assert_safe(q, res.qd_ref, wam, vmax)


class FixedInner(RandomInner):
    """An inner method that always asks for the same qd."""

    def __init__(self, qd: np.ndarray) -> None:
        self.qd = qd

    def resolve(self, inp: ResolverInput) -> Resolution:
        n = inp.q.size
        return Resolution(self.qd.copy(), np.ones(n), np.zeros(n))


def test_layer_is_the_identity_inside_the_box(wam, rng):
    inner = WlnResolver(wam.lower, wam.upper)
    layer = SafeResolver(
        WlnResolver(wam.lower, wam.upper),
        wam.lower,
        wam.upper,
        SafetyLayerSettings(BoundSettings(rate_limit=False)),
    )
    q = 0.5 * (wam.lower + wam.upper) + 0.1
    inp = _input(wam, q, rng)
    np.testing.assert_array_equal(layer.resolve(inp).qd_ref, inner.resolve(inp).qd_ref)


def test_layer_keeps_the_task_when_it_clips_a_joint(wam, rng, vmax):
    """Joint 1 against its margin: the other joints take over its share of J qd."""
    q = np.array([0.2, 0.5, 0.1, 1.5, 0.2, 0.3, 0.1])
    q[0] = wam.upper[0] - MARGIN - 1e-5
    want = 0.05 * rng.normal(size=wam.n)
    want[0] = 0.3
    layer = SafeResolver(
        FixedInner(want),
        wam.lower,
        wam.upper,
        SafetyLayerSettings(BoundSettings(rate_limit=False)),
        vmax,
    )
    inp = _input(wam, q, rng)
    got = layer.resolve(inp).qd_ref
    assert got[0] <= 1e-5 / DT + TOL
    assert layer.last_active[0] and layer.last_active.sum() == 1
    jac = inp.kin.jacobian
    clipped = want.copy()
    clipped[0] = got[0]
    assert np.linalg.norm(jac @ (got - want)) < 0.01 * np.linalg.norm(jac @ (clipped - want))


def test_layer_rate_limits_its_command(wam, rng, vmax):
    layer = SafeResolver(RandomInner(rng), wam.lower, wam.upper, velocity_limit=vmax)
    q = 0.5 * (wam.lower + wam.upper)
    prev = layer.resolve(_input(wam, q, rng)).qd_ref
    assert np.all(np.abs(prev) <= ACCEL * DT + TOL)  # from rest
    for _ in range(5):
        cur = layer.resolve(_input(wam, q, rng)).qd_ref
        assert np.all(np.abs(cur - prev) <= ACCEL * DT + TOL)
        prev = cur


def test_layer_passes_a_failed_inner_answer_through(wam, rng):
    class Failing(RandomInner):
        def resolve(self, inp):
            n = inp.q.size
            return Resolution(np.zeros(n), np.ones(n), np.zeros(n), StepStatus.SINGULAR, "no")

    layer = SafeResolver(Failing(rng), wam.lower, wam.upper)
    assert layer.resolve(_input(wam, wam.lower + 0.5, rng)).status is StepStatus.SINGULAR


# ---------------------------------------------------------------- SNS
def test_sns_never_commands_an_unsafe_velocity(wam, rng, vmax):
    for null_gain in (0.0, -10.0):
        settings = SnsSettings(bounds=BoundSettings(margin=MARGIN), null_gain=null_gain)
        res = SnsResolver(wam.lower, wam.upper, vmax, settings)
        for q in _edge_states(wam, rng, 60):
            res.reset()
            inp = _input(wam, q, rng, qd=rng.normal(size=wam.n), task=0.3, speed=0.5)
            _assert_safe(q, res.resolve(inp).qd_ref, wam, vmax)
            _assert_safe(q, res.resolve(inp).qd_ref, wam, vmax)


def test_sns_is_the_pseudo_inverse_when_nothing_saturates(wam, rng):
    big = np.full(wam.n, 1e3)
    for _ in range(20):
        q = wam.lower + (wam.upper - wam.lower) * rng.uniform(0.2, 0.8, size=wam.n)
        jac = wam.kinematics(q).jacobian
        v = 0.1 * rng.normal(size=3)
        out = sns(jac, v, -big, big)
        assert out is not None and out.scale == 1.0 and out.iterations == 1
        assert not out.saturated.any()
        np.testing.assert_allclose(out.qd, np.linalg.pinv(jac) @ v, atol=1e-12)


def test_sns_task_scaling(wam, rng):
    scaled = 0
    for _ in range(200):
        q = wam.lower + (wam.upper - wam.lower) * rng.uniform(0.05, 0.95, size=wam.n)
        jac = wam.kinematics(q).jacobian
        v = rng.normal(size=3) * rng.choice([0.1, 1.0, 5.0])
        ub = rng.uniform(0.05, 2.0, size=wam.n)
        lb = -rng.uniform(0.05, 2.0, size=wam.n)
        qd0 = 0.3 * rng.normal(size=wam.n) if rng.random() < 0.3 else None
        out = sns(jac, v, lb, ub, qd0)
        assert out is not None
        assert 0.0 <= out.scale <= 1.0
        assert np.all(out.qd >= lb) and np.all(out.qd <= ub)
        if out.feasible:
            np.testing.assert_allclose(jac @ out.qd, out.scale * v, atol=1e-9)
            sat = out.saturated
            assert np.all(np.isclose(out.qd[sat], lb[sat]) | np.isclose(out.qd[sat], ub[sat]))
        scaled += out.scale < 1.0
    assert scaled > 20  # the draw exercises the scaling


def test_sns_reports_a_singular_jacobian(wam, rng):
    jac = np.zeros((3, wam.n))
    assert sns(jac, np.ones(3), -np.ones(wam.n), np.ones(wam.n)) is None


# ---------------------------------------------------------------- closed loop
@pytest.mark.parametrize("name", NEW_METHODS)
def test_new_methods_complete_the_paper_scenarios_first_half_second(name):
    scenario = paper_scenario().with_(t_final=0.5)
    robot = scenario.robot
    ctrl = build_controller(scenario, name)
    plant = RigidBodyPlant(robot, scenario.plant_substeps)
    result = simulate_scenario(
        scenario, ctrl, plant, SafetyMonitor(robot.lower, robot.upper), engine="python"
    )
    assert result.status == "completed", result.stop
    q = result.log.q
    assert np.all(q >= robot.lower) and np.all(q <= robot.upper)


def test_safe_qp_and_margin_sizing_in_kinematic_mode():
    """Kinematic mode follows qd_ref exactly: no drift, so the sized margin is its floor;
    the safe QP keeps every joint a margin inside its limits."""
    scenario = paper_scenario().with_(t_final=0.3)
    robot = scenario.robot
    ctrl = build_controller(scenario, "safe_qp")
    assert isinstance(ctrl.resolver, SafeQpResolver)
    result = simulate_scenario(
        scenario, ctrl, KinematicPlant(robot.n), mode="kinematic", engine="python"
    )
    assert np.max(tracking_drift(result.log, 0.2)) < 1e-9
    assert margin_from_log(result.log) == 1e-3
    q = result.log.q
    assert np.all(q >= robot.lower + MARGIN - 1e-9) and np.all(q <= robot.upper - MARGIN + 1e-9)


def test_sns_resolver_scales_the_task_increment_under_the_rate_limit(wam, rng, vmax):
    """With the rate window, J qd = J qd_p + s (v - J qd_p), qd_p the previous command;
    without it, and nothing saturating, the resolver is the pseudo-inverse."""
    res = SnsResolver(wam.lower, wam.upper, vmax)
    checked = 0
    for q in _edge_states(wam, rng, 100):
        res.reset()
        qd_p = 0.5 * rng.normal(size=wam.n)
        inp = _input(wam, q, rng, qd=qd_p, task=0.3, speed=0.5)
        qd = res.resolve(inp).qd_ref
        out = res.last
        assert out is not None and 0.0 <= out.scale <= 1.0
        lb, ub = res.bounds.position_box(q, DT)
        if out.feasible and np.all(qd_p >= lb) and np.all(qd_p <= ub):
            jac = inp.kin.jacobian
            v = inp.xd_d + 2.0 * inp.e
            np.testing.assert_allclose(
                jac @ qd, jac @ qd_p + out.scale * (v - jac @ qd_p), atol=1e-9
            )
            checked += 1
    assert checked > 20
    free = SnsResolver(
        wam.lower, wam.upper, vmax, SnsSettings(bounds=BoundSettings(rate_limit=False))
    )
    q = np.array([0.2, 0.5, 0.1, 1.5, 0.2, 0.3, 0.1])
    inp = _input(wam, q, rng)
    v = inp.xd_d + 2.0 * inp.e
    np.testing.assert_allclose(
        free.resolve(inp).qd_ref, np.linalg.pinv(inp.kin.jacobian) @ v, atol=1e-12
    )
