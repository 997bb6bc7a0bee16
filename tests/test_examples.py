"""Every script in examples/ runs (on a short horizon, in this process)."""

from __future__ import annotations

import importlib.util
import runpy
from pathlib import Path
from typing import Any

import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.methods import registry
from selfmotion.robot.catalogue import urdf_path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SHORT = 0.2  # s of simulated time per run


def load(name: str) -> dict[str, Any]:
    """The example's globals, as if imported (its ``__main__`` block does not run)."""
    return runpy.run_path(str(EXAMPLES / f"{name}.py"), run_name=f"example_{name}")


def test_every_example_has_a_docstring_and_a_test() -> None:
    scripts = sorted(p.stem for p in EXAMPLES.glob("*.py"))
    assert scripts == [
        "obstacle_scene", "own_method", "own_urdf_arm", "paper_scenario", "realtime_mujoco"
    ]
    for name in scripts:
        text = (EXAMPLES / f"{name}.py").read_text()
        assert text.startswith('"""'), name


@pytest.mark.slow
def test_obstacle_scene_is_importable() -> None:
    # running it renders with MuJoCo (slow); its scene file and the MJCF it builds
    # are checked in tests/test_mujoco_scene.py
    assert callable(load("obstacle_scene")["main"])


def test_paper_scenario(capsys: pytest.CaptureFixture[str]) -> None:
    load("paper_scenario")["main"](SHORT)
    out = capsys.readouterr().out
    assert "conventional:" in out and "proposed:" in out and "cost C" in out


def test_own_urdf_arm(capsys: pytest.CaptureFixture[str]) -> None:
    try:
        urdf_path("panda")
    except SelfmotionError as exc:  # example-robot-data is not installed
        pytest.skip(str(exc))
    load("own_urdf_arm")["main"](SHORT)
    out = capsys.readouterr().out
    assert out.startswith("panda: 7 joints") and "proposed:" in out and "dls:" in out


def test_own_method(capsys: pytest.CaptureFixture[str]) -> None:
    try:
        load("own_method")["main"](SHORT)
    finally:
        if "joint_centering" in registry.names():
            registry.unregister("joint_centering")
    out = capsys.readouterr().out
    assert "joint_centering: completed" in out


def test_realtime_mujoco(capsys: pytest.CaptureFixture[str]) -> None:
    if importlib.util.find_spec("selfmotion.control.realtime") is None:
        pytest.skip("selfmotion.control.realtime (RealtimeController) is not on this branch yet")
    load("realtime_mujoco")["main"](0.02)
    out = capsys.readouterr().out
    assert "controller status:" in out and "safety:" in out
