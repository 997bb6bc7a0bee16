"""SNS's compiled form (methods/sns_kernel.py) against its Python form (methods/sns.py).

* the one-sided Jacobi pseudo-inverse of J W against numpy's SVD one, and its
  rank test, on random masks;
* the kernel against SnsResolver on random sequences of states at and past the
  margins (with and without the rate limit and the secondary task): the same
  status, the same command to rounding, the same task scale;
* the kernel allocates nothing; the real-time step gives the Python
  controller's torques on SNS's paper run.
"""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.control.build import build_controller
from selfmotion.control.realtime import RealtimeController
from selfmotion.core.status import OK, Status
from selfmotion.core.workspace import workspace
from selfmotion.methods.base import ResolverInput, StepStatus
from selfmotion.methods.common import call_kernel, task_velocity
from selfmotion.methods.joint_bounds import BoundSettings
from selfmotion.methods.sns import SnsResolver, SnsSettings
from selfmotion.methods.sns_kernel import masked_pinv_into
from selfmotion.robot.limits import velocity_limits
from selfmotion.robot.wam import wam7
from selfmotion.scenarios.paper import paper_scenario
from selfmotion.subtasks.base import SubtaskValues
from tests.alloc import allocations_per_call

DT = 1e-3
ROBOT = wam7()
VMAX = velocity_limits(ROBOT.model.velocityLimit)
EMPTY = SubtaskValues(np.zeros(0), np.zeros((0, ROBOT.n)))


def test_jacobi_pinv_is_the_svd_pinv_on_random_masks():
    rng = np.random.default_rng(31)
    n = ROBOT.n
    ws = np.zeros(200)
    pinv = np.zeros((n, 3))
    refused = 0
    for _ in range(300):
        q = ROBOT.lower + (ROBOT.upper - ROBOT.lower) * rng.uniform(0.02, 0.98, size=n)
        jac = np.ascontiguousarray(ROBOT.kinematics(q).jacobian)
        enabled = (rng.random(n) < rng.uniform(0.3, 1.0)).astype(float)
        jw = jac * enabled
        sv = np.linalg.svd(jw, compute_uv=False)
        ok = masked_pinv_into(jac, enabled, 1e-5, pinv, ws)
        assert ok == bool(sv[-1] >= 1e-5)
        if ok:
            ref = np.linalg.pinv(jw)
            assert np.max(np.abs(pinv - ref)) <= 1e-12 * sv[0] / sv[-1] ** 2
        else:
            refused += 1
    assert 0 < refused < 300


def _edge_q(rng: np.random.Generator, margin: float) -> np.ndarray:
    lo, hi = ROBOT.lower, ROBOT.upper
    q = lo + (hi - lo) * rng.uniform(0.05, 0.95, size=ROBOT.n)
    offsets = [0.0, 1e-7, -1e-7, 0.5 * margin, margin, 2 * margin, -1e-4, -0.05]
    for i in rng.choice(ROBOT.n, size=int(rng.integers(0, 4)), replace=False):
        off = offsets[rng.integers(len(offsets))]
        q[i] = hi[i] - margin + off if rng.random() < 0.5 else lo[i] + margin - off
    return q


def _input(q, qd, rng, task: float) -> ResolverInput:
    kin = ROBOT.kinematics(q)
    x_d = kin.x + task * rng.normal(size=3)
    return ResolverInput(
        t=0.0, q=q, qd=qd, kin=kin, x_d=x_d, xd_d=task * rng.normal(size=3), e=x_d - kin.x,
        subtasks=EMPTY, dt=DT,
    )  # fmt: skip


@pytest.mark.parametrize("rate_limit", [True, False])
@pytest.mark.parametrize("null_gain", [0.0, -10.0])
def test_kernel_matches_the_python_form_on_random_state_sequences(rate_limit, null_gain):
    rng = np.random.default_rng(2204 + int(rate_limit) + int(-null_gain))
    settings = SnsSettings(bounds=BoundSettings(rate_limit=rate_limit), null_gain=null_gain)
    python = SnsResolver(ROBOT.lower, ROBOT.upper, VMAX, settings)
    kernel = SnsResolver(ROBOT.lower, ROBOT.upper, VMAX, settings)
    spec = kernel.kernel_spec(ROBOT.n)
    n = ROBOT.n
    worst = 0.0
    scaled = saturated = 0
    for _ in range(40):
        python.reset()
        kernel.reset()
        q = _edge_q(rng, settings.bounds.margin)
        qd = 0.3 * rng.normal(size=n)
        task = float(rng.choice([0.01, 0.3, 2.0]))
        for _ in range(15):
            inp = _input(q, qd, rng, task)
            a = python.resolve(inp)
            status, qd_ref, w, e_n = call_kernel(
                spec.kernel, spec.params, kernel.memory, inp, task_velocity(inp, python._alpha)
            )
            assert (status == OK) == (a.status is StepStatus.OK)
            if a.status is StepStatus.OK:
                assert python.last is not None
                worst = max(worst, float(np.max(np.abs(a.qd_ref - qd_ref))))
                assert kernel.memory[n + 1] == pytest.approx(python.last.scale, abs=1e-9)
                assert kernel.memory[n + 3] == float(python.last.feasible)
                scaled += python.last.scale < 1.0
                saturated += bool(python.last.saturated.any())
                np.testing.assert_array_equal(w, 1.0)
                np.testing.assert_array_equal(e_n, 0.0)
                qd = 0.7 * qd + 0.3 * a.qd_ref + 0.05 * rng.normal(size=n)
            q = np.clip(q + DT * qd, ROBOT.lower - 0.01, ROBOT.upper + 0.01)
    assert scaled > 0 and saturated > 0, (scaled, saturated)
    # LAPACK's SVD against the Jacobi one: rounding, through the box clips
    assert worst <= 1e-9, worst


def test_kernel_allocates_nothing():
    rng = np.random.default_rng(7)
    res = SnsResolver(ROBOT.lower, ROBOT.upper, VMAX, SnsSettings(null_gain=-10.0))
    spec = res.kernel_spec(ROBOT.n)
    n = ROBOT.n
    q = _edge_q(rng, 5e-3)
    inp = _input(q, np.zeros(n), rng, 2.0)
    args = (
        spec.params, np.zeros(spec.memory_size), workspace(n, 0), q, np.zeros(n),
        np.ascontiguousarray(inp.kin.jacobian), np.ascontiguousarray(inp.kin.axes),
        np.zeros(0), np.zeros((0, n)), np.ascontiguousarray(inp.e), DT,
        np.zeros(n), np.zeros(n), np.zeros(n),
    )  # fmt: skip
    assert allocations_per_call(spec.kernel, *args) == 0


def test_realtime_step_gives_the_python_controllers_torque():
    from selfmotion.sim.run import run_scenario

    sc = paper_scenario()
    log = run_scenario(sc, "sns", "dynamic").log
    steps = min(300, log.t.size)
    rc = RealtimeController(sc, "sns")
    rc.reset(sc.q0)
    ctrl = build_controller(sc, "sns")
    ctrl.reset()
    worst = 0.0
    for k in range(steps):
        t = float(log.t[k])
        x, xd = sc.trajectory(t)
        tau = rc.step(t, log.q[k], log.qd[k], x, xd).copy()
        out = ctrl.step(t, log.q[k], log.qd[k], x, xd, sc.dt)
        assert rc.status is out.status is Status.OK
        worst = max(worst, float(np.max(np.abs(tau - out.tau) / np.maximum(1.0, np.abs(out.tau)))))
    # the Jacobi SVD against LAPACK's and the chain's J against Pinocchio's (1e-16),
    # through the 1/dt of qdd_ref
    assert worst < 1e-7, f"tau differs by {worst:.2e} (relative)"
