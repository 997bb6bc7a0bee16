"""torque_qp on the compiled path (methods/torque_qp_kernel.py, control/torque_map.py).

* the kernel against the Python form (daqp) on random state sequences, given the
  same torque map: the same status and stage at every step (exact, clipped,
  free_rate, slack all reached), the command to the solvers' tolerances;
* the map the compiled step forms (n + 1 passes of the recursive dynamics)
  against control.torque_map.torque_map (Pinocchio's M, Vm, G);
* the real-time step's torque against the Python controller's, with the kernel
  and with daqp on the Python side;
* no allocation in the kernel nor in the real-time step; the kernel's scratch is
  exactly torque_qp_scratch;
* a compiled-loop run on a Panda scenario where safe_qp exceeds the effort limit
  keeps every limit.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from selfmotion.bench.robots import load_robot
from selfmotion.bench.scenarios import benchmark_scenario
from selfmotion.bench.single_run import run_single
from selfmotion.control.build import build_controller
from selfmotion.control.realtime import RealtimeController
from selfmotion.control.step import frames_offset
from selfmotion.control.torque_map import torque_map
from selfmotion.core.status import Status
from selfmotion.methods.base import ResolverInput, StepStatus
from selfmotion.methods.kernel import torque_map_size
from selfmotion.methods.obstacle_constraint import ClearanceRows
from selfmotion.methods.safe_qp import COMPILED_SOLVER, SafeQpSettings
from selfmotion.methods.torque_qp import TorqueQpResolver, TorqueQpSettings, _map_head
from selfmotion.methods.torque_qp_kernel import torque_qp_scratch
from selfmotion.robot.chain_kinematics import chain_workspace_size
from selfmotion.robot.limits import arm_limits, velocity_limits
from selfmotion.scenarios.generate import GeneratorSettings
from selfmotion.subtasks.base import SubtaskValues
from tests.alloc import allocations_per_call

ROBOT = load_robot("panda", None, None)
VMAX = velocity_limits(ROBOT.model.velocityLimit)
DT = 1e-3
GAIN = np.full(ROBOT.n, 40.0)


def _pair(scale: float, rows: ClearanceRows | None = None) -> tuple[TorqueQpResolver, ...]:
    """(daqp form, kernel form) with the Panda's effort limits times ``scale``."""
    lim = arm_limits(ROBOT)
    lim = replace(lim, effort=np.asarray(lim.effort) * scale)
    out = []
    for solver in ("daqp", COMPILED_SOLVER):
        settings = TorqueQpSettings(qp=SafeQpSettings(solver=solver))
        r = TorqueQpResolver(ROBOT.lower, ROBOT.upper, VMAX, lim, settings)
        r.use_clearance(rows)
        out.append(r)
    return tuple(out)


def _state(rng: np.random.Generator) -> np.ndarray:
    """q inside the limits, some joints at or past the box's margin."""
    q = ROBOT.lower + rng.uniform(0.05, 0.95, ROBOT.n) * (ROBOT.upper - ROBOT.lower)
    edge = rng.random(ROBOT.n) < 0.3
    side = np.where(rng.random(ROBOT.n) < 0.5, ROBOT.lower + 0.05, ROBOT.upper - 0.05)
    return np.where(edge, side, q)


def _obstacles(rng: np.random.Generator, k: int, extra: int) -> SubtaskValues:
    beta = np.concatenate([rng.uniform(0.1, 1.0, extra), rng.uniform(-0.02, 0.2, k)])
    return SubtaskValues(beta, rng.normal(size=(extra + k, ROBOT.n)) * 0.3)


def _run(python, compiled, rng, steps, values, midpoint, feedforward):  # type: ignore[no-untyped-def]
    """Both forms through one random sequence on the same maps; (largest qd_ref
    difference rad/s, largest torque difference as a share of the limit, stages)."""
    python.reset()
    compiled.reset()
    q = _state(rng)
    qd = 0.3 * rng.normal(size=ROBOT.n)
    hold = np.zeros(ROBOT.n + 1)  # the controller's [previous qd_ref | flag]
    worst = worst_tau = 0.0
    stages: set[str] = set()
    effort = np.asarray(python.limits.effort)
    for _ in range(steps):
        kin = ROBOT.kinematics(q)
        e = 0.05 * rng.normal(size=3)
        sub = values(rng)
        tmap = torque_map(ROBOT, q, qd, kin.jacobian, e, GAIN, hold, DT, midpoint, feedforward)
        inp = ResolverInput(
            t=0.0, q=q, qd=qd, kin=kin, x_d=kin.x + e, xd_d=0.3 * rng.normal(size=3), e=e,
            subtasks=sub, dt=DT, torque=tmap,
        )  # fmt: skip
        a = python.resolve(inp)
        b = compiled.resolve(inp)
        assert a.status is b.status, (a.message, b.message)
        assert python.last_stage == compiled.last_stage, (python.last_stage, compiled.last_stage)
        assert a.message == b.message
        stages.add(python.last_stage)
        if a.status is StepStatus.OK:
            worst = max(worst, float(np.max(np.abs(a.qd_ref - b.qd_ref))))
            dtau = tmap.a @ (a.qd_ref - b.qd_ref)
            worst_tau = max(worst_tau, float(np.max(np.abs(dtau) / effort)))
            hold[: ROBOT.n] = a.qd_ref
            hold[ROBOT.n] = 1.0
            qd = 0.7 * qd + 0.3 * a.qd_ref + 0.05 * rng.normal(size=ROBOT.n)
        q = np.clip(q + DT * qd, ROBOT.lower - 0.01, ROBOT.upper + 0.01)
    return worst, worst_tau, stages


@pytest.mark.parametrize(("midpoint", "feedforward"), [(True, True), (False, False)])
def test_kernel_matches_the_python_form_on_random_state_sequences(midpoint, feedforward):
    """Effort limits at 1, 0.3 and 0.1 of the URDF's: exact, free_rate and slack steps."""
    rng = np.random.default_rng(2201)
    empty = SubtaskValues(np.zeros(0), np.zeros((0, ROBOT.n)))
    worst = worst_tau = 0.0
    seen: set[str] = set()
    for scale in (1.0, 0.3, 0.1):
        python, compiled = _pair(scale)
        for _ in range(12):
            w, wt, st = _run(python, compiled, rng, 20, lambda r: empty, midpoint, feedforward)
            worst, worst_tau, seen = max(worst, w), max(worst_tau, wt), seen | st
    assert {"exact", "free_rate", "slack"} <= seen, seen
    # daqp stops at its own tolerances (primal 1e-6 on the rows, which are shares of a
    # limit), qp_dense at rounding (docs/torque_qp.md, "Compiled form"; measured below)
    assert worst <= 1e-6, worst
    assert worst_tau <= 1e-6, worst_tau


def test_kernel_matches_the_python_form_with_damper_rows():
    """Damper rows near / past d_s with steep gradients, beside the torque rows."""
    rng = np.random.default_rng(2202)
    k, extra = 5, 3
    rows = ClearanceRows(extra, extra + k, 0.0, 1.0, tuple(f"d{i}" for i in range(k)))
    worst = 0.0
    seen: set[str] = set()
    for scale in (1.0, 0.1):
        python, compiled = _pair(scale, rows)
        for _ in range(12):
            w, _wt, st = _run(python, compiled, rng, 15, lambda r: _obstacles(r, k, extra),
                              True, True)  # fmt: skip
            worst, seen = max(worst, w), seen | st
    assert {"exact", "clipped", "slack"} <= seen, seen
    assert worst <= 1e-6, worst


def _kernel_args(compiled: TorqueQpResolver, ws: np.ndarray) -> tuple[object, ...]:
    rng = np.random.default_rng(5)
    q = _state(rng)
    qd = 0.2 * rng.normal(size=ROBOT.n)
    kin = ROBOT.kinematics(q)
    hold = np.concatenate([0.1 * rng.normal(size=ROBOT.n), [1.0]])
    tmap = torque_map(ROBOT, q, qd, kin.jacobian, np.zeros(3), GAIN, hold, DT, True, True)
    ws[: torque_map_size(ROBOT.n)] = _map_head(tmap)
    spec = compiled.kernel_spec(ROBOT.n)
    n = ROBOT.n
    return (
        spec.params, np.zeros(spec.memory_size), ws, q, qd, np.ascontiguousarray(kin.jacobian),
        np.ascontiguousarray(kin.axes), np.zeros(0), np.zeros((0, n)), 0.1 * np.ones(3), DT,
        np.zeros(n), np.zeros(n), np.zeros(n),
    )  # fmt: skip


def test_only_a_kernel_that_takes_the_map_gets_the_map_stage():
    """The spec's r flag (control.dispatch): on for torque_qp, off for every other method,
    whose step then has no map stage (its r0 implementation is empty)."""
    from selfmotion.control.dispatch import parse_spec
    from selfmotion.control.pack import pack_controller

    sc = benchmark_scenario(ROBOT, 0, 62, GeneratorSettings(t_final=0.2))
    for method in ("torque_qp", "safe_qp", "proposed", "qp"):
        packed = pack_controller(build_controller(sc, method))
        assert not isinstance(packed, str), packed
        assert parse_spec(packed.spec()).torque_map is (method == "torque_qp"), method


def test_kernel_allocates_nothing():
    _, compiled = _pair(0.3)
    spec = compiled.kernel_spec(ROBOT.n)
    args = _kernel_args(compiled, np.zeros(spec.scratch))
    assert allocations_per_call(spec.kernel, *args) == 0


def test_the_scratch_it_declares_is_the_scratch_it_needs():
    """torque_qp_scratch is what the kernel checks: that many entries run, one fewer is
    refused (SOLVER_FAILED, qd_ref = 0), never overrun."""
    _, compiled = _pair(1.0)
    spec = compiled.kernel_spec(ROBOT.n)
    assert spec.scratch == torque_qp_scratch(ROBOT.n, ROBOT.n, 0) and spec.torque_map
    args = _kernel_args(compiled, np.zeros(spec.scratch))
    assert spec.kernel(*args) == int(Status.OK)
    short = _kernel_args(compiled, np.zeros(spec.scratch - 1))
    assert spec.kernel(*short) == int(Status.SOLVER_FAILED)
    assert not np.any(short[11])


@pytest.fixture(scope="module")
def panda_run() -> tuple[object, tuple[np.ndarray, ...]]:
    """Scenario 62 of Panda seed 0 (safe_qp exceeds the effort limit there) and 300
    states of torque_qp's own Python-loop run on it."""
    from selfmotion.sim.run import run_scenario

    sc = benchmark_scenario(ROBOT, 0, 62, GeneratorSettings(t_final=0.4))
    log = run_scenario(sc, "torque_qp", "dynamic").log
    steps = min(300, log.t.size)
    xs = np.array([sc.trajectory(float(t))[0] for t in log.t[:steps]])
    xds = np.array([sc.trajectory(float(t))[1] for t in log.t[:steps]])
    return sc, (log.t[:steps], log.q[:steps], log.qd[:steps], xs, xds)


def _python_controller(sc, solver):  # type: ignore[no-untyped-def]
    ctrl = build_controller(sc, "torque_qp")
    old = ctrl.resolver
    settings = TorqueQpSettings(qp=replace(old.settings.qp, solver=solver))
    ctrl.resolver = TorqueQpResolver(sc.robot.lower, sc.robot.upper, old.bounds.velocity_limit,
                                     old.limits, settings)  # fmt: skip
    ctrl.reset()
    return ctrl


def test_the_compiled_map_is_the_python_map(panda_run):
    """The map at the head of the kernel's scratch after a real-time step equals
    torque_map's (Pinocchio) at that state and the step's previous reference."""
    sc, (ts, qs, qds, xs, xds) = panda_run
    rc = RealtimeController(sc, "torque_qp")
    rc.reset(sc.q0)
    n, nb = rc.n, rc.n_beta
    o = frames_offset(n, nb) + chain_workspace_size(n)
    model = rc.controller.model
    worst_a = worst_b = 0.0
    for k in range(0, ts.size, 7):
        hold = rc._mem[: n + 1].copy()
        rc.step(ts[k], qs[k], qds[k], xs[k], xds[k])
        assert rc.status is Status.OK
        got = rc._ws[o : o + torque_map_size(n)]
        kin = model.kinematics(qs[k])
        ref = torque_map(model, qs[k], qds[k], kin.jacobian, xs[k] - kin.x, rc.controller.gain,
                         hold, sc.dt, True, True)  # fmt: skip
        assert got[0] == 1.0 and got[1] == ref.hold_gain
        a = got[2 : 2 + n * n].reshape(n, n)
        b = got[2 + n * n : 2 + n * n + n]
        worst_a = max(worst_a, float(np.max(np.abs(a - ref.a)) / np.max(np.abs(ref.a))))
        worst_b = max(worst_b, float(np.max(np.abs(b - ref.b)) / max(1.0, np.max(np.abs(ref.b)))))
        assert ref.hold_offset is not None
        np.testing.assert_allclose(got[2 + n * n + n :], ref.hold_offset, rtol=0, atol=1e-15)
    # the recursion against Pinocchio's matrices: round-off only
    assert worst_a < 1e-12 and worst_b < 1e-12, (worst_a, worst_b)


@pytest.mark.parametrize("solver", [COMPILED_SOLVER, "daqp"])
def test_realtime_step_gives_the_python_controllers_torque(solver, panda_run):
    sc, (ts, qs, qds, xs, xds) = panda_run
    rc = RealtimeController(sc, "torque_qp")
    rc.reset(sc.q0)
    ctrl = _python_controller(sc, solver)
    worst = 0.0
    for k in range(ts.size):
        tau = rc.step(ts[k], qs[k], qds[k], xs[k], xds[k]).copy()
        out = ctrl.step(ts[k], qs[k], qds[k], xs[k], xds[k], sc.dt)
        assert rc.status is out.status is Status.OK
        worst = max(worst, float(np.max(np.abs(tau - out.tau) / np.maximum(1.0, np.abs(out.tau)))))
    tol = 1e-7 if solver == COMPILED_SOLVER else 1e-5
    assert worst < tol, f"tau differs by {worst:.2e} (relative)"


def test_the_real_time_step_allocates_nothing(panda_run):
    """The step with the map stage (r1) and the kernel, called as rc.step calls it."""
    sc, (_ts, qs, qds, xs, xds) = panda_run
    rc = RealtimeController(sc, "torque_qp")
    args = (rc._buf, rc._ip_buf, qs[5], qds[5], xs[5], xds[5])
    assert allocations_per_call(rc._step_fn, *args) == 0


def test_kinematic_mode_is_safe_qps_step():
    """No torque in kinematic mode: the real-time torque_qp step is safe_qp's, bit for bit."""
    sc = benchmark_scenario(ROBOT, 0, 62, GeneratorSettings(t_final=0.2))
    a = RealtimeController(sc, "torque_qp", mode="kinematic")
    b = RealtimeController(sc, "safe_qp", mode="kinematic")
    rng = np.random.default_rng(7)
    for rc in (a, b):
        rc.reset(sc.q0)
    q = np.array(sc.q0, dtype=float)
    for k in range(50):
        qd = 0.1 * rng.normal(size=ROBOT.n)
        x, xd = sc.trajectory(k * sc.dt)
        ra = a.step(k * sc.dt, q, qd, np.asarray(x, float), np.asarray(xd, float)).copy()
        rb = b.step(k * sc.dt, q, qd, np.asarray(x, float), np.asarray(xd, float))
        assert a.status is b.status
        np.testing.assert_array_equal(ra, rb)
        q = q + sc.dt * ra


def test_a_compiled_loop_run_keeps_every_limit():
    """Scenario 62 of Panda seed 0, 4 s: safe_qp exceeds the effort limit there."""
    sc = benchmark_scenario(ROBOT, 0, 62, GeneratorSettings(t_final=4.0))
    row = run_single(sc, "torque_qp", "dynamic", 0.01, "compiled").row()
    assert row["loop"] == "compiled"
    assert row["success"] and row["limit_fault"] == ""
    assert row["torque_ratio"] <= 1.0 and row["velocity_ratio"] <= 1.0
    safe = run_single(sc, "safe_qp", "dynamic", 0.01, "compiled").row()
    assert safe["torque_ratio"] > 1.0  # the case is a real test


def test_a_pose_task_on_the_real_time_step():
    """The pose task's rows J_t, e_t in the map as in (41) (tasks.compiled): the real-time
    step (t1, r1) against the Python controller running the kernel, along a logged
    pose run of torque_qp on the WAM (its rows include the motor currents)."""
    from selfmotion.robot.wam import wam7
    from selfmotion.scenarios.generate import POSE_FAMILIES, generate_scenario
    from selfmotion.sim.run import run_scenario
    from selfmotion.tasks.pose import PoseTask

    base = generate_scenario(wam7(), 0, 1, GeneratorSettings(families=POSE_FAMILIES, t_final=0.2))
    sc = base.with_(task=PoseTask("pose"))
    log = run_scenario(sc, "torque_qp", mode="dynamic").log
    rc = RealtimeController(sc, "torque_qp")
    ctrl = _python_controller(sc, COMPILED_SOLVER)
    worst = 0.0
    for k in range(log.t.size - 1):
        x_d, xd_d = sc.trajectory(float(log.t[k]))
        tau = rc.step(float(log.t[k]), log.q[k].copy(), log.qd[k].copy(), x_d, xd_d).copy()
        ref = ctrl.step(float(log.t[k]), log.q[k], log.qd[k], x_d, xd_d, sc.dt)
        assert rc.status is Status.OK and ref.status is Status.OK
        worst = max(worst, float(np.max(np.abs(tau - ref.tau) / np.maximum(1.0, np.abs(ref.tau)))))
    assert worst < 1e-7, f"tau differs by {worst:.2e} (relative)"
