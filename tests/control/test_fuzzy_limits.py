"""fuzzy_limits: the weights follow the rule table, the two paths agree, the name runs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from selfmotion.cli import main
from selfmotion.control.build import build_controller
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.workspace import workspace
from selfmotion.methods.apf import ApfResolver, ApfSettings
from selfmotion.methods.apf_kernel import PRODUCTS_BLAS, PRODUCTS_LOOPS
from selfmotion.methods.base import ResolverInput
from selfmotion.methods.fuzzy_limits import (
    DEFAULT_Z,
    HAND_Z,
    RULES,
    Z_LOWER,
    Z_UPPER,
    FuzzyLimitsResolver,
    FuzzyLimitsSettings,
    limit_engine,
    limit_levels,
)
from selfmotion.methods.fuzzy_limits_kernel import limit_inputs_into, resolve_fuzzy_limits
from selfmotion.robot.model import RobotModel
from selfmotion.robot.wam import wam7
from selfmotion.scenarios.generate import GeneratorSettings, generate_scenario
from selfmotion.sim.loop import simulate_scenario
from selfmotion.sim.plant import RigidBodyPlant
from selfmotion.sim.safety import SafetyMonitor
from selfmotion.subtasks.base import evaluate_subtasks
from selfmotion.subtasks.joint_limits import JointLimitSubtask
from selfmotion.subtasks.manipulability import ManipulabilitySubtask
from tests.alloc import allocations_per_call
from tests.conftest import random_configurations

LOWER = np.array([-2.6, -2.0, -2.8, -0.9, -4.8, -1.6, -2.2])
UPPER = np.array([2.6, 2.0, 2.8, 3.1, 1.3, 1.6, 2.2])


def _w(engine, d: float, r: float) -> float:
    return float(engine.infer(np.array([d]), r)[0])


@pytest.mark.parametrize("z", [HAND_Z, DEFAULT_Z, Z_LOWER, Z_UPPER])
def test_weights_lie_between_free_and_stiff_and_are_monotone(z: np.ndarray) -> None:
    """w(d, r) in [1, w_S]; non-increasing in the distance d, non-decreasing in the rate r."""
    engine = limit_engine(z)
    levels = limit_levels(z)
    free, stiff = levels[0], levels[-1]
    ds = np.linspace(-0.1, 1.3, 141)
    rs = np.linspace(-2.0 * z[2], 3.0 * z[2], 51)
    grid = np.array([[_w(engine, d, r) for r in rs] for d in ds])
    assert np.all(grid >= free - 1e-12) and np.all(grid <= stiff + 1e-9)
    assert np.all(np.diff(grid, axis=0) <= 1e-9 * stiff)  # farther: not heavier
    assert np.all(np.diff(grid, axis=1) >= -1e-9 * stiff)  # approaching faster: not lighter
    far = z[0] + z[1]
    assert _w(engine, far, 0.0) == pytest.approx(free)  # far, not driven: W = I
    assert _w(engine, far, -1.0) == pytest.approx(free)  # leaving counts as steady
    assert _w(engine, 0.0, 10.0) == pytest.approx(stiff)  # at the limit, driven into it
    assert _w(engine, 0.0, 0.0) == pytest.approx(levels[2])  # at the limit, released: L_2
    assert grid[0, -1] > grid[-1, 0]  # the weights do move over the grid


def test_the_centroid_is_the_strength_weighted_mean_of_the_levels() -> None:
    """The output triangles do not overlap, so (32) reduces to sum l_o c_o / sum l_o."""
    z = HAND_Z
    engine = limit_engine(z)
    levels = np.array(limit_levels(z))
    rng = np.random.default_rng(3)
    for d, r in zip(rng.uniform(-0.05, 0.6, 200), rng.uniform(-0.5, 1.0, 200), strict=True):
        s = engine.strengths(np.array([d]), r)[0]
        lv = np.zeros(4)
        for k, rule in enumerate(RULES):
            lv[rule.weight] = max(lv[rule.weight], s[k])
        assert _w(engine, d, r) == pytest.approx(lv @ levels / lv.sum(), rel=1e-12)


def test_the_inputs_are_distance_and_approach_rate() -> None:
    q = np.array([-2.5, 0.0, 2.7, 3.0, -4.0, 0.1, -0.1])
    qd = np.array([-1.0, 0.5, 1.0, -0.2, 0.3, 0.4, 0.4])
    d = np.empty(7)
    r = np.empty(7)
    limit_inputs_into(q, qd, LOWER, UPPER, d, r)
    half = 0.5 * (UPPER - LOWER)
    near_lower = q - LOWER <= UPPER - q
    np.testing.assert_allclose(d, np.minimum(q - LOWER, UPPER - q) / half)
    np.testing.assert_allclose(r, np.where(near_lower, -qd, qd) / half)
    assert r[0] > 0.0 and r[2] > 0.0 and r[3] < 0.0  # toward / toward / away from the nearer limit


def test_the_kernel_weights_are_the_engines() -> None:
    res = FuzzyLimitsResolver(LOWER, UPPER, FuzzyLimitsSettings(z=tuple(HAND_Z)))
    rng = np.random.default_rng(0)
    engine = limit_engine(HAND_Z)
    for _ in range(20):
        q = rng.uniform(LOWER, UPPER)
        qd = rng.normal(0.0, 1.0, 7)
        d = np.empty(7)
        r = np.empty(7)
        limit_inputs_into(q, qd, LOWER, UPPER, d, r)
        expect = [_w(engine, d[i], r[i]) for i in range(7)]
        np.testing.assert_array_equal(res.weights(q, qd), expect)


def test_bad_parameters_and_states_are_refused() -> None:
    with pytest.raises(SelfmotionError, match=r"z3 = 5\.0 is outside"):
        FuzzyLimitsSettings(z=(0.1, 0.2, 5.0, 2.0, 1.0))
    with pytest.raises(SelfmotionError, match="5 finite numbers"):
        FuzzyLimitsSettings(z=(0.1, 0.2))
    res = FuzzyLimitsResolver(LOWER, UPPER)
    with pytest.raises(SelfmotionError, match="no fuzzy rule fired"):
        res.weights(np.full(7, np.nan), np.zeros(7))


@pytest.mark.slow
def test_compiled_and_python_loops_agree() -> None:
    """A toward_limit scenario of the benchmark (seed 3, 1.5 s), both loops, to round-off;
    with the hand z, whose weights move more than the tuned z's."""
    robot = wam7()
    sc = generate_scenario(robot, 3, 2, GeneratorSettings(t_final=1.5))
    runs = []
    for engine in ("python", "compiled"):
        ctrl = build_controller(sc, "fuzzy_limits")
        ctrl.resolver = FuzzyLimitsResolver(
            robot.lower, robot.upper, FuzzyLimitsSettings(alpha=tuple(sc.alpha), ks=sc.ks,
                                                          z=tuple(HAND_Z))
        )  # fmt: skip
        plant = RigidBodyPlant(robot, sc.plant_substeps)
        monitor = SafetyMonitor(robot.lower, robot.upper)
        runs.append(simulate_scenario(sc, ctrl, plant, monitor, engine=engine))
    a, b = runs
    assert a.log.meta["engine"] == "python" and b.log.meta["engine"] == "compiled"
    assert np.max(a.log.w) > 5.0  # the weights did move in this run
    assert a.log.t.size == b.log.t.size and a.status == b.status
    for name in ("q", "qd", "qd_ref", "w", "tau", "e", "e_n"):
        np.testing.assert_allclose(getattr(b.log, name), getattr(a.log, name), atol=1e-9, rtol=1e-9)


@pytest.mark.slow
def test_the_name_runs_in_the_benchmark_command(tmp_path: Path) -> None:
    out = tmp_path / "b"
    args = ["benchmark", "--scenarios", "2", "--seed", "3", "--controllers", "fuzzy_limits",
            "--t-final", "0.3", "--workers", "1", "--no-feasibility", "--no-progress",
            "--out", str(out)]  # fmt: skip
    assert main(args) == 0
    summary = json.loads((out / "summary.json").read_text())
    text = json.dumps(summary)
    assert "fuzzy_limits" in text
    assert "fuzzy_limits" in (out / "summary.md").read_text()


def test_a_step_weights_the_conventional_reference(
    wam: RobotModel, rng: np.random.Generator
) -> None:
    """W of a step = the policy at (q, the W = I APF reference); qd_ref = the APF with that W."""
    subtasks = [JointLimitSubtask(wam.lower, wam.upper), ManipulabilitySubtask()]
    settings = ApfSettings()
    fl = FuzzyLimitsResolver(wam.lower, wam.upper, FuzzyLimitsSettings(z=tuple(HAND_Z)))
    heavy = 0
    for q in random_configurations(wam, rng, 30):
        kin = wam.kinematics(q)
        inp = ResolverInput(
            t=0.0, q=q, qd=rng.normal(scale=1.0, size=wam.n), kin=kin, x_d=kin.x,
            xd_d=rng.normal(scale=0.3, size=3), e=rng.normal(scale=0.05, size=3),
            subtasks=evaluate_subtasks(subtasks, q, kin), dt=1e-3,
        )  # fmt: skip
        qd0 = ApfResolver(settings).resolve(inp).qd_ref
        w = fl.weights(q, qd0)
        res = fl.resolve(inp)
        np.testing.assert_array_equal(res.w, w)
        fixed = ApfResolver(settings, _Fixed(w)).resolve(inp)
        np.testing.assert_allclose(res.qd_ref, fixed.qd_ref, rtol=1e-12, atol=1e-12)
        heavy += int(np.max(w) > 1.5)
    assert heavy > 0  # some of the states were near a limit


@pytest.mark.slow
def test_the_step_kernel_allocates_nothing(wam: RobotModel, rng: np.random.Generator) -> None:
    """Slow: compiles a timing loop around the kernel (about a minute on an idle machine)."""
    fl = FuzzyLimitsResolver(wam.lower, wam.upper, FuzzyLimitsSettings(z=tuple(HAND_Z)))
    subtasks = [JointLimitSubtask(wam.lower, wam.upper), ManipulabilitySubtask()]
    q = random_configurations(wam, rng, 1)[0]
    kin = wam.kinematics(q)
    s = evaluate_subtasks(subtasks, q, kin)
    n = wam.n
    qd = rng.normal(size=n)
    v = rng.normal(scale=0.3, size=3)
    for products in (PRODUCTS_BLAS, PRODUCTS_LOOPS):
        p = fl.kernel_spec(n, products).params
        args = (p, np.zeros(n + 1), workspace(n, n + 1), q, qd, kin.jacobian, kin.axes,
                s.beta, np.ascontiguousarray(s.gradient), v, 1e-3,
                np.empty(n), np.empty(n), np.empty(n))  # fmt: skip
        assert allocations_per_call(resolve_fuzzy_limits, *args) == 0


class _Fixed:
    """A user weight policy that returns a fixed W (the APF's generic Python path)."""

    adaptive = True

    def __init__(self, w: np.ndarray) -> None:
        self.w = w

    def __call__(self, e_n: np.ndarray) -> np.ndarray:
        return self.w.copy()
