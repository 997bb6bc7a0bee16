"""Properties of the baseline resolvers on the WAM at random configurations."""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.control.build import paper_subtasks
from selfmotion.core.errors import SelfmotionError
from selfmotion.methods import (
    DlsResolver,
    DlsSettings,
    GradientProjectionResolver,
    QpResolver,
    QpSettings,
    TaskPriorityResolver,
    WlnNullspaceResolver,
    WlnResolver,
)
from selfmotion.methods.base import ResolverInput, StepStatus
from selfmotion.methods.common import (
    range_criterion,
    range_criterion_gradient,
    zghal_criterion,
    zghal_gradient,
)
from selfmotion.methods.dls import variable_damping
from selfmotion.methods.wln import wln_weights
from selfmotion.robot.model import RobotModel
from selfmotion.scenarios import paper_scenario
from selfmotion.subtasks.base import evaluate_subtasks
from tests.conftest import random_configurations

ALPHA = np.array([2.0, 2.0, 2.0])


def _input(robot: RobotModel, q: np.ndarray, rng: np.random.Generator, dt: float = 1e-3):
    kin = robot.kinematics(q)
    scenario = paper_scenario()
    sub = evaluate_subtasks(paper_subtasks(scenario), q, kin)
    x_d = kin.x + 0.02 * rng.normal(size=3)
    xd_d = 0.1 * rng.normal(size=3)
    return ResolverInput(
        t=0.0,
        q=q,
        qd=np.zeros(robot.n),
        kin=kin,
        x_d=x_d,
        xd_d=xd_d,
        e=x_d - kin.x,
        subtasks=sub,
        dt=dt,
    )


def _fd_gradient(f, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    return np.array([(f(q + h * e) - f(q - h * e)) / (2 * h) for e in np.eye(q.size)])


def test_criteria_gradients_match_finite_differences(wam, rng):
    for q in random_configurations(wam, rng, 5):
        g = range_criterion_gradient(q, wam.lower, wam.upper)
        fd = _fd_gradient(lambda x: range_criterion(x, wam.lower, wam.upper), q)
        np.testing.assert_allclose(g, fd, rtol=1e-6, atol=1e-8)
        g = zghal_gradient(q, wam.lower, wam.upper)
        fd = _fd_gradient(lambda x: zghal_criterion(x, wam.lower, wam.upper), q)
        np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-6)


def test_zghal_criterion_is_one_per_joint_at_mid_range(wam):
    mid = 0.5 * (wam.lower + wam.upper)
    assert zghal_criterion(mid, wam.lower, wam.upper) == pytest.approx(wam.n)
    assert np.allclose(zghal_gradient(mid, wam.lower, wam.upper), 0.0)


@pytest.mark.parametrize(
    "make",
    [
        lambda r: GradientProjectionResolver(r.lower, r.upper),
        lambda r: WlnResolver(r.lower, r.upper),
        lambda r: WlnNullspaceResolver(r.lower, r.upper),
        lambda r: DlsResolver(DlsSettings(threshold=1e-6)),
        lambda r: TaskPriorityResolver(),
    ],
)
def test_exact_methods_realise_the_task_velocity(wam, rng, make):
    """Away from singularities J qd_ref = xd_d + alpha e: the null-space terms do not leak."""
    resolver = make(wam)
    for q in random_configurations(wam, rng, 5):
        inp = _input(wam, q, rng)
        res = resolver.resolve(inp)
        assert res.status is StepStatus.OK
        v = inp.xd_d + ALPHA * inp.e
        np.testing.assert_allclose(inp.kin.jacobian @ res.qd_ref, v, atol=1e-9)


def test_gradient_projection_descends_the_range_criterion(wam, rng):
    """With xd_d = 0 and e = 0 the motion is k0 N grad H: dH/dt = k0 |N grad H|^2 <= 0."""
    resolver = GradientProjectionResolver(wam.lower, wam.upper)
    for q in random_configurations(wam, rng, 5):
        inp = _input(wam, q, rng)
        inp = ResolverInput(**{**inp.__dict__, "xd_d": np.zeros(3), "e": np.zeros(3)})
        qd = resolver.resolve(inp).qd_ref
        assert range_criterion_gradient(q, wam.lower, wam.upper) @ qd < 0.0


def test_wln_weights_follow_chan_dubey():
    grad = np.array([0.5, 2.0, 3.0])
    prev = np.array([1.0, 1.0, 3.0])
    np.testing.assert_allclose(wln_weights(grad, prev), [1.0, 3.0, 4.0])
    np.testing.assert_allclose(wln_weights(grad, None), 1.0 + grad)


def test_wln_slows_a_joint_that_approaches_its_limit(wam, rng):
    """A joint near a limit gets a large weight, so it moves less than under W = I."""
    q = 0.5 * (wam.lower + wam.upper)
    q[0] = wam.lower[0] + 0.02
    inp = _input(wam, q, rng)
    wln = WlnResolver(wam.lower, wam.upper).resolve(inp)
    plain = GradientProjectionResolver(wam.lower, wam.upper).resolve(inp)
    assert wln.w[0] > 10.0
    assert abs(wln.qd_ref[0]) < abs(plain.qd_ref[0])


def test_dls_damping_grows_only_near_singularities(wam):
    s = DlsSettings(schedule="sigma_min", lambda0=0.1, threshold=0.05)
    well = np.diag([1.0, 1.0, 1.0]) @ np.eye(3, 7)
    assert variable_damping(well, s) == 0.0
    near = well.copy()
    near[2] *= 0.01
    assert 0.0 < variable_damping(near, s) <= 0.1
    m = DlsSettings(schedule="manipulability", lambda0=0.1, threshold=0.5)
    assert variable_damping(near, m) == pytest.approx(0.1 * (1 - 0.01 / 0.5) ** 2)


def test_dls_stays_bounded_at_a_singular_jacobian(wam, rng):
    q = random_configurations(wam, rng, 1)[0]
    inp = _input(wam, q, rng)
    singular = inp.kin.jacobian.copy()
    singular[2] = singular[1]
    kin = type(inp.kin)(x=inp.kin.x, jacobian=singular, axes=inp.kin.axes)
    inp = ResolverInput(**{**inp.__dict__, "kin": kin})
    res = DlsResolver().resolve(inp)
    assert res.status is StepStatus.OK and np.all(np.isfinite(res.qd_ref))
    assert GradientProjectionResolver(wam.lower, wam.upper).resolve(inp).status is (
        StepStatus.SINGULAR
    )


def test_task_priority_secondary_raises_the_subtasks_in_the_null_space(wam, rng):
    """With v1 = 0, qd = N1 J2^# v2 and d y/dt = J2 qd <= 0 along it (y_i shrink)."""
    resolver = TaskPriorityResolver()
    for q in random_configurations(wam, rng, 5):
        inp = _input(wam, q, rng)
        inp = ResolverInput(**{**inp.__dict__, "xd_d": np.zeros(3), "e": np.zeros(3)})
        qd = resolver.resolve(inp).qd_ref
        j2, v2 = resolver.secondary(inp)
        assert (j2 @ qd) @ (-v2) <= 1e-12  # y . dy/dt <= 0
        np.testing.assert_allclose(inp.kin.jacobian @ qd, 0.0, atol=1e-10)


def test_qp_respects_position_and_velocity_limits(wam, rng):
    vmax = np.full(wam.n, 0.5)
    resolver = QpResolver(wam.lower, wam.upper, vmax, QpSettings(gamma=0.5))
    dt = 1e-2
    for q in random_configurations(wam, rng, 5):
        q = q.copy()
        q[3] = wam.upper[3] - 1e-3
        inp = _input(wam, q, rng, dt)
        inp = ResolverInput(**{**inp.__dict__, "xd_d": 5.0 * rng.normal(size=3)})
        res = resolver.resolve(inp)
        assert res.status is StepStatus.OK
        assert np.all(np.abs(res.qd_ref) <= vmax + 1e-12)
        q_next = q + dt * res.qd_ref
        assert np.all(q_next <= q + 0.5 * (wam.upper - q) + 1e-12)
        assert np.all(q_next >= q + 0.5 * (wam.lower - q) - 1e-12)


def test_qp_without_active_limits_matches_the_damped_inverse(wam, rng):
    resolver = QpResolver(wam.lower, wam.upper, np.full(wam.n, 100.0), QpSettings(damping=1e-4))
    q = 0.5 * (wam.lower + wam.upper) + 0.1
    inp = _input(wam, q, rng)
    res = resolver.resolve(inp)
    jac = inp.kin.jacobian
    v = inp.xd_d + ALPHA * inp.e
    expected = np.linalg.solve(jac.T @ jac + 1e-4 * np.eye(wam.n), jac.T @ v)
    np.testing.assert_allclose(res.qd_ref, expected, rtol=1e-6, atol=1e-9)


def test_qp_reports_an_infeasible_start(wam, rng):
    q = 0.5 * (wam.lower + wam.upper)
    q[0] = wam.lower[0] - 0.1
    resolver = QpResolver(wam.lower, wam.upper, np.ones(wam.n))
    assert resolver.resolve(_input(wam, q, rng)).status is StepStatus.INVALID_STATE


def test_settings_reject_bad_values():
    with pytest.raises(SelfmotionError):
        DlsSettings(schedule="bogus")  # type: ignore[arg-type]
    with pytest.raises(SelfmotionError):
        QpSettings(gamma=1.5)
    with pytest.raises(SelfmotionError, match="not installed"):
        QpResolver(np.zeros(1), np.ones(1), np.ones(1), QpSettings(solver="not-a-solver"))
