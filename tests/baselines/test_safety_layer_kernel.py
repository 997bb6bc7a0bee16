"""The safety layer's compiled form (methods/safety_layer_kernel.py) against its Python form.

* the layer kernels (resolve_safe_wln, resolve_safe_apf: the inner kernel, then
  the box and the QP on core.qp_dense) against SafeResolver with daqp on random
  sequences of states, without and with obstacle damper rows (every stage of
  solve_with_damper): the same status, the same stage, the same command to
  daqp's tolerance, and bit for bit the inner's command where the layer is the
  identity;
* the kernels allocate nothing; the real-time step and the Python controller
  give the same torques on safe_wln's and safe_proposed's paper runs.
"""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.control.build import build_controller, paper_subtasks
from selfmotion.control.realtime import RealtimeController
from selfmotion.core.status import Status
from selfmotion.core.workspace import workspace
from selfmotion.methods.apf import apf_resolver
from selfmotion.methods.base import Resolver, ResolverInput, StepStatus
from selfmotion.methods.joint_bounds import BoundSettings
from selfmotion.methods.obstacle_constraint import ClearanceRows
from selfmotion.methods.options import ControllerOptions
from selfmotion.methods.safety_layer import COMPILED_SOLVER, SafeResolver, SafetyLayerSettings
from selfmotion.methods.safety_layer_kernel import (
    layer_scratch,
    resolve_safe_apf,
    resolve_safe_wln,
)
from selfmotion.methods.wln import WlnResolver
from selfmotion.robot.limits import velocity_limits
from selfmotion.scenarios.paper import paper_scenario
from selfmotion.subtasks.base import SubtaskValues, evaluate_subtasks
from tests.alloc import allocations_per_call

DT = 1e-3
SC = paper_scenario()
ROBOT = SC.robot
VMAX = velocity_limits(ROBOT.model.velocityLimit)
SUBTASKS = paper_subtasks(SC)


def _inner(kind: str) -> Resolver:
    if kind == "wln":
        return WlnResolver(ROBOT.lower, ROBOT.upper)
    return apf_resolver(SC, "proposed", ControllerOptions())


def _pair(
    kind: str, rows: ClearanceRows | None = None, bounds: BoundSettings | None = None
) -> tuple[SafeResolver, SafeResolver]:
    b = bounds or BoundSettings()
    python = SafeResolver(
        _inner(kind), ROBOT.lower, ROBOT.upper, SafetyLayerSettings(bounds=b), VMAX
    )
    compiled = SafeResolver(
        _inner(kind),
        ROBOT.lower,
        ROBOT.upper,
        SafetyLayerSettings(bounds=b, solver=COMPILED_SOLVER),
        VMAX,
    )
    for r in (python, compiled):
        r.use_clearance(rows)
    return python, compiled


def _edge_q(rng: np.random.Generator, margin: float = 5e-3) -> np.ndarray:
    """Joints inside the range, some at / near / past the margin or the limit."""
    lo, hi = ROBOT.lower, ROBOT.upper
    q = lo + (hi - lo) * rng.uniform(0.05, 0.95, size=ROBOT.n)
    offsets = [0.0, 1e-7, -1e-7, 0.5 * margin, margin, 2 * margin, -1e-4]
    for i in rng.choice(ROBOT.n, size=int(rng.integers(0, 4)), replace=False):
        off = offsets[rng.integers(len(offsets))]
        q[i] = hi[i] - margin + off if rng.random() < 0.5 else lo[i] + margin - off
    return q


def _values(q: np.ndarray, kin, rng: np.random.Generator, k: int) -> SubtaskValues:
    """The paper's subtasks at q, then k clearance rows with d = beta (L = 1) around d_i."""
    paper = evaluate_subtasks(SUBTASKS, q, kin)
    if k == 0:
        return paper
    beta = np.concatenate([paper.beta, rng.uniform(-0.02, 0.2, k)])
    grad = np.vstack([paper.gradient, 0.3 * rng.normal(size=(k, ROBOT.n))])
    return SubtaskValues(beta, grad)


def _input(q, qd, rng, k: int, task: float, speed: float = 0.3) -> ResolverInput:
    kin = ROBOT.kinematics(q)
    x_d = kin.x + task * rng.normal(size=3)
    return ResolverInput(
        t=0.0,
        q=q,
        qd=qd,
        kin=kin,
        x_d=x_d,
        xd_d=speed * rng.normal(size=3),
        e=x_d - kin.x,
        subtasks=_values(q, kin, rng, k),
        dt=DT,
    )


def _run_pair(python, compiled, rng, steps: int, k: int) -> tuple[float, set[str], int, int]:
    """Step both layers through one random sequence; (largest difference in qd_ref,
    the damper stages seen, steps where the layer was the identity, steps compared)."""
    python.reset()
    compiled.reset()
    q = _edge_q(rng)
    qd = 0.3 * rng.normal(size=ROBOT.n)
    worst = 0.0
    stages: set[str] = set()
    identity = 0
    compared = 0
    task = float(rng.choice([0.002, 0.05, 0.3]))
    for _ in range(steps):
        inp = _input(q, qd, rng, k, task)
        python.last_stage = compiled.last_stage = ""
        a = python.resolve(inp)
        b = compiled.resolve(inp)
        assert a.status is b.status, (a.message, b.message)
        assert python.last_stage == compiled.last_stage
        stages.add(python.last_stage)
        if a.status is StepStatus.OK:
            compared += 1
            worst = max(worst, float(np.max(np.abs(a.qd_ref - b.qd_ref))))
            np.testing.assert_allclose(b.w, a.w, rtol=1e-9)  # APF: loop vs BLAS products
            if compiled.memory[ROBOT.n + 2] == 0.0:  # no QP solved: the layer was the identity
                identity += 1
            qd = 0.7 * qd + 0.3 * a.qd_ref + 0.05 * rng.normal(size=ROBOT.n)
        q = np.clip(q + DT * qd, ROBOT.lower - 0.01, ROBOT.upper + 0.01)
    return worst, stages, identity, compared


@pytest.mark.parametrize("kind", ["wln", "proposed"])
def test_layer_kernel_matches_the_python_form_on_random_state_sequences(kind):
    rng = np.random.default_rng(2201)
    python, compiled = _pair(kind)
    worst = 0.0
    identity = compared = 0
    for _ in range(30):
        w, _, i, c = _run_pair(python, compiled, rng, 20, 0)
        worst = max(worst, w)
        identity += i
        compared += c
    assert compared > 400, compared
    # daqp stops at its tolerances, qp_dense at rounding (safe_qp's kernel: 1.8e-10)
    assert worst <= 1e-8, worst


@pytest.mark.parametrize("kind", ["wln", "proposed"])
def test_layer_kernel_matches_the_python_form_with_damper_rows(kind):
    rng = np.random.default_rng(2202)
    k = 6
    start = sum(s.size for s in SUBTASKS)
    rows = ClearanceRows(start, start + k, 0.0, 1.0, tuple(f"d{i}" for i in range(k)))
    python, compiled = _pair(kind, rows)
    worst = 0.0
    seen: set[str] = set()
    for _ in range(40):
        w, stages, _, _ = _run_pair(python, compiled, rng, 15, k)
        worst = max(worst, w)
        seen |= stages
    assert {"exact", "clipped", "slack"} <= seen, seen
    assert worst <= 1e-8, worst


def test_the_identity_step_is_the_inner_command_bit_for_bit():
    """Inside the box the layer returns the inner kernel's qd_ref unchanged (WLN: the
    Python inner runs the same kernel, so the two layers agree bit for bit)."""
    rng = np.random.default_rng(2203)
    # no rate window (it rarely holds the inner's command) and a slow task
    python, compiled = _pair("wln", bounds=BoundSettings(rate_limit=False))
    seen = 0
    for _ in range(50):
        q = ROBOT.lower + (ROBOT.upper - ROBOT.lower) * rng.uniform(0.3, 0.7, size=ROBOT.n)
        python.reset()
        compiled.reset()
        inp = _input(q, np.zeros(ROBOT.n), rng, 0, 1e-3, speed=0.02)
        a, b = python.resolve(inp), compiled.resolve(inp)
        if compiled.memory[ROBOT.n + 2] == 0.0:  # no QP solved
            np.testing.assert_array_equal(a.qd_ref, b.qd_ref)
            seen += 1
    assert seen > 10


@pytest.mark.parametrize("kind", ["wln", "proposed"])
def test_layer_kernel_allocates_nothing(kind):
    rng = np.random.default_rng(5)
    k = 4
    start = sum(s.size for s in SUBTASKS)
    rows = ClearanceRows(start, start + k, 0.0, 1.0, tuple("abcd"))
    _, compiled = _pair(kind, rows)
    spec = compiled.kernel_spec(ROBOT.n)
    assert spec is not None
    assert spec.kernel is (resolve_safe_wln if kind == "wln" else resolve_safe_apf)
    q = _edge_q(rng)
    inp = _input(q, np.zeros(ROBOT.n), rng, k, 0.3)
    sub = inp.subtasks
    ws = workspace(ROBOT.n, sub.beta.size)
    assert ws.size >= layer_scratch(ROBOT.n, k)
    n = ROBOT.n
    args = (
        spec.params,
        np.zeros(spec.memory_size),
        ws,
        q,
        np.zeros(n),
        np.ascontiguousarray(inp.kin.jacobian),
        np.ascontiguousarray(inp.kin.axes),
        np.ascontiguousarray(sub.beta),
        np.ascontiguousarray(sub.gradient),
        np.ascontiguousarray(inp.e),
        DT,
        np.zeros(n),
        np.zeros(n),
        np.zeros(n),
    )
    assert allocations_per_call(spec.kernel, *args) == 0


def test_an_inner_without_a_layer_kernel_has_no_compiled_form():
    from selfmotion.methods.dls import DlsResolver

    layer = SafeResolver(DlsResolver(), ROBOT.lower, ROBOT.upper)
    assert layer.kernel_spec(ROBOT.n) is None


@pytest.mark.parametrize("method", ["safe_wln", "safe_proposed"])
def test_realtime_step_gives_the_python_controllers_torque(method):
    """The real-time step against the Python controller (the layer kernel on the Python
    path too), on the states of the method's own paper run."""
    from selfmotion.sim.run import run_scenario

    log = run_scenario(SC, method, "dynamic").log
    steps = min(300, log.t.size)
    rc = RealtimeController(SC, method)
    rc.reset(SC.q0)
    ctrl = build_controller(SC, method)
    inner = ctrl.resolver.inner  # type: ignore[attr-defined]
    ctrl.resolver = SafeResolver(  # type: ignore[misc]
        inner, ROBOT.lower, ROBOT.upper, SafetyLayerSettings(solver=COMPILED_SOLVER), VMAX
    )
    ctrl.reset()
    worst = 0.0
    for k in range(steps):
        t = float(log.t[k])
        x, xd = SC.trajectory(t)
        tau = rc.step(t, log.q[k], log.qd[k], x, xd).copy()
        out = ctrl.step(t, log.q[k], log.qd[k], x, xd, SC.dt)
        assert rc.status is out.status is Status.OK
        worst = max(worst, float(np.max(np.abs(tau - out.tau) / np.maximum(1.0, np.abs(out.tau)))))
    # the same kernel on both paths: only the chain's J against Pinocchio's (1e-16,
    # through cond(H) and the 1/dt of qdd_ref, as for safe_qp: 1.2e-8 there)
    assert worst < 1e-7, f"tau differs by {worst:.2e} (relative)"
