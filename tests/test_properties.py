"""Property tests of the public API on random and adversarial input (hypothesis).

Each test feeds arrays that may have the wrong length, the wrong type, NaN,
infinities or huge entries, and asserts that the call either returns a finite
result with a property that could fail (a symmetric positive-definite mass
matrix, J J_w+ = I, a completed run of the right length, ...) or raises
SelfmotionError: never another exception. Examples are few (the whole file
runs in a few seconds once numba's cache is warm); the seeds are derandomised
so a failure reproduces.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from selfmotion.control.realtime import RealtimeController
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.pinv import weighted_pinv
from selfmotion.core.status import Status
from selfmotion.methods.options import ControllerOptions
from selfmotion.robot.model import RobotModel
from selfmotion.robot.wam import wam7
from selfmotion.scenarios.paper import PAPER_Q0, Scenario, paper_scenario
from selfmotion.sim.run import run_scenario

N = 7
FAST = settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

ADVERSARIAL = st.sampled_from([np.nan, np.inf, -np.inf, 1e300, -1e300, 0.0, 5e-324])
MODERATE = st.floats(-3.0, 3.0, allow_nan=False)
ANY_FLOAT = st.one_of(MODERATE, ADVERSARIAL, st.floats(allow_nan=True, allow_infinity=True))


def _float32(a: np.ndarray) -> np.ndarray:
    with np.errstate(over="ignore", invalid="ignore"):  # 1e300 becomes inf: intended
        return a.astype(np.float32)


def vectors(size: int, elements: st.SearchStrategy[float] = ANY_FLOAT) -> st.SearchStrategy[Any]:
    """Arrays or lists of ``size`` +- 1 entries, sometimes not numbers at all."""
    lengths = st.sampled_from([size, size, size, size - 1, size + 1, 0])
    arrays = lengths.flatmap(lambda k: st.lists(elements, min_size=k, max_size=k)).map(np.array)
    return st.one_of(
        arrays,
        arrays.map(lambda a: a.tolist()),
        arrays.map(_float32),
        st.sampled_from(["1,2,3", None, {"q": 1}, np.zeros((size, 2)), np.zeros((1, size))]),
    )


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return wam7()


def _finite_vector(value: Any, size: int) -> bool:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return False
    return a.shape == (size,) and bool(np.isfinite(a).all()) and bool(np.abs(a).max() < 1e3)


# -------------------------------------------------------------------- RobotModel
@settings(FAST, max_examples=40)  # seven calls per example: keep the test under 1 s
@given(q=vectors(N), qd=vectors(N))
def test_robot_model_methods_give_a_physical_answer_or_a_clear_error(
    robot: RobotModel, q: Any, qd: Any
) -> None:
    try:
        kin = robot.kinematics(q)
        mass = robot.mass_matrix(q)
        bias = robot.bias(q, qd)
        grav = robot.gravity(q)
        cor = robot.coriolis_matrix(q, qd)
        fric = robot.friction(qd)
        qdd = robot.forward_dynamics(q, qd, np.zeros(N))
    except SelfmotionError:
        assert not (_finite_vector(q, N) and _finite_vector(qd, N))
        return
    assert kin.jacobian.shape == (3, N) and mass.shape == (N, N) and qdd.shape == (N,)
    if _finite_vector(q, N) and _finite_vector(qd, N):
        assert np.isfinite(mass).all() and np.isfinite(bias).all()
        np.testing.assert_allclose(mass, mass.T, atol=1e-12)
        assert np.linalg.eigvalsh(mass).min() > 0.0  # M(q) positive definite
        np.testing.assert_allclose(kin.x, robot.forward_kinematics(q), atol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(kin.axes, axis=0), 1.0, atol=1e-9)
        # bias = Vm qd + G, and the forward dynamics solve (3) with tau = 0
        qdv = np.asarray(qd, dtype=float)
        np.testing.assert_allclose(bias, cor @ qdv + grav, rtol=1e-8, atol=1e-8)
        np.testing.assert_allclose(mass @ qdd + bias + fric, 0.0, atol=1e-6 * (1 + abs(bias).max()))


# --------------------------------------------------------------- weighted pinv
@FAST
@given(
    jac=st.one_of(
        st.lists(st.floats(-1.0, 1.0), min_size=3 * N, max_size=3 * N).map(
            lambda v: np.array(v).reshape(3, N)
        ),
        st.sampled_from([np.zeros((3, N)), np.full((3, N), np.nan), np.ones((N, 3)), "J"]),
    ),
    w=vectors(N, st.one_of(st.floats(1e-3, 1e3), ADVERSARIAL, st.floats(-1.0, 0.0))),
)
def test_weighted_pinv_is_a_generalised_inverse_or_a_clear_error(jac: Any, w: Any) -> None:
    try:
        pw = weighted_pinv(jac, w)
    except SelfmotionError:
        return
    jw = np.asarray(jac, dtype=float)
    wv = np.asarray(w, dtype=float)
    assert np.isfinite(pw.pinv).all() and np.isfinite(pw.projector).all()
    a = jw @ np.diag(1.0 / wv) @ jw.T
    scale = np.linalg.cond(a)
    if scale < 1e8:
        np.testing.assert_allclose(jw @ pw.pinv, np.eye(3), atol=1e-9 * scale)  # (8)
        np.testing.assert_allclose(jw @ pw.projector, 0.0, atol=1e-9 * scale)  # (12)
        np.testing.assert_allclose(pw.projector @ pw.projector, pw.projector, atol=1e-9 * scale)


# ------------------------------------------------------- Scenario and run_scenario
@FAST
@given(
    q0=vectors(N, st.one_of(st.floats(-2.5, 2.5), ADVERSARIAL)),
    qd0=vectors(N, st.one_of(st.floats(-1.0, 1.0), ADVERSARIAL)),
    dt=st.one_of(st.sampled_from([1e-3, 0.0, -1e-3, 1.0, np.nan, np.inf, 1e-12]), st.floats()),
    t_final=st.one_of(st.sampled_from([1.0, 0.0, -1.0, np.nan, 1e12]), st.floats()),
    z=vectors(6, st.one_of(st.floats(0.0, 10.0), ADVERSARIAL)),
    alpha=vectors(3, st.one_of(st.floats(0.1, 10.0), ADVERSARIAL)),
)
def test_scenario_validated_accepts_only_runnable_scenarios(
    q0: Any, qd0: Any, dt: float, t_final: float, z: Any, alpha: Any
) -> None:
    base = paper_scenario()
    changes = {"q0": q0, "qd0": qd0, "dt": dt, "t_final": t_final, "z": z, "alpha": alpha}
    try:
        sc = dataclasses.replace(base, **changes).validated()
    except SelfmotionError:
        return
    assert sc.q0.shape == (N,) and np.isfinite(sc.q0).all()
    assert np.all(sc.q0 >= sc.robot.lower) and np.all(sc.q0 <= sc.robot.upper)
    assert np.isfinite(sc.qd0).all() and sc.z.shape == (6,) and np.isfinite(sc.z).all()
    assert 0.0 < sc.dt <= sc.t_final and np.isfinite(sc.t_final)
    assert max(np.asarray(sc.alpha)) * sc.dt < 1.0


@settings(max_examples=25, deadline=None, derandomize=True)
@given(
    q0=st.one_of(
        st.just(np.array(PAPER_Q0)),
        st.lists(st.floats(-1.5, 1.5), min_size=N, max_size=N).map(np.array),
        vectors(N),
    ),
    dt=st.sampled_from([1e-3, 2e-3, 0.0, np.nan, -1e-3, 1.0]),
    limit=st.one_of(st.none(), vectors(N, st.one_of(st.floats(1.0, 500.0), ADVERSARIAL))),
    mode=st.sampled_from(["dynamic", "kinematic", "torque"]),
)
def test_run_scenario_runs_or_refuses_before_starting(
    q0: Any, dt: float, limit: Any, mode: str
) -> None:
    base = paper_scenario()
    sc = dataclasses.replace(base, q0=q0, dt=dt, t_final=0.02)
    try:
        result = run_scenario(sc, "proposed", mode, ControllerOptions(), limit)  # type: ignore[arg-type]
    except SelfmotionError:
        return
    log = result.log
    assert result.status in ("completed", "stopped")
    assert np.isfinite(log.q).all() and np.isfinite(log.t).all()
    if result.status == "completed":
        assert log.t.size == round(0.02 / sc.dt) + 1
        assert np.all(log.q >= sc.robot.lower) and np.all(log.q <= sc.robot.upper)
    else:
        assert result.stop is not None and result.stop.reason != ""


def test_run_scenario_refuses_the_inputs_of_issue_11() -> None:
    sc = paper_scenario()
    cases: list[tuple[dict[str, Any], dict[str, Any], str]] = [
        ({"q0": np.full(N, np.nan)}, {}, "q0"),
        ({"dt": 0.0}, {}, "dt"),
        ({}, {"torque_limit": np.full(N, np.nan)}, "torque_limit"),
        ({}, {"torque_limit": -np.ones(N)}, "torque_limit[1]"),
        ({}, {"torque_limit": np.ones(3)}, "torque_limit"),
        ({}, {"mode": "kinematic", "torque_limit": np.ones(N)}, "dynamic"),
        ({"z": np.full(6, np.nan)}, {}, "z"),
        ({"z": np.ones(4)}, {}, "z"),
    ]
    for change, kwargs, word in cases:
        bad = dataclasses.replace(sc, **change)
        with pytest.raises(SelfmotionError, match=word.replace("[", r"\[")):
            run_scenario(bad, "proposed", **kwargs)
    with pytest.raises(SelfmotionError, match="fuzzy_input_scale"):  # also for W = I
        run_scenario(sc, "conventional", options=ControllerOptions(fuzzy_input_scale=-1.0))
    with pytest.raises(SelfmotionError, match="z"):
        dataclasses.replace(sc, z=[1.0, 2.0]).validated()


# ------------------------------------------------------------ RealtimeController
@pytest.fixture(scope="module")
def realtime() -> tuple[RealtimeController, Scenario]:
    sc = paper_scenario()
    return RealtimeController(sc, "proposed"), sc


def _step_vectors(size: int) -> st.SearchStrategy[Any]:
    near = st.floats(-0.3, 0.3)
    good = st.lists(near, min_size=size, max_size=size).map(np.array)
    return st.one_of(good, good, vectors(size, st.one_of(near, ADVERSARIAL)))


@FAST
@given(dq=_step_vectors(N), qd=_step_vectors(N), dx=_step_vectors(3), xd=_step_vectors(3))
def test_realtime_step_gives_a_status_and_a_finite_command_or_a_clear_error(
    realtime: tuple[RealtimeController, Scenario], dq: Any, qd: Any, dx: Any, xd: Any
) -> None:
    rc, sc = realtime
    x0, _ = sc.trajectory(0.0)
    q = sc.q0 + dq if isinstance(dq, np.ndarray) and dq.shape == (N,) else dq
    x_d = x0 + dx if isinstance(dx, np.ndarray) and dx.shape == (3,) else dx
    rc.reset()
    try:
        out = rc.step(0.0, q, qd, x_d, xd)
    except SelfmotionError:
        ok = all(
            isinstance(v, np.ndarray) and v.dtype == np.float64 and v.shape == (k,)
            for v, k in ((q, N), (qd, N), (x_d, 3), (xd, 3))
        )
        assert not ok  # only malformed arrays are refused with an exception
        return
    assert out.shape == (N,) and np.isfinite(out).all()
    finite = all(np.isfinite(v).all() for v in (q, qd, x_d, xd))
    if not finite:
        assert rc.status is Status.INVALID_STATE and np.all(out == 0.0)
    else:
        assert rc.status is not Status.INVALID_STATE


@FAST
@given(q0=vectors(N))
def test_realtime_reset_refuses_bad_starts(
    realtime: tuple[RealtimeController, Scenario], q0: Any
) -> None:
    rc, _ = realtime
    if q0 is None:  # reset() without a start: nothing to check, nothing refused
        rc.reset(q0)
        return
    try:
        rc.reset(q0)
    except SelfmotionError:
        assert not (_finite_vector(q0, N) or (
            isinstance(q0, np.ndarray) and q0.size == N and np.isfinite(q0).all()
        ))
        return
    assert np.asarray(q0, dtype=float).size == N and np.isfinite(np.asarray(q0, float)).all()
