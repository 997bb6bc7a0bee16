"""The name-to-arm catalogue: built-in names, URDF files, and what is refused."""

from __future__ import annotations

from pathlib import Path

import pytest

from selfmotion.bench.robots import load_robot
from selfmotion.core.errors import SelfmotionError
from selfmotion.robot.catalogue import builtin_names, load_arm, urdf_path
from selfmotion.scenarios.files import load_scenario
from tests.bench.arm_urdf import URDF


def test_builtin_names_and_the_benchmark_re_export() -> None:
    assert builtin_names() == ("wam", "panda", "ur5", "ur10", "jaco", "tiago")
    assert load_robot is load_arm
    wam = load_arm("wam")
    assert wam.n == 7 and wam.name == "wam7"


def test_a_urdf_file_by_path_or_name(tmp_path: Path) -> None:
    path = tmp_path / "arm.urdf"
    path.write_text(URDF)
    by_path = load_arm(path, ee_frame="tool")
    by_text = load_arm(str(path), ee_frame="tool")
    assert by_path.n == by_text.n > 0


def test_unknown_names_and_misplaced_frames_are_refused() -> None:
    with pytest.raises(SelfmotionError, match=r"one of wam, panda, .* or a URDF / MJCF file"):
        load_arm("ur6")
    with pytest.raises(SelfmotionError, match="only used with a robot file"):
        load_arm("wam", ee_frame="tool")
    with pytest.raises(SelfmotionError, match="no URDF file"):
        urdf_path("wam")


def test_scenario_files_name_arms_from_the_catalogue(tmp_path: Path) -> None:
    f = tmp_path / "s.toml"
    body = (
        't_final = 0.5\n\n[robot]\nname = "{name}"\n\n[start]\n'
        "q0 = [0.0, 0.5, 0.0, 1.5, 0.0, 0.3, 0.0]\n\n[trajectory]\n"
        'type = "line"\nstart = [0.3, 0.0, 0.5]\nend = [0.4, 0.2, 0.4]\nperiod = 6.0\n'
    )
    f.write_text(body.format(name="wam"))
    assert load_scenario(f).robot.n == 7
    f.write_text(body.format(name="ur6"))
    with pytest.raises(SelfmotionError, match=r"robot\.name must be 'wam' or 'panda' or 'ur5'"):
        load_scenario(f)


@pytest.mark.parametrize(
    ("name", "n", "kinds", "frame"),
    [
        ("panda", 7, ("revolute",) * 7, "panda_hand_tcp"),
        ("ur5", 6, ("revolute",) * 6, "tool0"),
        ("ur10", 6, ("revolute",) * 6, "tool0"),
        ("jaco", 6, ("continuous", "revolute", "revolute", "continuous", "revolute",
                     "continuous"), "j2s6s200_end_effector"),
        ("tiago", 8, ("prismatic",) + ("revolute",) * 7, "arm_tool_link"),
    ],
)  # fmt: skip
def test_catalogue_entries_load(name: str, n: int, kinds: tuple[str, ...], frame: str) -> None:
    """Every catalogue arm loads with its joints, kinds and frame, and packs for the
    compiled kernels (SerialChain)."""
    from selfmotion.robot.catalogue import describe
    from selfmotion.robot.chain import SerialChain

    robot = load_arm(name)
    assert (robot.n, robot.joint_kinds, robot.ee_frame, robot.name) == (n, kinds, frame, name)
    assert SerialChain.from_model(robot).n == n
    d = describe(name)
    assert d["joints"] == n and len(str(d["kinds"])) == n
