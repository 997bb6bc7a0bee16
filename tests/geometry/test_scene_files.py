"""The [scene] table of scenario files: parsed into Scenario.scene, checked."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.scenarios.files import load_scenario
from tests.bench.test_scenarios import PAPER_TOML

SCENE_TOML = """
[[scene.obstacles]]
kind = "sphere"
name = "ball"
position = [0.387, 0.18, 0.46]
radius = 0.05

[[scene.obstacles]]
kind = "box"
position = [0.5, -0.3, 0.2]
size = [0.2, 0.1, 0.3]
rpy = [0.0, 0.0, 0.5]

[[scene.obstacles]]
kind = "capsule"
position = [-0.3, 0.3, 0.6]
radius = 0.04
length = 0.5
quaternion = [0.0, 1.0, 0.0, 0.0]
"""


def _load(tmp_path: Path, text: str):  # type: ignore[no-untyped-def]
    p = tmp_path / "s.toml"
    p.write_text(text)
    return load_scenario(p)


def test_no_scene_by_default(tmp_path: Path) -> None:
    assert _load(tmp_path, PAPER_TOML).scene is None


def test_scene_is_parsed(tmp_path: Path) -> None:
    sc = _load(tmp_path, PAPER_TOML + SCENE_TOML)
    assert sc.scene is not None
    assert sc.scene.names == ["ball", "box2", "capsule3"]
    ball, box, cap = sc.scene.obstacles
    assert ball.radius == 0.05 and ball.position == (0.387, 0.18, 0.46)
    assert box.size == (0.2, 0.1, 0.3)
    assert np.allclose(box.quaternion, (np.cos(0.25), 0.0, 0.0, np.sin(0.25)))
    assert (cap.radius, cap.length, cap.quaternion) == (0.04, 0.5, (0.0, 1.0, 0.0, 0.0))


@pytest.mark.parametrize(
    ("old", "new", "words"),
    [
        ("radius = 0.05", "radius = -0.05", ["scene.obstacles[1].radius", "-0.05"]),
        ("radius = 0.05", "radius = nan", ["scene.obstacles[1].radius", "nan"]),
        ("size = [0.2, 0.1, 0.3]", "size = [300.0, 0.1, 0.3]", ["scene.obstacles[2].size", "300"]),
        ("position = [0.5, -0.3, 0.2]", "position = [500, -300, 200]", ["position", "mm"]),
        ("rpy = [0.0, 0.0, 0.5]", "rpy = [0.0, 0.0, 90.0]", ["scene.obstacles[2]", "rpy", "rad"]),
        ('kind = "sphere"', 'kind = "cone"', ["scene.obstacles[1].kind", "cone"]),
        ("radius = 0.05", "radius = 0.05\nsize = [1, 1, 1]", ["unknown key 'size'"]),
        ("length = 0.5", "", ["missing", "scene.obstacles[3].length"]),
        ("quaternion = [0.0, 1.0, 0.0, 0.0]", "quaternion = [0.0, 2.0, 0.0, 0.0]", ["quaternion"]),
        ('name = "ball"', 'name = "capsule3"', ["unique", "capsule3"]),
        ("[[scene.obstacles]]", "[scene]\nwalls = 1\n[[scene.obstacles]]", ["walls"]),
    ],
)
def test_bad_scenes_name_the_key(tmp_path: Path, old: str, new: str, words: list[str]) -> None:
    text = PAPER_TOML + SCENE_TOML.replace(old, new, 1)
    with pytest.raises(SelfmotionError) as err:
        _load(tmp_path, text)
    msg = str(err.value)
    assert str(tmp_path) in msg
    for w in words:
        assert w in msg, msg
