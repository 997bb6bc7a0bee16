"""Every script in examples/ runs (on a short horizon, in this process)."""

from __future__ import annotations

import importlib.util
import runpy
import sys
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
        "obstacle_scene",
        "own_compiled_method",
        "own_method",
        "own_urdf_arm",
        "paper_scenario",
        "realtime_mujoco",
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


@pytest.mark.slow
def test_own_compiled_method_runs_on_the_compiled_loop_and_the_realtime_step(
    capsys: pytest.CaptureFixture[str],
) -> None:
    # imported under its own name, as `python examples/own_compiled_method.py` is as
    # __main__: the compiled step finds a user's kernel again by module and name
    spec = importlib.util.spec_from_file_location(
        "own_compiled_method", EXAMPLES / "own_compiled_method.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["own_compiled_method"] = module
    try:
        spec.loader.exec_module(module)
        module.main(SHORT)  # loop="compiled" raises if the method had no compiled form
    finally:
        sys.modules.pop("own_compiled_method", None)
        if "compiled_centering" in registry.names():
            registry.unregister("compiled_centering")
    out = capsys.readouterr().out.splitlines()
    compiled = next(line for line in out if "compiled loop:" in line)
    python = next(line for line in out if "python loop:" in line)
    assert "completed" in compiled
    assert compiled.split("final")[1] == python.split("final")[1]  # same error to 0.01 mm
    assert any(line.startswith("real-time step: status OK") for line in out)


def test_realtime_mujoco(capsys: pytest.CaptureFixture[str]) -> None:
    if importlib.util.find_spec("selfmotion.control.realtime") is None:
        pytest.skip("selfmotion.control.realtime (RealtimeController) is not on this branch yet")
    load("realtime_mujoco")["main"](0.02)
    out = capsys.readouterr().out
    assert "controller status:" in out and "safety:" in out
