"""A short benchmark on each kind of arm a user brings (issue 20): continuous joints
(the Jaco), a prismatic lift inside a mobile robot (TIAGo), a catalogue arm (UR5),
a sub-chain of a larger URDF (--base-frame) and a MuJoCo model (MJCF)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from selfmotion.bench.config import BenchmarkConfig
from selfmotion.bench.runner import run_benchmark
from selfmotion.scenarios.generate import GeneratorSettings

TWO_BRANCH = Path(__file__).parents[1] / "robot" / "data" / "two_branch.urdf"


def _wam_xml(tmp: Path) -> str:
    from selfmotion.mujoco.mjcf import wam7_mjcf

    path = tmp / "wam.xml"
    path.write_text(wam7_mjcf())
    return str(path)


@pytest.mark.parametrize(
    ("robot", "ee", "base"),
    [
        ("jaco", None, None),
        ("tiago", None, None),
        ("ur5", None, None),
        (str(TWO_BRANCH), "tool", "torso"),
        ("mjcf", "ee", None),
    ],
)
def test_a_short_benchmark_runs(
    robot: str, ee: str | None, base: str | None, tmp_path: Path
) -> None:
    spec = _wam_xml(tmp_path) if robot == "mjcf" else robot
    cfg = BenchmarkConfig(
        robot=spec, ee_frame=ee, base_frame=base, scenarios=2, controllers=("dls",),
        workers=1, generator=GeneratorSettings(t_final=1.0),
    )  # fmt: skip
    result = run_benchmark(cfg, progress=False)
    assert len(result.rows) == 2
    for row in result.rows:
        assert np.isfinite(float(row["final_error"]))
