"""The spec flags that compile rare features in or out (control.variants): the
string round trip, the general default, and the packers setting each flag from
what they pack (so a flag is never off for a run that has its feature)."""

from __future__ import annotations

import ast
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import selfmotion
from selfmotion.control.build import build_controller
from selfmotion.control.dispatch import make_spec, parse_spec, with_kernel
from selfmotion.control.pack import pack_controller, pack_plant
from selfmotion.robot.model import RobotModel
from selfmotion.scenarios.paper import paper_scenario
from selfmotion.subtasks.joint_limits import JointLimitSubtask
from selfmotion.tasks.pose import PoseTask
from tests.bench.arm_urdf import URDF


@pytest.mark.parametrize("flags", [(0, 0, 0, 0, 0), (1, 0, 1, 0, 1), (0, 1, 0, 1, 0), (1,) * 5])
def test_a_spec_string_round_trips(flags: tuple[int, ...]) -> None:
    d, c, m, j, t = (bool(f) for f in flags)
    s = parse_spec(make_spec(None, d, c, m, j, t))
    assert (s.distance, s.contact, s.manipulability, s.prismatic, s.pose) == (d, c, m, j, t)
    assert s.generic
    again = parse_spec(with_kernel(s, None, not c))
    assert again.contact is (not c) and again.pose is t and again.prismatic is j


def test_a_spec_without_the_new_flags_reads_as_the_general_code() -> None:
    s = parse_spec("*|d1|c0")
    assert s.distance and not s.contact
    assert s.manipulability and s.prismatic and s.pose


def test_the_paper_controller_packs_without_prismatic_or_pose_code() -> None:
    sc = paper_scenario()
    packed = pack_controller(build_controller(sc, "proposed"))
    assert not isinstance(packed, str)
    s = parse_spec(packed.spec())
    assert s.manipulability  # (63) is one of the paper's subtasks
    assert not s.prismatic and not s.pose and not s.distance
    assert not pack_plant(sc.robot).prismatic


def test_joint_limits_alone_pack_without_the_manipulability_code() -> None:
    ctrl = build_controller(paper_scenario(), "dls")
    ctrl.subtasks = [s for s in ctrl.subtasks if isinstance(s, JointLimitSubtask)]
    packed = pack_controller(ctrl)
    assert not isinstance(packed, str)
    assert not parse_spec(packed.spec()).manipulability


def test_a_pose_task_packs_with_the_pose_code() -> None:
    sc = replace(paper_scenario(), task=PoseTask(kind="pose"))
    packed = pack_controller(build_controller(sc, "dls"))
    assert not isinstance(packed, str)
    assert parse_spec(packed.spec()).pose


def test_a_prismatic_joint_packs_with_the_mixed_dynamics(tmp_path: Path) -> None:
    from selfmotion.robot.urdf import load_urdf

    path = tmp_path / "arm.urdf"
    path.write_text(URDF)
    robot: RobotModel = load_urdf(path, "finger")
    assert "prismatic" in robot.joint_kinds
    sc = replace(paper_scenario(), robot=robot, q0=np.zeros(robot.n), qd0=np.zeros(robot.n),
                 k_gain=40.0)  # fmt: skip
    packed = pack_controller(build_controller(sc, "dls"))
    assert not isinstance(packed, str), packed
    assert parse_spec(packed.spec()).prismatic
    assert pack_plant(robot).prismatic


def test_every_overload_compiles_with_the_numpy_error_model() -> None:
    """As tests/test_kernel_flags.py for njit: an overload's implementation inlines
    njit code, which must divide as it does inlined into its usual callers."""
    wrong = []
    for path in sorted(Path(selfmotion.__file__).parent.rglob("*.py")):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if not isinstance(node, ast.FunctionDef):
                continue
            for dec in node.decorator_list:
                if isinstance(dec, ast.Call) and getattr(dec.func, "id", None) == "overload":
                    if not any(k.arg == "jit_options" for k in dec.keywords):
                        wrong.append(f"{path.name}:{node.name}")
    assert wrong == [], f"overloads without jit_options (error_model numpy): {wrong}"
