"""resolve_apf and the allocation-free subtask / torque kernels against the allocating originals.

States are random WAM configurations; the references are ``reference_kernels.apf_resolve``
as ApfResolver used it (a singular step reports the starting W and zeros) and
``jl.joint_limit_terms`` / ``manipulability``; the hold and torque stages
(control.stages) against their formulas.
"""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.control import stages
from selfmotion.core import pinv as wp
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.status import NO_RULE, OK, SINGULAR
from selfmotion.core.workspace import workspace
from selfmotion.fuzzy import PAPER_Z, FuzzyWeights, gaussian_family, triangular_family
from selfmotion.fuzzy import compiled as fz
from selfmotion.methods.apf import ApfResolver, ApfSettings
from selfmotion.methods.apf_kernel import PRODUCTS_BLAS, PRODUCTS_LOOPS, resolve_apf
from selfmotion.methods.base import ResolverInput, StepStatus
from selfmotion.methods.weights import IdentityWeights
from selfmotion.robot.model import RobotModel
from selfmotion.subtasks import apf
from selfmotion.subtasks import joint_limits as jl
from selfmotion.subtasks.base import evaluate_subtasks
from selfmotion.subtasks.joint_limits import JointLimitSubtask
from selfmotion.subtasks.manipulability import (
    ManipulabilitySubtask,
    manipulability_compiled,
    manipulability_into,
)
from tests import reference_kernels
from tests.alloc import allocations_per_call
from tests.conftest import random_configurations

TOL = 1e-13


def _state(wam: RobotModel, rng: np.random.Generator, q: np.ndarray) -> dict:
    kin = wam.kinematics(q)
    sub = evaluate_subtasks(
        [JointLimitSubtask(wam.lower, wam.upper), ManipulabilitySubtask()], q, kin
    )
    return {
        "q": q,
        "qd": rng.normal(scale=rng.choice([0.05, 0.5, 2.0]), size=wam.n),
        "jac": np.ascontiguousarray(kin.jacobian),
        "axes": np.ascontiguousarray(kin.axes),
        "beta": np.ascontiguousarray(sub.beta),
        "grad": np.ascontiguousarray(sub.gradient),
        "v": rng.normal(scale=0.2, size=3),
    }


def _old(s: dict, resolver: ApfResolver, w_start: np.ndarray) -> tuple:
    """reference_kernels.apf_resolve as ApfResolver called it, with its failure outputs."""
    st = resolver.settings
    weights = resolver.weights
    adaptive = bool(weights.adaptive)
    engine = weights.engine if adaptive else FuzzyWeights().engine  # type: ignore[attr-defined]
    qd_ref, w, e_n, status = reference_kernels.apf_resolve(
        s["jac"],
        s["grad"],
        apf.auxiliary_signals_compiled(s["beta"], st.ks),
        s["qd"],
        s["v"],
        st.ks,
        st.projection == "eq45",
        w_start.copy(),
        st.w_iterations,
        float(getattr(weights, "input_scale", 1.0)),
        engine.arrays,
        adaptive,
    )
    if status == SINGULAR:
        return np.zeros_like(qd_ref), w_start, np.zeros_like(e_n), status
    if status == NO_RULE:
        return np.zeros_like(qd_ref), w_start, e_n, status
    return qd_ref, w, e_n, status


def _new(s: dict, p: np.ndarray, mem: np.ndarray, ws: np.ndarray) -> tuple:
    n = s["q"].size
    qd_ref, w, e_n = np.full(n, 7.0), np.full(n, 7.0), np.full(n, 7.0)
    status = resolve_apf(
        p, mem, ws, s["q"], s["qd"], s["jac"], s["axes"], s["beta"], s["grad"], s["v"],
        1e-3, qd_ref, w, e_n,
    )  # fmt: skip
    return qd_ref, w, e_n, status


def _close(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))))


CASES = {
    "conventional": (IdentityWeights(), "eq45", 1),
    "proposed": (FuzzyWeights(PAPER_Z), "eq45", 1),
    "proposed_sec51": (FuzzyWeights(PAPER_Z), "sec51", 1),
    "proposed_2_passes": (FuzzyWeights(PAPER_Z), "eq45", 2),
    "proposed_3_passes_sec51": (FuzzyWeights(PAPER_Z), "sec51", 3),
    "grid_centroid": (FuzzyWeights(PAPER_Z, grid_points=401), "eq45", 2),
    "gaussian": (FuzzyWeights(PAPER_Z, gaussian_family), "eq45", 1),
    "gaussian_grid_sec51": (FuzzyWeights(PAPER_Z, gaussian_family, 101), "sec51", 2),
    "input_scale_deg": (FuzzyWeights(PAPER_Z, input_scale=180.0 / np.pi), "eq45", 1),
    "input_scale_small": (FuzzyWeights(PAPER_Z, triangular_family, 0, 0.1), "sec51", 2),
}


@pytest.mark.parametrize("products", [PRODUCTS_BLAS, PRODUCTS_LOOPS], ids=["blas", "loops"])
@pytest.mark.parametrize("case", list(CASES), ids=list(CASES))
def test_resolve_apf_equals_apf_resolve(
    case: str, products: int, wam: RobotModel, rng: np.random.Generator
) -> None:
    """With the BLAS products (what ApfResolver runs) bit for bit; with loops to 1e-12."""
    weights, projection, passes = CASES[case]
    resolver = ApfResolver(ApfSettings(projection=projection, w_iterations=passes), weights)
    n = wam.n
    spec = resolver.kernel_spec(n, products)
    assert spec.kernel is resolve_apf and spec.memory_size == n + 1
    ws = workspace(n, n + 1)
    worst = 0.0
    for k, q in enumerate(random_configurations(wam, rng, 60)):
        s = _state(wam, rng, q)
        mem = np.zeros(spec.memory_size)
        w_start = np.ones(n)
        if k % 2:  # a previous W
            w_start = rng.uniform(0.1, 1.2, size=n)
            mem[0], mem[1:] = 1.0, w_start
        ws[:] = rng.normal(size=ws.size)  # contents undefined on entry
        old = _old(s, resolver, w_start)
        new = _new(s, spec.params, mem, ws)
        assert new[3] == old[3] == OK
        for a, b in zip(new[:3], old[:3], strict=True):
            worst = max(worst, _close(a, b))
        np.testing.assert_array_equal(mem[1:], new[1])  # memory = the W used
        assert mem[0] == 1.0
    if products == PRODUCTS_BLAS:
        assert worst == 0.0
    else:
        # last-bit differences of the products, times the conditioning of the
        # step (measured worst 2.0e-13 over these cases)
        assert worst <= 1e-12


@pytest.mark.parametrize("case", ["conventional", "proposed", "proposed_2_passes"])
def test_singular_jacobian_keeps_the_memory(
    case: str, wam: RobotModel, rng: np.random.Generator
) -> None:
    weights, projection, passes = CASES[case]
    resolver = ApfResolver(ApfSettings(projection=projection, w_iterations=passes), weights)
    p = resolver.kernel_spec(wam.n).params
    ws = workspace(wam.n, wam.n + 1)
    s = _state(wam, rng, random_configurations(wam, rng, 1)[0])
    s["jac"] = np.ascontiguousarray(np.vstack([s["jac"][:2], s["jac"][0]]))  # rank 2
    w_start = rng.uniform(0.2, 1.0, size=wam.n)
    mem = np.concatenate([[1.0], w_start])
    old = _old(s, resolver, w_start)
    new = _new(s, p, mem, ws)
    assert new[3] == old[3] == SINGULAR
    for a, b in zip(new[:3], old[:3], strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(mem, np.concatenate([[1.0], w_start]))
    s["jac"][:] = np.nan  # a NaN state is singular too
    assert _new(s, p, mem, ws)[3] == SINGULAR


def test_no_rule_reports_the_starting_w_and_keeps_the_memory(
    wam: RobotModel, rng: np.random.Generator
) -> None:
    resolver = ApfResolver(ApfSettings(), FuzzyWeights(PAPER_Z))
    p = resolver.kernel_spec(wam.n).params
    s = _state(wam, rng, random_configurations(wam, rng, 1)[0])
    s["qd"][2] = np.nan  # e_N is NaN: no rule fires
    mem = np.zeros(wam.n + 1)
    old = _old(s, resolver, np.ones(wam.n))
    new = _new(s, p, mem, workspace(wam.n, wam.n + 1))
    assert new[3] == old[3] == NO_RULE
    np.testing.assert_array_equal(new[0], old[0])
    np.testing.assert_array_equal(new[1], np.ones(wam.n))
    np.testing.assert_array_equal(new[2], old[2])
    assert not mem.any()


def _inputs(wam: RobotModel, rng: np.random.Generator, count: int) -> list[ResolverInput]:
    subtasks = [JointLimitSubtask(wam.lower, wam.upper), ManipulabilitySubtask()]
    out = []
    for q in random_configurations(wam, rng, count):
        kin = wam.kinematics(q)
        out.append(
            ResolverInput(
                t=0.0, q=q, qd=rng.normal(scale=1.0, size=wam.n), kin=kin,
                x_d=kin.x + rng.normal(scale=0.01, size=3), xd_d=rng.normal(scale=0.2, size=3),
                e=rng.normal(scale=0.01, size=3), subtasks=evaluate_subtasks(subtasks, q, kin),
                dt=1e-3,
            )
        )  # fmt: skip
    return out


@pytest.mark.parametrize("case", ["conventional", "proposed", "proposed_2_passes", "gaussian"])
def test_resolver_adapter_carries_w_between_steps(
    case: str, wam: RobotModel, rng: np.random.Generator
) -> None:
    """ApfResolver.resolve over a sequence equals the old kernel fed the previous W."""
    weights, projection, passes = CASES[case]
    resolver = ApfResolver(ApfSettings(projection=projection, w_iterations=passes), weights)
    assert resolver.w_prev is None
    w_prev = np.ones(wam.n)
    for inp in _inputs(wam, rng, 20):
        res = resolver.resolve(inp)
        s = {
            "jac": np.ascontiguousarray(inp.kin.jacobian), "grad": inp.subtasks.gradient,
            "beta": inp.subtasks.beta, "qd": inp.qd, "v": inp.xd_d + resolver._alpha * inp.e,
        }  # fmt: skip
        old = _old(s, resolver, w_prev)
        assert res.status is StepStatus.OK
        np.testing.assert_allclose(res.qd_ref, old[0], rtol=0, atol=TOL)
        np.testing.assert_allclose(res.w, old[1], rtol=0, atol=TOL)
        np.testing.assert_allclose(res.e_n, old[2], rtol=0, atol=TOL)
        w_prev = old[1]
        assert resolver.w_prev is not None and not resolver.w_prev.flags.writeable
        np.testing.assert_array_equal(resolver.w_prev, res.w)
    resolver.reset()
    assert resolver.w_prev is None
    resolver.memory = np.r_[1.0, np.full(wam.n, 0.5)]  # how sim/compiled.py hands memory back
    np.testing.assert_array_equal(resolver.w_prev, 0.5)
    resolver.reset()
    assert resolver.w_prev is None


def test_resolver_adapter_singular_and_no_rule(wam: RobotModel, rng: np.random.Generator) -> None:
    resolver = ApfResolver(ApfSettings(), FuzzyWeights(PAPER_Z))
    good, bad = _inputs(wam, rng, 2)
    w1 = resolver.resolve(good).w
    jac = np.vstack([bad.kin.jacobian[:2], bad.kin.jacobian[0]])
    kin = type(bad.kin)(x=bad.kin.x, jacobian=jac, axes=bad.kin.axes)
    res = resolver.resolve(
        ResolverInput(**{**bad.__dict__, "kin": kin})  # type: ignore[arg-type]
    )
    assert res.status is StepStatus.SINGULAR
    np.testing.assert_array_equal(res.w, w1)
    assert not res.qd_ref.any() and not res.e_n.any()
    np.testing.assert_array_equal(resolver.w_prev, w1)
    qd = bad.qd.copy()
    qd[0] = np.nan
    with pytest.raises(SelfmotionError, match="no fuzzy rule fired"):
        resolver.resolve(ResolverInput(**{**bad.__dict__, "qd": qd}))  # type: ignore[arg-type]
    np.testing.assert_array_equal(resolver.w_prev, w1)


def test_subtask_kernels_into_equal_the_originals(
    wam: RobotModel, rng: np.random.Generator
) -> None:
    n = wam.n
    beta = np.full(n + 1, 9.0)
    grad = np.full((n + 1, n), 9.0)
    ws = workspace(n, n + 1)
    for q in random_configurations(wam, rng, 50):
        kin = wam.kinematics(q)
        jac, axes = np.ascontiguousarray(kin.jacobian), np.ascontiguousarray(kin.axes)
        b0, slope = jl.joint_limit_terms(q, wam.lower, wam.upper)
        jl.joint_limit_terms_into(q, wam.lower, wam.upper, beta[:n], grad[:n])
        np.testing.assert_array_equal(beta[:n], b0)
        np.testing.assert_array_equal(grad[:n], np.diag(slope))
        bm, gm = manipulability_compiled(jac, axes)
        manipulability_into(jac, axes, beta, grad, n, ws)
        assert beta[n] == pytest.approx(bm, rel=TOL, abs=0.0)
        assert _close(grad[n], gm) <= TOL
    # a rank-deficient J: det J J^T <= 0 gives 0 and a zero gradient
    flat = np.ascontiguousarray(np.vstack([jac[:2], 2.0 * jac[1]]))
    assert manipulability_compiled(flat, axes)[0] == 0.0
    manipulability_into(flat, axes, beta, grad, n, ws)
    assert beta[n] == 0.0 and not grad[n].any()
    # a non-finite J: NaN and a NaN gradient, as the original
    bad = jac.copy()
    bad[1, 3] = np.inf
    manipulability_into(bad, axes, beta, grad, n, ws)
    assert np.isnan(beta[n]) and np.all(np.isnan(grad[n]))
    assert np.isnan(manipulability_compiled(bad, axes)[0])


def test_hold_and_torque_stages_against_the_formulas(
    wam: RobotModel, rng: np.random.Generator
) -> None:
    """control.stages.hold_stage and torque_stage (41) against the formulas written in numpy."""
    n, dt = wam.n, 1e-3
    cmd, acc, tau, y_phi = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for q in random_configurations(wam, rng, 20):
        qd, qr, qr_prev = rng.normal(size=(3, n))
        for has_prev in (True, False):
            for midpoint in (True, False):
                mem = np.r_[qr_prev, 1.0 if has_prev else 0.0]
                stages.hold_stage(qr, True, mem, dt, midpoint, cmd, acc)
                qdd = (qr - qr_prev) / dt if has_prev else np.zeros(n)
                np.testing.assert_allclose(acc, qdd, rtol=1e-15, atol=0)
                np.testing.assert_allclose(cmd, qr + 0.5 * dt * qdd if midpoint else qr, rtol=1e-15)
                np.testing.assert_array_equal(mem, np.r_[qr, 1.0])  # an OK step is remembered
        kin = wam.kinematics(q)
        m, c, g = wam.mass_matrix(q), wam.coriolis_matrix(q, qd), wam.gravity(q)
        k, e = np.full(n, 40.0), rng.normal(scale=0.01, size=3)
        stages.matrix_y_phi(m, c, g, acc, cmd, y_phi)
        jac = np.ascontiguousarray(kin.jacobian)
        stages.torque_stage(y_phi, wam.viscous, wam.coulomb, k, cmd, qd, jac, e, tau)
        expected = m @ acc + c @ cmd + g + wam.friction(qd) + k * (cmd - qd) + jac.T @ e
        assert _close(tau, expected) <= 1e-12


@pytest.mark.slow
def test_new_kernels_allocate_nothing(wam: RobotModel, rng: np.random.Generator) -> None:
    n = wam.n
    ws = workspace(n, n + 1)
    s = _state(wam, rng, random_configurations(wam, rng, 1)[0])
    out = (np.empty(n), np.empty(n), np.empty(n))
    for weights, projection, passes in CASES.values():
        resolver = ApfResolver(ApfSettings(projection=projection, w_iterations=passes), weights)
        for products in (PRODUCTS_BLAS, PRODUCTS_LOOPS):
            p = resolver.kernel_spec(n, products).params
            args = (p, np.zeros(n + 1), ws, s["q"], s["qd"], s["jac"], s["axes"], s["beta"],
                    s["grad"], s["v"], 1e-3, *out)  # fmt: skip
            assert allocations_per_call(resolve_apf, *args) == 0
    engine = FuzzyWeights(PAPER_Z).engine
    a = np.abs(s["qd"])
    assert allocations_per_call(fz.mamdani_into, a, a.sum(), engine.packed, out[0], ws) == 0
    grid = FuzzyWeights(PAPER_Z, grid_points=401).engine.packed
    assert allocations_per_call(fz.mamdani_into, a, a.sum(), grid, out[0], ws) == 0
    beta, grad = np.empty(n + 1), np.empty((n + 1, n))
    q, jac, axes = s["q"], s["jac"], s["axes"]
    assert allocations_per_call(jl.joint_limit_terms_into, q, wam.lower, wam.upper,
                                beta[:n], grad[:n]) == 0  # fmt: skip
    assert allocations_per_call(manipulability_into, jac, axes, beta, grad, n, ws) == 0
    mem = np.zeros(n + 1)
    assert allocations_per_call(stages.hold_stage, out[0], True, mem, 1e-3, True, out[1],
                                out[2]) == 0  # fmt: skip
    assert allocations_per_call(stages.torque_stage, q, q, q, q, q, q, jac, s["v"],
                                out[0]) == 0  # fmt: skip
    pinv, proj = np.empty((n, 3)), np.empty((n, n))
    assert allocations_per_call(wp.weighted_pinv_blas, jac, q, pinv, proj, ws) == 0


def test_kernel_params_follow_a_changed_policy(wam: RobotModel) -> None:
    resolver = ApfResolver(ApfSettings(), IdentityWeights())
    assert resolver.kernel_spec(wam.n).params[4] == 0.0  # not adaptive, no engine
    resolver.weights = FuzzyWeights(PAPER_Z, input_scale=2.0)
    p = resolver.kernel_spec(wam.n).params
    assert p[4] == 1.0 and p[3] == 2.0
    np.testing.assert_array_equal(p[int(p[6]) :], resolver.weights.engine.packed)
    resolver.settings = ApfSettings(w_iterations=3)
    assert resolver.kernel_spec(wam.n).params[2] == 3.0
