"""The velocity damper in qp, safe_qp and the safety layer keeps the clearance
above d_s on a run with an obstacle on the path; without it the arm touches."""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.control.build import build_controller
from selfmotion.core.errors import SelfmotionError
from selfmotion.methods.obstacle_constraint import (
    ClearanceRows,
    DamperSettings,
    clearance_params,
    clearance_push_into,
    damper_rows,
)
from selfmotion.sim.loop import simulate_scenario
from selfmotion.sim.plant import KinematicPlant
from selfmotion.sim.scene_setup import add_scene
from selfmotion.subtasks.base import SubtaskValues
from tests.bench.test_obstacle_family import elbow_ball


def test_damper_rows_form() -> None:
    rows = ClearanceRows(2, 4, 0.03, 1.0, ("d(a,o)", "d(b,o)"))
    beta = np.array([0.5, 0.5, 0.07, 0.5])  # d = 0.10 and 0.53 m
    grad = np.arange(8.0).reshape(4, 2)
    g, h, d = damper_rows(rows, SubtaskValues(beta, grad), DamperSettings(0.03, 0.15, 0.5))
    assert d == pytest.approx([0.10, 0.53])
    assert g.shape == (1, 2) and g[0] == pytest.approx(-grad[2])  # only the near pair
    assert h == pytest.approx([0.5 * (0.10 - 0.03) / (0.15 - 0.03)])
    with pytest.raises(SelfmotionError, match="d_influence"):
        DamperSettings(0.05, 0.05, 0.5)


@pytest.mark.slow
@pytest.mark.parametrize("method", ["qp", "safe_qp", "safe_wln"])
def test_damper_keeps_the_clearance(method: str) -> None:
    sc = elbow_ball()
    robot = sc.robot
    damper = DamperSettings()
    ctrl = build_controller(sc, method)
    monitor, rows = add_scene(ctrl, sc)
    assert getattr(ctrl.resolver, "clearance", None) == rows
    if method == "qp":
        assert ctrl.resolver.kernel_spec(7) is None  # type: ignore[attr-defined]
    result = simulate_scenario(sc, ctrl, KinematicPlant(robot.n), monitor, "kinematic")
    assert result.stop is None
    d = rows.distances(result.log.beta).min()
    assert d >= damper.d_safe - 1e-3
    # without the constraint (the same subtasks, the same collision monitor) the elbow
    # hits the ball: the run stops at the contact. The same monitor as above, so the
    # compiled loop is the one the run with the constraint used (one compile fewer).
    plain = build_controller(sc, method)
    plain_monitor, plain_rows = add_scene(plain, sc)
    plain.resolver.use_clearance(None)  # type: ignore[attr-defined]
    res2 = simulate_scenario(sc, plain, KinematicPlant(robot.n), plain_monitor, "kinematic")
    assert res2.stop is not None and res2.stop.reason == "collision"
    assert plain_rows.distances(res2.log.beta).min() < damper.d_safe - 1e-3


# ------------------------------------------------ the null-space obstacle push
def _potential(d: np.ndarray, gain: float, s: DamperSettings) -> float:
    """U = k_c (d_i - d_s)/3 sum ((d_i - d_k)^+ / (d_i - d_s))^3 (obstacle_constraint)."""
    span = s.d_influence - s.d_safe
    r = np.maximum(0.0, (s.d_influence - d) / span)
    return float(gain * span / 3.0 * np.sum(r**3))


def test_clearance_push_is_minus_the_potential_gradient(rng: np.random.Generator) -> None:
    """qd_c = -grad U for d(q) = a + B q (a linear distance model, so grad d = B
    exactly), on random points with pairs inside, outside and below d_s."""
    from tests.fd import central_difference

    s = DamperSettings()
    rows = ClearanceRows(1, 4, 0.03, 0.5, ("a", "b", "c"))
    gain = 4.0
    tail = clearance_params(rows, gain, s)
    for _ in range(20):
        a = rng.uniform(-0.05, 0.25, 3)
        b = rng.normal(size=(3, 5)) * 0.1
        q = rng.normal(size=5) * 0.1
        d = a + b @ q
        beta = np.concatenate([[9.0], (d - rows.d_safe) / rows.length_scale, [9.0]])
        grad = np.zeros((5, 5))
        grad[1:4] = b / rows.length_scale
        out = np.zeros(5)
        clearance_push_into(tail, beta, grad, out)
        fd = central_difference(lambda x: _potential(a + b @ x, gain, s), q)  # noqa: B023
        np.testing.assert_allclose(out, -fd, atol=1e-8)
    # no rows, or k_c = 0: no term
    for p in (clearance_params(None, gain, s), clearance_params(rows, 0.0, s)):
        out = np.zeros(5)
        clearance_push_into(p, beta, grad, out)
        assert not out.any()


@pytest.mark.slow
def test_wln_nullspace_push_keeps_the_elbow_off_the_ball() -> None:
    """wln_nullspace touches the ball of the elbow-ball run without the push and
    clears it with the push (gradient projection clears it either way here)."""
    sc = elbow_ball()
    robot = sc.robot
    clear = {}
    for use in (False, True):
        ctrl = build_controller(sc, "wln_nullspace")
        monitor, rows = add_scene(ctrl, sc)
        if not use:
            ctrl.resolver.use_clearance(None)  # type: ignore[attr-defined]
        res = simulate_scenario(sc, ctrl, KinematicPlant(robot.n), monitor, "kinematic")
        clear[use] = (res.stop.reason if res.stop else "", rows.distances(res.log.beta).min())
    assert clear[False][0] == "collision"
    assert clear[True][0] == "" and clear[True][1] > 0.0


def test_stale_clearance_rows_are_refused() -> None:
    """Rows given with use_clearance that the subtasks no longer have: a clear error
    before the run, on either loop (the kernel would read other betas as distances)."""
    sc = elbow_ball()
    ctrl = build_controller(sc, "gradient_projection")
    base = list(ctrl.subtasks)
    monitor, _ = add_scene(ctrl, sc)
    ctrl.subtasks = base
    for engine in ("python", "compiled"):
        with pytest.raises(SelfmotionError, match="clearance rows 8-"):
            simulate_scenario(sc, ctrl, KinematicPlant(sc.robot.n), monitor, "kinematic", engine)


def test_solve_with_damper_stages() -> None:
    """As given, h clipped at 0, then the slack stage, which keeps the box and
    violates the row only as far as the box forces (qpsolvers with daqp)."""
    from selfmotion.methods.obstacle_constraint import solve_with_damper
    from selfmotion.methods.safety_layer import qp_solver

    solve = qp_solver("daqp")
    hess, lin = np.eye(2), np.array([-1.0, 0.0])  # unconstrained optimum x = (1, 0)
    g = np.array([[1.0, 0.0]])
    box = (np.array([-1.0, -1.0]), np.array([1.0, 1.0]))
    x, stage = solve_with_damper(solve, hess, lin, g, np.array([0.5]), *box, "daqp")
    assert stage == "exact" and x == pytest.approx([0.5, 0.0], abs=1e-9)
    lb = np.array([-1.0, -1.0])
    x, stage = solve_with_damper(solve, hess, lin, g, np.array([-2.0]), lb, box[1], "daqp")
    assert stage == "clipped" and x == pytest.approx([0.0, 0.0], abs=1e-9)
    lb = np.array([0.2, -1.0])  # the box forbids x_0 <= 0: only the slack stage solves
    x, stage = solve_with_damper(solve, hess, lin, g, np.array([-2.0]), lb, box[1], "daqp")
    assert stage == "slack" and x == pytest.approx([0.2, 0.0], abs=1e-6)
    empty = (np.array([0.5, 0.0]), np.array([0.4, 1.0]))
    x, stage = solve_with_damper(solve, hess, lin, g, np.array([-2.0]), *empty, "daqp")
    assert x is None and stage == "failed"
