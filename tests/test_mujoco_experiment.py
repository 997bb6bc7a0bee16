"""``selfmotion experiment`` end to end on a short horizon, with and without GL."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from selfmotion.cli import main
from selfmotion.mujoco import render
from selfmotion.mujoco.mjcf import build_wam7_model
from selfmotion.mujoco.render import ArmScene, RenderUnavailable, make_renderer
from selfmotion.robot.wam import FAULT_CURRENT_A

SHORT = ["--t-final", "0.06"]
REPRODUCE_FIELDS = (
    "status", "stop_time", "stop_reason", "stop_joint", "min_beta", "min_limit_margin",
    "final_error", "cost_C", "t_end", "wall_time",
)  # fmt: skip
COMMON = ("fig6a.png", "fig6b.png", "fig7.png", "currents.png", "summary.json", "summary.md")


def _gl_available() -> bool:
    try:
        make_renderer(build_wam7_model(), 32, 24).close()
    except RenderUnavailable:
        return False
    return True


def _summary(out: Path) -> dict[str, Any]:
    data: dict[str, Any] = json.loads((out / "summary.json").read_text())
    return data


@pytest.mark.slow
def test_experiment_writes_everything(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    if not _gl_available():
        pytest.skip("no OpenGL backend (EGL/OSMesa) on this machine")
    out = tmp_path / "exp"
    assert main(["experiment", "--out", str(out), *SHORT]) == 0
    for name in (*COMMON, "fig8.png", "motion.gif", "conventional.npz", "proposed.npz"):
        assert (out / name).stat().st_size > 0, name
    summary = _summary(out)
    assert summary["mode"] == "mujoco" and summary["render"]["status"] == "ok"
    assert summary["plant"]["fault_current_A"] == FAULT_CURRENT_A
    for kind in ("conventional", "proposed"):
        s = summary[kind]
        for key in (*REPRODUCE_FIELDS, "fault", "peak_current", "first_overcurrent"):
            assert key in s, key
        assert (s["fault"] is None) == (s["status"] == "completed")
        assert len(s["min_beta"]) == 8 and len(s["peak_current"]) == 7
    assert "0.512" in capsys.readouterr().out  # the paper's figure is shown beside ours
    from PIL import Image

    with Image.open(out / "motion.gif") as gif:
        assert gif.size[0] == 2 * gif.size[1] * 4 // 3  # two 4:3 panels side by side


@pytest.mark.slow
def test_literal_fault_rule_stops_both_at_the_start(tmp_path: Path) -> None:
    """With the instantaneous 3.91 A rule the start-up current trips both runs."""
    out = tmp_path / "literal"
    flags = ["--fault-filter", "0", "--no-render"]
    assert main(["experiment", "--out", str(out), *SHORT, *flags]) == 0
    summary = _summary(out)
    for kind in ("conventional", "proposed"):
        s = summary[kind]
        assert s["status"] == "stopped" and s["fault"]["reason"] == "motor_current_fault"
        assert abs(s["fault"]["value"]) > FAULT_CURRENT_A
        assert s["fault"]["time"] <= summary["dt"]
        first = s["first_overcurrent"]
        assert first is not None and first["motor"] == s["fault"]["motor"]
    assert summary["render"]["status"] == "skipped"
    assert not (out / "fig8.png").exists()


@pytest.mark.slow
def test_render_failure_is_reported_and_the_rest_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture
) -> None:
    def no_gl(*args: object, **kwargs: object) -> None:
        raise RuntimeError("simulated: no EGL display")

    monkeypatch.setattr(render.mujoco, "Renderer", no_gl)  # the mujoco module itself
    out = tmp_path / "nogl"
    assert main(["experiment", "--out", str(out), *SHORT]) == 0
    for name in COMMON:
        assert (out / name).stat().st_size > 0, name
    assert not (out / "fig8.png").exists() and not (out / "motion.gif").exists()
    summary = _summary(out)
    assert summary["render"]["status"] == "unavailable"
    assert "simulated: no EGL display" in summary["render"]["message"]
    err = capsys.readouterr().err
    assert "rendering is unavailable" in err and "MUJOCO_GL" in err


def test_scene_draws_the_target_path() -> None:
    if not _gl_available():
        pytest.skip("no OpenGL backend (EGL/OSMesa) on this machine")
    scene = ArmScene(build_wam7_model(), 96, 72)
    try:
        q = np.zeros(7)
        plain = scene.frame(q)
        path = np.array([[-0.2, 0.3, 0.1], [-0.1, 0.3, 0.3], [0.0, 0.3, 0.5]])
        drawn = scene.frame(q, ghosts=[q + 0.3], path=path, target=path[1])
    finally:
        scene.close()
    assert plain.shape == (72, 96, 3) and plain.dtype == np.uint8
    assert np.abs(drawn.astype(int) - plain.astype(int)).sum() > 0
    green = (drawn[..., 1].astype(int) - drawn[..., 0].astype(int)) > 60
    assert green.any()  # the path is drawn in green


@pytest.mark.parametrize(
    "flags",
    [["--substeps", "0"], ["--payload", "-1"], ["--fault-filter", "-0.1"], ["--dt", "0"]],
)
def test_bad_input_exits_2(tmp_path: Path, flags: list[str], capsys: pytest.CaptureFixture) -> None:
    assert main(["experiment", "--out", str(tmp_path / "bad"), *SHORT, *flags]) == 2
    assert capsys.readouterr().err.startswith("selfmotion: error:")


def test_motors_off_after_a_stop_falls_under_gravity() -> None:
    from selfmotion.mujoco.run import ExperimentConfig, run_on_mujoco
    from selfmotion.scenarios.paper import paper_scenario

    scenario = paper_scenario(dt=2e-3).with_(t_final=0.1)
    literal = ExperimentConfig(fault_filter=0.0)  # trips in the first control step
    run = run_on_mujoco(scenario, "conventional", config=literal, coast_time=0.1)
    assert run.result.status == "stopped" and run.coast is not None
    coast = run.coast
    assert coast.t.size == 51 and np.all(np.isfinite(coast.q))
    assert coast.t[0] == pytest.approx(run.result.log.t[-1])
    assert np.abs(coast.q[-1] - coast.q[0]).max() > 1e-2  # nothing holds the arm up
    # a completed run has nothing to coast
    done = run_on_mujoco(scenario.with_(t_final=0.02), "proposed", coast_time=0.1)
    assert done.result.status == "completed" and done.coast is None
