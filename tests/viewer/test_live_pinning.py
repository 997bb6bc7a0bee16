"""Keeping the live viewer off the control loop's core: LiveViewer(cpus=...) and
pin_this_process (examples/realtime_mujoco.py --cpu N)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.viewer.live import LiveViewer, allowed_cpus, pin_this_process

pytestmark = pytest.mark.skipif(
    not hasattr(os, "sched_setaffinity"), reason="core pinning is Linux-only"
)

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "realtime_mujoco.py"


@pytest.mark.parametrize(
    ("cpus", "words"),
    [
        (set(), "no core given"),
        ({10_000}, "core(s) [10000] not available to this process"),
        ({-1}, "core(s) [-1] not available"),
        ({"0"}, "core '0' is not an integer"),
        ({True}, "core True is not an integer"),
    ],
)
def test_bad_cores_are_refused_before_anything_starts(cpus: set[object], words: str) -> None:
    before = allowed_cpus()
    with pytest.raises(SelfmotionError) as info:
        pin_this_process(cpus)  # type: ignore[arg-type]
    assert words in str(info.value)
    with pytest.raises(SelfmotionError) as info:
        LiveViewer("wam", cpus=cpus)  # type: ignore[arg-type]
    assert words in str(info.value)
    assert allowed_cpus() == before


def test_pinning_this_process_changes_its_cores_and_returns_the_old_ones() -> None:
    before = allowed_cpus()
    one = max(before)
    try:
        assert pin_this_process({one}) == before
        assert os.sched_getaffinity(0) == {one}
    finally:
        os.sched_setaffinity(0, before)


@pytest.mark.slow
def test_the_viewer_process_runs_on_the_cores_it_is_given() -> None:
    pytest.importorskip("viser")
    one = min(allowed_cpus())
    with LiveViewer("wam", port=0, cpus={one}) as viewer:
        assert viewer.cpus == {one}
        assert viewer._proc.pid is not None
        assert os.sched_getaffinity(viewer._proc.pid) == {one}
    assert os.sched_getaffinity(0) == allowed_cpus()  # this process is left as it was


def test_the_example_refuses_a_core_it_does_not_have() -> None:
    out = subprocess.run(
        [sys.executable, str(EXAMPLE), "--t-final", "0.01", "--cpu", "10000"],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "SELFMOTION_PREWARM": "0"},
    )
    assert out.returncode != 0
    lines = out.stderr.strip().splitlines()
    assert lines and lines[-1].startswith("realtime_mujoco: --cpu: core(s) [10000]"), out.stderr
