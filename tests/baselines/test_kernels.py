"""Every baseline's compiled kernel against the Python formula it replaced.

The reference implementations below are the pre-kernel resolvers' math in
plain numpy (LAPACK solves, SVD, pinv), kept here on purpose: the kernels
must reproduce them to 1e-12 relative to max(1, |qd_ref|) on random WAM
configurations (the QP, whose reference is daqp, to its solver agreement,
see test_box_qp.py), allocate nothing, and report the same status on a
singular Jacobian.
"""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers

from selfmotion.control.build import paper_subtasks
from selfmotion.core import lapack
from selfmotion.core import pinv as wp
from selfmotion.core.status import OK, SINGULAR
from selfmotion.core.workspace import workspace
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
from selfmotion.methods.common import WEIGHT_CAP
from selfmotion.methods.dls import resolve_dls
from selfmotion.methods.gradient_projection import resolve_gradient_projection
from selfmotion.methods.qp import resolve_qp
from selfmotion.methods.task_priority import resolve_task_priority
from selfmotion.methods.wln import resolve_wln
from selfmotion.methods.wln_nullspace import resolve_wln_nullspace
from selfmotion.robot.model import RobotModel
from selfmotion.scenarios import paper_scenario
from selfmotion.subtasks.apf import apf_jacobians, auxiliary_signals
from selfmotion.subtasks.base import evaluate_subtasks
from selfmotion.subtasks.manipulability import manipulability_compiled, manipulability_gradient
from tests.alloc import allocations_per_call
from tests.conftest import random_configurations

ALPHA = np.array([2.0, 2.0, 2.0])
TOL = 1e-12
COUNT = 40


# ------------------------------------------------------- reference (old) math
def ref_range_gradient(q, lo, hi):
    mid = 0.5 * (hi + lo)
    half = 0.5 * (hi - lo)
    return 2.0 * (q - mid) / (q.size * half**2)


def ref_zghal_gradient(q, lo, hi):
    span = hi - lo
    u = hi - q
    low = q - lo
    den = 4.0 * u**2 * low**2
    inside = (u > 0.0) & (low > 0.0)
    num = span**2 * (2.0 * q - hi - lo)
    grad = np.where(inside, num / np.where(inside, den, 1.0), np.sign(num) * WEIGHT_CAP)
    return np.clip(grad, -WEIGHT_CAP, WEIGHT_CAP)


def ref_wln_weights(g_abs, prev):
    approaching = np.ones(g_abs.size, bool) if prev is None else g_abs >= prev
    return np.where(approaching, 1.0 + np.minimum(g_abs, WEIGHT_CAP), 1.0)


def ref_pinv(jac, w):
    """(J_w+, N) or None where J W^-1 J^T is singular (Cholesky test of selfmotion.core.pinv)."""
    jw = jac / w
    a = jw @ jac.T
    try:
        low = np.linalg.cholesky(a)
    except np.linalg.LinAlgError:
        return None
    if np.min(np.diag(low)) ** 2 <= 1e-12 * np.trace(a) / a.shape[0]:
        return None
    pinv = np.linalg.solve(a, jw).T
    return pinv, np.eye(jac.shape[1]) - pinv @ jac


def ref_damped_inverse(jac, lam):
    a = jac @ jac.T + lam**2 * np.eye(jac.shape[0])
    return np.linalg.solve(a, jac).T


def ref_damping(jac, s: DlsSettings):
    if s.schedule == "manipulability":
        w = float(np.sqrt(max(np.linalg.det(jac @ jac.T), 0.0)))
        return 0.0 if w >= s.threshold else s.lambda0 * (1.0 - w / s.threshold) ** 2
    smin = float(np.linalg.svd(jac, compute_uv=False)[-1])
    return 0.0 if smin >= s.threshold else s.lambda0 * np.sqrt(1.0 - (smin / s.threshold) ** 2)


def ref_manipulability_gradient(jac, axes):
    """d sqrt(det J J^T)/dq via dJ_j/dq_k = z_k x J_j (k <= j), z_j x J_k (k > j)."""
    n = jac.shape[1]
    a = jac @ jac.T
    beta = np.sqrt(np.linalg.det(a))
    b = np.linalg.solve(a, jac)
    grad = np.zeros(n)
    for k in range(n):
        dj = np.zeros_like(jac)
        for j in range(n):
            dj[:, j] = (
                np.cross(axes[:, k], jac[:, j]) if k <= j else np.cross(axes[:, j], jac[:, k])
            )
        grad[k] = beta * np.sum(b * dj)
    return grad


def ref_qp(jac, v, q, dt, lo, hi, vmax, s: QpSettings):
    n = q.size
    hess = jac.T @ jac + (s.damping + s.posture_cost) * np.eye(n)
    lin = -jac.T @ (v * dt)
    if s.posture_cost > 0.0:
        lin = lin - s.posture_cost * s.posture_gain * dt * (0.5 * (lo + hi) - q)
    lb = np.maximum(s.gamma * (lo - q), -vmax * dt)
    ub = np.minimum(s.gamma * (hi - q), vmax * dt)
    dq = qpsolvers.solve_qp(hess, lin, lb=lb, ub=ub, solver="daqp")
    return np.clip(dq, lb, ub) / dt, lb, ub


# ------------------------------------------------------------------ fixtures
def _input(robot: RobotModel, q, rng, dt=1e-3, jac=None) -> ResolverInput:
    kin = robot.kinematics(q)
    if jac is not None:
        kin = type(kin)(x=kin.x, jacobian=jac, axes=kin.axes)
    sub = evaluate_subtasks(paper_subtasks(paper_scenario()), q, robot.kinematics(q))
    x_d = kin.x + 0.02 * rng.normal(size=3)
    xd_d = 0.1 * rng.normal(size=3)
    return ResolverInput(
        t=0.0, q=q, qd=np.zeros(robot.n), kin=kin, x_d=x_d, xd_d=xd_d,
        e=x_d - kin.x, subtasks=sub, dt=dt,
    )  # fmt: skip


def _v(inp: ResolverInput) -> np.ndarray:
    return inp.xd_d + ALPHA * inp.e


def _close(new, ref, tol=TOL):
    err = np.max(np.abs(new - ref)) / max(1.0, np.max(np.abs(ref)))
    assert err <= tol, f"differs by {err:.2e}"


def _singular(inp: ResolverInput) -> ResolverInput:
    jac = inp.kin.jacobian.copy()
    jac[2] = jac[1]
    kin = type(inp.kin)(x=inp.kin.x, jacobian=jac, axes=inp.kin.axes)
    return ResolverInput(**{**inp.__dict__, "kin": kin})


def _args(resolver, inp: ResolverInput):
    """The kernel's argument tuple for ``inp`` (as call_kernel builds it)."""
    n = inp.q.size
    spec = resolver.kernel_spec(n)
    sub = inp.subtasks
    return (
        spec.params, np.zeros(spec.memory_size), workspace(n, sub.beta.size), inp.q, inp.qd,
        inp.kin.jacobian, inp.kin.axes, sub.beta, np.ascontiguousarray(sub.gradient), _v(inp),
        inp.dt, np.zeros(n), np.zeros(n), np.zeros(n),
    )  # fmt: skip


KERNELS = {
    "gradient_projection": (
        resolve_gradient_projection,
        resolve_gradient_projection,
        lambda r: GradientProjectionResolver(r.lower, r.upper),
    ),
    "wln": (resolve_wln, resolve_wln, lambda r: WlnResolver(r.lower, r.upper)),
    "wln_nullspace": (
        resolve_wln_nullspace,
        resolve_wln_nullspace,
        lambda r: WlnNullspaceResolver(r.lower, r.upper),
    ),
    "dls": (resolve_dls, resolve_dls, lambda r: DlsResolver()),
    "task_priority": (
        resolve_task_priority,
        resolve_task_priority,
        lambda r: TaskPriorityResolver(),
    ),
    "qp": (resolve_qp, resolve_qp, lambda r: QpResolver(r.lower, r.upper, np.full(r.n, 2.0))),
}


# --------------------------------------------------------- kernel vs formula
def test_gradient_projection_matches_the_formula(wam, rng):
    res = GradientProjectionResolver(wam.lower, wam.upper)
    for q in random_configurations(wam, rng, COUNT):
        inp = _input(wam, q, rng)
        pinv, proj = ref_pinv(inp.kin.jacobian, np.ones(wam.n))
        grad = ref_range_gradient(q, wam.lower, wam.upper)
        ref = pinv @ _v(inp) + res.settings.k0 * (proj @ grad)
        out = res.resolve(inp)
        assert out.status is StepStatus.OK
        _close(out.qd_ref, ref)
        np.testing.assert_array_equal(out.w, 1.0)


@pytest.mark.parametrize("nullspace", [False, True])
def test_wln_matches_the_formula_over_a_trajectory(wam, rng, nullspace):
    """A sequence of steps, so the memory (previous |dH/dq|, the >= test) is exercised."""
    res = (WlnNullspaceResolver if nullspace else WlnResolver)(wam.lower, wam.upper)
    prev = None
    q = random_configurations(wam, rng, 1)[0]
    q[1] = wam.upper[1] - 0.05  # near a limit: large, changing weights
    direction = rng.normal(size=wam.n)
    for k in range(COUNT):
        step = 0.01 * direction if k < COUNT // 2 else -0.01 * direction  # reverse: weights drop
        q = np.clip(q + step, wam.lower + 1e-3, wam.upper - 1e-3)
        inp = _input(wam, q, rng)
        g_abs = np.abs(ref_zghal_gradient(q, wam.lower, wam.upper))
        w = ref_wln_weights(g_abs, prev)
        prev = g_abs
        pinv, proj = ref_pinv(inp.kin.jacobian, w)
        ref = pinv @ _v(inp)
        if nullspace:
            grad_h2 = ref_manipulability_gradient(inp.kin.jacobian, inp.kin.axes)
            ref = ref + proj @ (res.settings.km * grad_h2 / w)
        out = res.resolve(inp)
        assert out.status is StepStatus.OK
        np.testing.assert_array_equal(out.w, w)  # the weights are bitwise the old ones
        _close(out.qd_ref, ref)
    res.reset()
    assert not np.any(res.memory)


def test_wln_memory_is_updated_on_a_singular_step(wam, rng):
    """As before: |dH/dq| is remembered even when the pseudo-inverse fails."""
    q = random_configurations(wam, rng, 2)
    res = WlnResolver(wam.lower, wam.upper)
    out = res.resolve(_singular(_input(wam, q[0], rng)))
    assert out.status is StepStatus.SINGULAR
    assert out.message == "the Jacobian is singular: J W^-1 J^T is not positive definite"
    np.testing.assert_array_equal(out.qd_ref, 0.0)
    g0 = np.abs(ref_zghal_gradient(q[0], wam.lower, wam.upper))
    np.testing.assert_array_equal(out.w, ref_wln_weights(g0, None))
    np.testing.assert_array_equal(res.memory, np.r_[1.0, g0])
    g1 = np.abs(ref_zghal_gradient(q[1], wam.lower, wam.upper))
    np.testing.assert_array_equal(res.resolve(_input(wam, q[1], rng)).w, ref_wln_weights(g1, g0))


@pytest.mark.parametrize("schedule", ["sigma_min", "manipulability"])
def test_dls_matches_the_formula(wam, rng, schedule):
    # thresholds above the typical sigma_min / w so that the damping is active
    s = DlsSettings(
        schedule=schedule, lambda0=0.05, threshold=0.2 if schedule == "sigma_min" else 0.1
    )
    res = DlsResolver(s)
    active = 0
    for q in random_configurations(wam, rng, COUNT):
        inp = _input(wam, q, rng)
        lam = ref_damping(inp.kin.jacobian, s)
        active += lam > 0.0
        ref = ref_damped_inverse(inp.kin.jacobian, lam) @ _v(inp)
        out = res.resolve(inp)
        assert out.status is StepStatus.OK
        assert res.last_damping == pytest.approx(lam, rel=1e-12, abs=1e-15)
        _close(out.qd_ref, ref)
    assert 0 < active < COUNT


def test_task_priority_matches_the_formula(wam, rng):
    res = TaskPriorityResolver()
    s = res.settings
    for q in random_configurations(wam, rng, COUNT):
        inp = _input(wam, q, rng)
        j1 = inp.kin.jacobian
        primary = ref_damped_inverse(j1, ref_damping(j1, s.primary)) @ _v(inp)
        proj = np.eye(wam.n) - np.linalg.pinv(j1) @ j1
        y = auxiliary_signals(inp.subtasks.beta, s.ks)
        j2 = apf_jacobians(y, inp.subtasks.gradient, s.ks)
        ref = primary + proj @ (ref_damped_inverse(j2, s.lambda2) @ (-s.kh * y))
        out = res.resolve(inp)
        assert out.status is StepStatus.OK
        _close(out.qd_ref, ref)


def test_qp_matches_daqp(wam, rng):
    """The old resolver's daqp answer, to the solver agreement of test_box_qp (1e-9 of |dq|)."""
    vmax = np.full(wam.n, 0.5)
    for settings in (QpSettings(), QpSettings(gamma=0.95, posture_cost=1e-3)):
        res = QpResolver(wam.lower, wam.upper, vmax, settings)
        for k, q in enumerate(random_configurations(wam, rng, COUNT)):
            q = q.copy()
            q[k % wam.n] = wam.upper[k % wam.n] - 1e-3  # a position bound active
            inp = _input(wam, q, rng, dt=1e-2)
            inp = ResolverInput(**{**inp.__dict__, "xd_d": 2.0 * rng.normal(size=3)})
            ref, lb, ub = ref_qp(
                inp.kin.jacobian, _v(inp), q, inp.dt, wam.lower, wam.upper, vmax, settings
            )
            out = res.resolve(inp)
            assert out.status is StepStatus.OK
            _close(out.qd_ref * inp.dt, ref * inp.dt, 1e-9 * max(1.0, np.max(np.abs(ref * inp.dt))))
            assert np.all(out.qd_ref * inp.dt >= lb) and np.all(out.qd_ref * inp.dt <= ub)
            assert 1 <= res.last_iterations <= 10 * wam.n + 10


# ------------------------------------------------------- contract and status
@pytest.mark.parametrize("name", list(KERNELS))
def test_kernel_allocates_nothing_and_follows_the_contract(wam, rng, name):
    kernel, method, make = KERNELS[name]
    res = make(wam)
    spec = res.kernel_spec(wam.n)
    assert spec.kernel is method  # the kernel the compiled step specialises to
    assert spec.params.dtype == np.float64 and spec.params.ndim == 1
    assert res.memory.shape == (spec.memory_size,)
    q = random_configurations(wam, rng, 1)[0]
    args = _args(res, _input(wam, q, rng))
    assert kernel(*args) == OK
    assert allocations_per_call(kernel, *args) == 0
    # the adapter is the kernel: same answer as a direct call with fresh memory
    inp = _input(wam, q, rng)
    args = _args(res, inp)
    kernel(*args)
    res.reset()
    np.testing.assert_array_equal(res.resolve(inp).qd_ref, args[11])


@pytest.mark.parametrize("name", ["gradient_projection", "wln", "wln_nullspace"])
def test_pinv_methods_report_singular(wam, rng, name):
    kernel, _, make = KERNELS[name]
    res = make(wam)
    inp = _singular(_input(wam, random_configurations(wam, rng, 1)[0], rng))
    args = _args(res, inp)
    assert kernel(*args) == SINGULAR
    np.testing.assert_array_equal(args[11], 0.0)
    out = res.resolve(inp)
    assert out.status is StepStatus.SINGULAR
    assert "singular" in out.message
    assert allocations_per_call(kernel, *args) == 0


def test_damped_methods_stay_bounded_at_a_singular_jacobian(wam, rng):
    """DLS: OK and finite. Task priority: OK, its projector is the SVD one of the rank-2 J."""
    inp = _singular(_input(wam, random_configurations(wam, rng, 1)[0], rng))
    jac = inp.kin.jacobian
    dls = DlsResolver().resolve(inp)
    assert dls.status is StepStatus.OK and np.all(np.isfinite(dls.qd_ref))
    lam = ref_damping(jac, DlsSettings())
    assert lam == pytest.approx(0.05)
    _close(dls.qd_ref, ref_damped_inverse(jac, lam) @ _v(inp))
    res = TaskPriorityResolver()
    tp = res.resolve(inp)
    assert tp.status is StepStatus.OK
    s = res.settings
    proj = np.eye(wam.n) - np.linalg.pinv(jac) @ jac
    assert np.linalg.matrix_rank(proj) == wam.n - 2  # the null space of the rank-2 J
    y = auxiliary_signals(inp.subtasks.beta, s.ks)  # the old resolver's (numba's exp)
    j2 = apf_jacobians(y, inp.subtasks.gradient, s.ks)
    ref = dls.qd_ref + proj @ (ref_damped_inverse(j2, s.lambda2) @ (-s.kh * y))
    np.testing.assert_array_equal(tp.qd_ref, ref)  # bitwise the old formula


def test_qp_status_codes(wam, rng):
    q = random_configurations(wam, rng, 1)[0]
    inp = _singular(_input(wam, q, rng))
    ok = QpResolver(wam.lower, wam.upper, np.ones(wam.n)).resolve(inp)
    assert ok.status is StepStatus.OK  # mu > 0 keeps H positive definite
    no_damping = QpResolver(wam.lower, wam.upper, np.full(wam.n, 1e3), QpSettings(damping=0.0))
    failed = no_damping.resolve(inp)  # H = J^T J is singular on the free set
    assert failed.status is StepStatus.SINGULAR
    assert failed.message == "the QP solver 'active_set' found no solution"
    outside = q.copy()
    outside[2] = wam.upper[2] + 0.1
    bad = QpResolver(wam.lower, wam.upper, np.ones(wam.n)).resolve(_input(wam, outside, rng))
    assert bad.status is StepStatus.INVALID_STATE
    assert bad.message == "q_3 is outside its limits: the QP is infeasible"


# ------------------------------------------------------- lapack and pinv primitives
def test_primitives_are_bitwise_the_old_numpy_and_numba_calls(wam, rng):
    """What lets the golden logs match to the last bit: the same BLAS / LAPACK calls."""

    ws = np.zeros(9000)
    for q in random_configurations(wam, rng, 30):
        kin = wam.kinematics(q)
        jac = kin.jacobian
        w = rng.uniform(1.0, 5.0, wam.n)
        pinv, proj = np.zeros((wam.n, 3)), np.zeros((wam.n, wam.n))
        assert wp.weighted_pinv_blas(jac, w, pinv, proj, ws)
        p_ref, n_ref, _ = wp.weighted_pinv_compiled(jac, w)
        np.testing.assert_array_equal(pinv, p_ref)
        np.testing.assert_array_equal(proj, n_ref)
        grad = np.zeros(wam.n)
        b_ref, g_ref = manipulability_compiled(jac, kin.axes)
        assert manipulability_gradient(jac, kin.axes, grad, ws) == b_ref
        np.testing.assert_array_equal(grad, g_ref)
        assert lapack.smallest_singular_value(jac, ws) == np.linalg.svd(jac, compute_uv=False)[-1]
        assert lapack.determinant(jac @ jac.T, ws) == np.linalg.det(jac @ jac.T)
        lapack.pinv_projector(jac, proj, ws)
        np.testing.assert_array_equal(proj, np.eye(wam.n) - np.linalg.pinv(jac) @ jac)
        v = rng.normal(size=3)
        out = np.zeros(wam.n)
        lam = float(rng.uniform(0.0, 0.1))
        assert lapack.damped_solve(jac, lam, v, out, ws)
        np.testing.assert_array_equal(out, ref_damped_inverse(jac, lam) @ v)
        j2 = rng.normal(size=(8, wam.n))
        v2 = rng.normal(size=8)
        assert lapack.damped_solve(j2, 0.1, v2, out, ws)
        np.testing.assert_array_equal(out, ref_damped_inverse(j2, 0.1) @ v2)
        a = np.zeros((8, 8))
        lapack.gram_into(j2, a, ws)
        np.testing.assert_array_equal(a, j2 @ j2.T)
        assert lapack.py_pow(lam, 2.0) == lam**2


def test_damped_solve_matches_numpy(rng):
    ws = np.zeros(512)
    out = np.zeros(7)
    for m in (3, 8):
        jac = rng.normal(size=(m, 7))
        v = rng.normal(size=m)
        for lam in (0.0, 0.1) if m == 3 else (0.1,):
            assert lapack.damped_solve(jac, lam, v, out, ws)
            _close(out, ref_damped_inverse(jac, lam) @ v, 1e-13)
    assert allocations_per_call(lapack.damped_solve, jac, 0.1, v, out, ws) == 0
    jac = rng.normal(size=(3, 7))
    jac[2] = jac[0]
    assert not lapack.damped_solve(jac, 0.0, v[:3], out, ws)


def test_smallest_singular_value_matches_the_svd(wam, rng):
    ws = np.zeros(512)
    for q in random_configurations(wam, rng, 50):
        jac = wam.kinematics(q).jacobian
        s = np.linalg.svd(jac, compute_uv=False)
        assert abs(lapack.smallest_singular_value(jac, ws) - s[-1]) <= 1e-14 * s[0]
    u, _, vt = np.linalg.svd(rng.normal(size=(3, 7)), full_matrices=False)
    for smin in (1e-3, 1e-8, 0.0):
        jac = u @ np.diag([1.0, 0.3, smin]) @ vt
        assert abs(lapack.smallest_singular_value(jac, ws) - smin) <= 1e-15
        assert lapack.smallest_singular_value(jac, ws) == np.linalg.svd(jac, compute_uv=False)[-1]
    assert np.isnan(lapack.smallest_singular_value(np.full((3, 7), np.nan), ws))
    assert allocations_per_call(lapack.smallest_singular_value, jac, ws) == 0


def test_determinant_and_manipulability_gradient(wam, rng):

    ws = np.zeros(128)
    grad = np.zeros(wam.n)
    for q in random_configurations(wam, rng, 20):
        kin = wam.kinematics(q)
        a = kin.jacobian @ kin.jacobian.T
        assert lapack.determinant(a, ws) == pytest.approx(np.linalg.det(a), rel=1e-13)
        beta = manipulability_gradient(kin.jacobian, kin.axes, grad, ws)
        beta_ref, grad_ref = manipulability_compiled(kin.jacobian, kin.axes)
        assert beta == pytest.approx(beta_ref, rel=1e-14)
        _close(grad, grad_ref, 1e-14)
        _close(grad, ref_manipulability_gradient(kin.jacobian, kin.axes), 1e-13)
    assert (
        allocations_per_call(manipulability_gradient, kin.jacobian, kin.axes, grad, ws) == 0
    )
    singular = kin.jacobian.copy()
    singular[2] = singular[1]
    assert manipulability_gradient(singular, kin.axes, grad, ws) < 1e-6
    np.testing.assert_array_equal(grad, 0.0)
    assert np.isnan(manipulability_gradient(np.full((3, wam.n), np.nan), kin.axes, grad, ws))
    assert np.all(np.isnan(grad))
