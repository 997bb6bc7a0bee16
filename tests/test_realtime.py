"""The real-time step (selfmotion.control.realtime): same torques as the Python controller,
no allocation, a status for every step."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from selfmotion.control.build import build_controller
from selfmotion.control.realtime import RealtimeController
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.status import Status
from selfmotion.methods.options import ControllerOptions
from selfmotion.scenarios.paper import paper_scenario
from selfmotion.sim.run import run_scenario
from tests.alloc import allocations_per_call

STEPS = 300


@pytest.fixture(scope="module")
def states() -> tuple[np.ndarray, ...]:
    """The first STEPS states of the paper's proposed run (Section 5.1's g)."""
    sc = paper_scenario()
    log = run_scenario(sc, "proposed", "dynamic", ControllerOptions(projection="sec51")).log
    xs = np.array([sc.trajectory(float(t))[0] for t in log.t[:STEPS]])
    xds = np.array([sc.trajectory(float(t))[1] for t in log.t[:STEPS]])
    return log.t[:STEPS], log.q[:STEPS], log.qd[:STEPS], xs, xds


COMPILED = (
    "conventional",
    "proposed",
    "proposed_sec51",
    "gradient_projection",
    "wln",
    "wln_nullspace",
    "dls",
    "task_priority",
    "qp",
)


@pytest.mark.parametrize("method", COMPILED)
def test_same_torque_as_task_space_controller(method: str, states: tuple[np.ndarray, ...]) -> None:
    ts, qs, qds, xs, xds = states
    sc = paper_scenario()
    rc = RealtimeController(sc, method)
    rc.reset(sc.q0)
    ctrl = build_controller(sc, method)
    ctrl.reset()
    worst = 0.0
    for k in range(STEPS):
        tau = rc.step(ts[k], qs[k], qds[k], xs[k], xds[k]).copy()
        out = ctrl.step(ts[k], qs[k], qds[k], xs[k], xds[k], sc.dt)
        assert rc.status is out.status
        worst = max(worst, float(np.max(np.abs(tau - out.tau) / np.maximum(1.0, np.abs(out.tau)))))
        np.testing.assert_allclose(rc.w, out.w, rtol=1e-9, atol=1e-12)
    # The QP's Hessian J^T J + 1e-6 I has condition ~1e6, so the 1e-16 that
    # Pinocchio's and the chain's J differ by moves its dq by ~1e-11 rad, and
    # qdd_ref = (qd_ref_k - qd_ref_k-1) / dt in (41) multiplies that by 1/dt.
    tol = 1e-7 if method == "qp" else 1e-9
    assert worst < tol, f"{method}: tau differs by {worst:.2e} (relative)"


def test_kinematic_mode_returns_the_velocity_command(states: tuple[np.ndarray, ...]) -> None:
    ts, qs, qds, xs, xds = states
    sc = paper_scenario()
    rc = RealtimeController(sc, "proposed", mode="kinematic")
    ctrl = build_controller(sc, "proposed")
    for k in range(50):
        qd_ref = rc.step(ts[k], qs[k], qds[k], xs[k], xds[k])
        ref = ctrl.reference(ts[k], qs[k], qds[k], xs[k], xds[k], sc.dt)
        np.testing.assert_allclose(qd_ref, ref.qd_cmd, rtol=1e-10, atol=1e-12)


@pytest.mark.slow
def test_step_allocates_nothing(states: tuple[np.ndarray, ...]) -> None:
    ts, qs, qds, xs, xds = states
    sc = paper_scenario()
    for method in ("conventional", "proposed", "wln", "qp", "task_priority", "dls"):
        rc = RealtimeController(sc, method)
        args = (rc._buf, rc._ip_buf, qs[5], qds[5], xs[5], xds[5])
        assert allocations_per_call(rc._step_fn, *args) == 0, method  # the step rc.step calls
    rc = RealtimeController(sc, "proposed")
    for k in range(100):  # warm
        rc.step(ts[k], qs[k], qds[k], xs[k], xds[k])
    tracemalloc.start()
    before = tracemalloc.take_snapshot()
    for k in range(100, STEPS):
        rc.step(ts[k], qs[k], qds[k], xs[k], xds[k])
    after = tracemalloc.take_snapshot()
    tracemalloc.stop()
    grown = sum(s.size_diff for s in after.compare_to(before, "filename") if s.size_diff > 0)
    assert grown < 2048, f"{grown} bytes of Python objects left behind by {STEPS - 100} steps"


def test_status_singular_and_invalid_without_exception() -> None:
    sc = paper_scenario()
    rc = RealtimeController(sc, "conventional")
    x_d, xd_d = sc.trajectory(0.0)
    # WAM fully stretched (q = 0): the position Jacobian loses rank
    tau = rc.step(0.0, np.zeros(7), np.zeros(7), x_d, xd_d)
    assert rc.status is Status.SINGULAR and "singular" in rc.message
    assert np.all(tau == 0.0)
    rc.step(0.0, np.full(7, np.nan), np.zeros(7), x_d, xd_d)
    assert rc.status is Status.INVALID_STATE
    rc.step(0.0, sc.q0, np.zeros(7), x_d, xd_d)
    assert rc.status is Status.OK and rc.message == ""


@pytest.mark.parametrize("method", ["conventional", "proposed", "wln"])
def test_overflowing_input_gives_a_status_not_a_nonfinite_torque(method: str) -> None:
    # finite inputs (qd = 1e308 rad/s), but so large that the torque law overflows (the kernels
    # divide and multiply without exceptions): the check on the output catches it
    sc = paper_scenario()
    rc = RealtimeController(sc, method)
    rc.reset(sc.q0)
    x_d, xd_d = sc.trajectory(0.0)
    tau = rc.step(0.0, sc.q0, np.full(7, 1e308), x_d, xd_d)
    assert rc.status is Status.NON_FINITE and "non-finite" in rc.message
    assert np.all(tau == 0.0)
    tau = rc.step(0.001, sc.q0, np.zeros(7), x_d, xd_d).copy()
    assert rc.status is Status.OK and np.all(np.isfinite(tau))
    # the memory was cleared: the next step is that of a controller just reset
    fresh = RealtimeController(sc, method)
    fresh.reset(sc.q0)
    np.testing.assert_array_equal(fresh.step(0.001, sc.q0, np.zeros(7), x_d, xd_d), tau)


def test_bad_input_is_a_clear_error() -> None:
    sc = paper_scenario()
    rc = RealtimeController(sc, "proposed")
    x_d, xd_d = sc.trajectory(0.0)
    with pytest.raises(SelfmotionError, match="length 7"):
        rc.step(0.0, np.zeros(6), np.zeros(7), x_d, xd_d)
    with pytest.raises(SelfmotionError, match="float64"):
        rc.step(0.0, np.zeros(7, dtype=np.int64), np.zeros(7), x_d, xd_d)
    with pytest.raises(SelfmotionError, match="unknown controller"):
        RealtimeController(sc, "nope")
    from selfmotion.methods import registry
    from selfmotion.methods.dls import DlsResolver
    from selfmotion.methods.safety_layer import SafeResolver

    # a Python-only method: the safety layer around an inner without a layer kernel
    registry.register(
        "python_only", lambda s: SafeResolver(DlsResolver(), s.robot.lower, s.robot.upper)
    )
    try:
        with pytest.raises(SelfmotionError, match="no compiled step for 'python_only'"):
            RealtimeController(sc, "python_only")
    finally:
        registry.unregister("python_only")
    with pytest.raises(SelfmotionError, match="mode"):
        RealtimeController(sc, "proposed", mode="torque")  # type: ignore[arg-type]
    with pytest.raises(SelfmotionError, match="q0"):
        rc.reset(np.zeros(3))
