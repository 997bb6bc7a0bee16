"""control.prewarm: a child process compiles a kernel into the disk cache this one loads."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from selfmotion.control import prewarm

ROOT = Path(__file__).resolve().parents[2]


def test_it_is_off_when_asked_or_with_one_cpu(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(prewarm.ENV_VAR, "0")
    assert not prewarm.enabled()
    from tests.prewarm_kernel import zero_kernel

    assert prewarm.start([zero_kernel]) is None
    monkeypatch.setenv(prewarm.ENV_VAR, "1")
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0})
    assert not prewarm.enabled()


@pytest.mark.slow
def test_the_child_writes_the_cache_that_a_later_process_loads(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "nbc"))
    monkeypatch.setenv(prewarm.ENV_VAR, "1")
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1})
    monkeypatch.chdir(ROOT)  # the child imports tests.prewarm_kernel from here
    from tests.prewarm_kernel import zero_kernel

    handle = prewarm.start([zero_kernel])
    assert handle is not None
    try:
        prewarm.wait_for(zero_kernel)
        assert handle.done == {"tests.prewarm_kernel:zero_kernel"}
        assert handle.process.wait(timeout=60) == 0
    finally:
        prewarm._RUNNING.remove(handle)
        handle.stop()
    # a new process finds the machine code on disk: a cache hit, no compile
    probe = (
        "from tests.prewarm_kernel import zero_kernel as k\n"
        "from selfmotion.control.dispatch import KERNEL_SIGNATURE as s\n"
        "k.compile(tuple(s.args))\n"
        "print(sum(k.stats.cache_hits.values()), sum(k.stats.cache_misses.values()))\n"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True, timeout=120, cwd=ROOT)  # fmt: skip
    assert out.stdout.split() == ["1", "0"]


def test_waiting_on_a_child_that_fails_returns(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1})
    handle = prewarm.Prewarm(["no.such.module:kernel"])
    try:
        handle.wait_for("no.such.module:kernel")  # returns once the child has exited
        assert handle.process.returncode != 0
        assert handle.done == set()
    finally:
        handle.stop()
