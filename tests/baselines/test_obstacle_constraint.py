"""The velocity damper in qp, safe_qp and the safety layer keeps the clearance
above d_s on a run with an obstacle on the path; without it the arm touches."""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.baselines import registry
from selfmotion.baselines.obstacle_constraint import ClearanceRows, DamperSettings, damper_rows
from selfmotion.bench.obstacles import add_scene
from selfmotion.errors import SelfmotionError
from selfmotion.sim.loop import simulate_scenario
from selfmotion.sim.plant import KinematicPlant
from selfmotion.sim.safety import SafetyMonitor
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
    ctrl = registry.build_task_controller(method, sc)
    monitor, rows = add_scene(ctrl, sc)
    assert getattr(ctrl.resolver, "clearance", None) == rows
    if method == "qp":
        assert ctrl.resolver.kernel_spec(7) is None  # type: ignore[attr-defined]
    result = simulate_scenario(sc, ctrl, KinematicPlant(robot.n), monitor, "kinematic")
    assert result.stop is None
    d = rows.distances(result.log.beta).min()
    assert d >= damper.d_safe - 1e-3
    # without the constraint (same subtasks logged, plain monitor) the elbow hits the ball
    plain = registry.build_task_controller(method, sc)
    _, plain_rows = add_scene(plain, sc)
    plain.resolver.use_clearance(None)  # type: ignore[attr-defined]
    res2 = simulate_scenario(
        sc, plain, KinematicPlant(robot.n), SafetyMonitor(robot.lower, robot.upper), "kinematic"
    )
    assert plain_rows.distances(res2.log.beta).min() < 0.0
