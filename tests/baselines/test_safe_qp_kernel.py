"""safe_qp's compiled form (methods/safe_qp_kernel.py) against its Python form.

* the compiled box (joint_bounds.joint_box_into) is JointBounds.box, bit for
  bit, on random states at, inside and past the margin and the limits, with
  and without the rate window;
* the kernel (core.qp_dense) against the Python resolver (daqp through
  qpsolvers) on random sequences of states, without and with obstacle damper
  rows (every stage of solve_with_damper): the same status, the same stage,
  the same command to daqp's tolerance;
* the kernel allocates nothing; the real-time step and the Python controller
  give the same torques.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from selfmotion.control.build import build_controller
from selfmotion.control.realtime import RealtimeController
from selfmotion.core.status import Status
from selfmotion.core.workspace import workspace
from selfmotion.methods.base import ResolverInput, StepStatus
from selfmotion.methods.joint_bounds import BoundSettings, JointBounds, joint_box_into
from selfmotion.methods.obstacle_constraint import ClearanceRows
from selfmotion.methods.safe_qp import COMPILED_SOLVER, SafeQpResolver, SafeQpSettings
from selfmotion.methods.safe_qp_kernel import safe_qp_scratch
from selfmotion.robot.limits import velocity_limits
from selfmotion.robot.wam import wam7
from selfmotion.scenarios.paper import paper_scenario
from selfmotion.subtasks.base import SubtaskValues
from tests.alloc import allocations_per_call

DT = 1e-3
ROBOT = wam7()
VMAX = velocity_limits(ROBOT.model.velocityLimit)


def _edge_q(rng: np.random.Generator, margin: float) -> np.ndarray:
    """Joints inside the range, some at / near / past the margin or the limit."""
    lo, hi = ROBOT.lower, ROBOT.upper
    q = lo + (hi - lo) * rng.uniform(0.05, 0.95, size=ROBOT.n)
    offsets = [0.0, 1e-7, -1e-7, 0.5 * margin, margin, 2 * margin, -1e-4, -0.05]
    for i in rng.choice(ROBOT.n, size=int(rng.integers(0, 4)), replace=False):
        off = offsets[rng.integers(len(offsets))]
        q[i] = hi[i] - margin + off if rng.random() < 0.5 else lo[i] + margin - off
    return q


@settings(max_examples=300, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    margin=st.sampled_from([0.0, 1e-3, 5e-3, 0.02]),
    accel=st.sampled_from([1.0, 10.0, 50.0]),
    rate_limit=st.booleans(),
    rate=st.sampled_from([None, 2.0, 100.0]),
    dt=st.sampled_from([1e-3, 2e-3, 1e-2]),
)
def test_compiled_box_is_joint_bounds_box_bit_for_bit(seed, margin, accel, rate_limit, rate, dt):
    rng = np.random.default_rng(seed)
    bs = BoundSettings(margin=margin, accel_max=accel, rate_limit=rate_limit, rate_accel=rate)
    jb = JointBounds(ROBOT.lower, ROBOT.upper, VMAX, bs)
    q = _edge_q(rng, margin)
    previous = rng.normal(size=ROBOT.n) * rng.choice([0.01, 0.3, 3.0])
    lb_ref, ub_ref = jb.box(q, dt, previous)
    lb, ub = np.empty(ROBOT.n), np.empty(ROBOT.n)
    joint_box_into(
        q,
        jb.lower,
        jb.upper,
        jb.velocity_limit,
        margin,
        accel,
        dt,
        rate_limit,
        bs.rate,
        previous,
        lb,
        ub,
    )
    np.testing.assert_array_equal(lb, lb_ref)
    np.testing.assert_array_equal(ub, ub_ref)


def _input(q, qd, rng, subtasks: SubtaskValues, task: float = 0.05) -> ResolverInput:
    kin = ROBOT.kinematics(q)
    x_d = kin.x + task * rng.normal(size=3)
    return ResolverInput(
        t=0.0,
        q=q,
        qd=qd,
        kin=kin,
        x_d=x_d,
        xd_d=0.2 * rng.normal(size=3),
        e=x_d - kin.x,
        subtasks=subtasks,
        dt=DT,
    )


def _pair(rows: ClearanceRows | None = None) -> tuple[SafeQpResolver, SafeQpResolver]:
    python = SafeQpResolver(ROBOT.lower, ROBOT.upper, VMAX)
    compiled = SafeQpResolver(
        ROBOT.lower, ROBOT.upper, VMAX, SafeQpSettings(solver=COMPILED_SOLVER)
    )
    for r in (python, compiled):
        r.use_clearance(rows)
    return python, compiled


def _obstacle_values(rng: np.random.Generator, k: int, extra: int) -> SubtaskValues:
    """``extra`` unrelated rows, then k clearance rows with d = beta (L = 1) around d_i."""
    beta = np.concatenate([rng.uniform(0.1, 1.0, extra), rng.uniform(-0.02, 0.2, k)])
    grad = rng.normal(size=(extra + k, ROBOT.n)) * 0.3
    return SubtaskValues(beta, grad)


def _run_pair(python, compiled, rng, steps: int, values) -> tuple[int, float, set[str]]:
    """Step both resolvers through one random sequence; (steps compared, largest
    difference in qd_ref, the damper stages seen)."""
    python.reset()
    compiled.reset()
    q = _edge_q(rng, 5e-3)
    qd = 0.3 * rng.normal(size=ROBOT.n)
    worst = 0.0
    stages: set[str] = set()
    for _ in range(steps):
        sub = values(rng)
        inp = _input(q, qd, rng, sub)
        a = python.resolve(inp)
        b = compiled.resolve(inp)
        assert a.status is b.status, (a.message, b.message)
        assert python.last_stage == compiled.last_stage
        stages.add(python.last_stage)
        if a.status is StepStatus.OK:
            worst = max(worst, float(np.max(np.abs(a.qd_ref - b.qd_ref))))
            np.testing.assert_array_equal(b.w, 1.0)
            # follow the command with some lag, and a kick now and then
            qd = 0.7 * qd + 0.3 * a.qd_ref + 0.05 * rng.normal(size=ROBOT.n)
        q = np.clip(q + DT * qd, ROBOT.lower - 0.01, ROBOT.upper + 0.01)
    return steps, worst, stages


def test_kernel_matches_the_python_form_on_random_state_sequences():
    rng = np.random.default_rng(221)
    python, compiled = _pair()
    empty = SubtaskValues(np.zeros(0), np.zeros((0, ROBOT.n)))
    worst = 0.0
    for _ in range(40):
        _, w, _ = _run_pair(python, compiled, rng, 25, lambda r: empty)
        worst = max(worst, w)
    # measured 1.8e-10 (daqp stops at its tolerances; qp_dense at rounding)
    assert worst <= 1e-8, worst


def test_kernel_matches_the_python_form_with_damper_rows():
    """Rows near / past d_s with steep gradients: all three stages of solve_with_damper."""
    rng = np.random.default_rng(222)
    k, extra = 6, 3
    rows = ClearanceRows(extra, extra + k, 0.0, 1.0, tuple(f"d{i}" for i in range(k)))
    python, compiled = _pair(rows)
    worst = 0.0
    seen: set[str] = set()
    for _ in range(40):
        _, w, stages = _run_pair(python, compiled, rng, 15, lambda r: _obstacle_values(r, k, extra))
        worst = max(worst, w)
        seen |= stages
    assert {"exact", "clipped", "slack"} <= seen, seen
    assert worst <= 1e-8, worst


def test_kernel_allocates_nothing():
    rng = np.random.default_rng(3)
    k, extra = 4, 2
    rows = ClearanceRows(extra, extra + k, 0.0, 1.0, tuple("abcd"))
    _, compiled = _pair(rows)
    spec = compiled.kernel_spec(ROBOT.n)
    q = _edge_q(rng, 5e-3)
    sub = _obstacle_values(rng, k, extra)
    inp = _input(q, np.zeros(ROBOT.n), rng, sub)
    ws = workspace(ROBOT.n, sub.beta.size)
    assert ws.size >= safe_qp_scratch(ROBOT.n, k)
    n = ROBOT.n
    args = (
        spec.params,
        np.zeros(spec.memory_size),
        ws,
        q,
        np.zeros(n),
        np.ascontiguousarray(inp.kin.jacobian),
        np.ascontiguousarray(inp.kin.axes),
        sub.beta,
        np.ascontiguousarray(sub.gradient),
        np.ascontiguousarray(inp.e),
        DT,
        np.zeros(n),
        np.zeros(n),
        np.zeros(n),
    )
    assert allocations_per_call(spec.kernel, *args) == 0


@pytest.fixture(scope="module")
def paper_states() -> tuple[np.ndarray, ...]:
    """300 states of safe_qp's own run on the paper's scenario (Python loop, daqp)."""
    from selfmotion.sim.run import run_scenario

    sc = paper_scenario()
    log = run_scenario(sc, "safe_qp", "dynamic").log
    steps = min(300, log.t.size)
    xs = np.array([sc.trajectory(float(t))[0] for t in log.t[:steps]])
    xds = np.array([sc.trajectory(float(t))[1] for t in log.t[:steps]])
    return log.t[:steps], log.q[:steps], log.qd[:steps], xs, xds


@pytest.mark.parametrize("solver", [COMPILED_SOLVER, "daqp"])
def test_realtime_step_gives_the_python_controllers_torque(solver, paper_states):
    ts, qs, qds, xs, xds = paper_states
    sc = paper_scenario()
    rc = RealtimeController(sc, "safe_qp")
    rc.reset(sc.q0)
    ctrl = build_controller(sc, "safe_qp")
    if solver != "daqp":
        ctrl.resolver = SafeQpResolver(  # type: ignore[misc]
            sc.robot.lower,
            sc.robot.upper,
            VMAX,
            SafeQpSettings(alpha=ctrl.resolver.settings.alpha, solver=solver),  # type: ignore[attr-defined]
        )
    ctrl.reset()
    worst = 0.0
    for k in range(ts.size):
        tau = rc.step(ts[k], qs[k], qds[k], xs[k], xds[k]).copy()
        out = ctrl.step(ts[k], qs[k], qds[k], xs[k], xds[k], sc.dt)
        assert rc.status is out.status is Status.OK
        worst = max(worst, float(np.max(np.abs(tau - out.tau) / np.maximum(1.0, np.abs(out.tau)))))
    # The kernel on both paths: only the chain's J against Pinocchio's (1e-16, times
    # cond(H) ~ 1e6 and 1/dt in qdd_ref, as for qp; measured 1.2e-8). daqp: its
    # stopping tolerances on qd_ref, through the 1/dt of qdd_ref (measured 1.0e-7).
    tol = 1e-7 if solver == COMPILED_SOLVER else 1e-6
    assert worst < tol, f"tau differs by {worst:.2e} (relative)"


def test_a_short_scratch_is_refused_not_overrun():
    _, compiled = _pair()
    spec = compiled.kernel_spec(ROBOT.n)
    n = ROBOT.n
    kin = ROBOT.kinematics(ROBOT.lower + 0.5 * (ROBOT.upper - ROBOT.lower))
    ws = np.zeros(safe_qp_scratch(n, 0) // 4)
    qd_ref = np.ones(n)
    status = spec.kernel(
        spec.params,
        np.zeros(spec.memory_size),
        ws,
        ROBOT.lower + 0.5 * (ROBOT.upper - ROBOT.lower),
        np.zeros(n),
        np.ascontiguousarray(kin.jacobian),
        np.ascontiguousarray(kin.axes),
        np.zeros(0),
        np.zeros((0, n)),
        np.zeros(3),
        DT,
        qd_ref,
        np.zeros(n),
        np.zeros(n),
    )
    assert status == int(Status.SINGULAR) and not np.any(qd_ref)
