"""A scenario's scene means the same to every command: run_scenario (reproduce,
tune, sensitivity) gets the obstacle subtask and the contact stop of
selfmotion.sim.scene_setup, and ``reproduce`` reports the clearance."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from selfmotion.cli import main
from selfmotion.control.build import paper_subtasks
from selfmotion.geometry import Obstacle, Scene
from selfmotion.sim.run import run_scenario
from selfmotion.sim.scene_setup import D_SAFE, scene_rows, score_clearance
from tests.bench.test_obstacle_family import elbow_ball

EXAMPLE = Path(__file__).parents[1] / "examples" / "obstacle_scene.toml"


def test_run_scenario_avoids_the_ball_with_the_obstacle_subtask() -> None:
    sc = elbow_ball()
    rows = scene_rows(sc, paper_subtasks(sc))
    assert rows.start == sc.robot.n + 1 and rows.d_safe == D_SAFE
    result = run_scenario(sc, "conventional", "kinematic")
    assert result.log.beta.shape[1] == rows.stop  # the obstacle rows are logged
    score = score_clearance(result, rows)
    assert result.stop is None and not score.contact and score.min_clearance > 0.0


def test_run_scenario_stops_at_contact_with_an_obstacle_on_the_hand_path() -> None:
    """The ball sits on the hand's line, so no self-motion can avoid it: the run
    stops with reason collision (and the torque limit is still watched)."""
    base = elbow_ball()
    x0 = base.robot.forward_kinematics(base.q0)
    ball = Obstacle.sphere(tuple(x0 + np.array([0.0, 0.2, 0.0])), 0.04, name="on_path")
    sc = base.with_(scene=Scene([ball]))
    result = run_scenario(sc, "proposed", "dynamic", torque_limit=np.full(7, 500.0))
    assert result.stop is not None and result.stop.reason == "collision"
    assert "on_path" in result.stop.detail
    assert 0.3 < result.stop.time < base.t_final


@pytest.mark.slow
def test_reproduce_reports_the_clearance_of_a_scene(tmp_path: Path) -> None:
    out = tmp_path / "scene"
    assert main(["reproduce", "--scenario", str(EXAMPLE), "--out", str(out), "--dt", "0.002"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["paper_rows"] == 8 and summary["d_safe"] == pytest.approx(D_SAFE)
    for kind in ("conventional", "proposed"):
        c = summary[kind]["clearance"]
        assert c["contact"] is False and c["min_clearance"] > 0.0 and "|" in c["pair"]
        assert len(summary[kind]["min_beta"]) > 8  # (62), (63) and the obstacle rows
    assert (out / "clearance.png").stat().st_size > 0
    assert "min clearance" in (out / "summary.md").read_text()
