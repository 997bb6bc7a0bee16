"""Fixtures of the viewer tests: run logs built from the WAM's kinematics (no
simulation, so they are fast), a benchmark folder, and a headless Chromium."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from selfmotion.robot.wam import LOWER, wam7
from selfmotion.sim.log import RunLog

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]  # fmt: skip


def sweep_log(t_final: float = 2.0, dt: float = 1e-3, stop_at: float | None = 1.5,
              label: str = "conventional", phase: float = 0.0) -> RunLog:  # fmt: skip
    """A run in which the WAM sweeps q2 and q4 while q1 runs linearly from -2.0 rad
    into its lower limit -2.6 rad at t = ``stop_at`` (then the log stops there, with
    the joint-limit stop event the safety monitor writes); x is the arm's own
    forward kinematics, x_d a point 5 cm off it."""
    robot = wam7()
    end = stop_at if stop_at is not None else t_final
    t = np.arange(0.0, end + dt / 2, dt)
    s = t / (stop_at if stop_at is not None else t_final)
    q = np.tile(np.array([-2.0, -1.0, -2.0, 2.5, -3.0, 0.0, 0.5]), (t.size, 1))
    q[:, 0] = -2.0 + (LOWER[0] + 2.0) * s
    q[:, 1] = -1.0 + 1.6 * np.sin(np.pi * s + phase)
    q[:, 3] = 2.5 - 1.5 * s
    x = np.stack([robot.forward_kinematics(qk) for qk in q[:: max(1, t.size // 400)]])
    x = np.stack([np.interp(t, t[:: max(1, t.size // 400)][: x.shape[0]], x[:, i])
                  for i in range(3)], axis=1)  # fmt: skip
    log = RunLog.allocate(t.size, 7, 8)
    log.t[:] = t
    log.q[:] = q
    log.qd[:] = np.gradient(q, dt, axis=0)
    log.qd_ref[:] = log.qd
    log.tau[:] = 5.0 * np.sin(q)
    log.w[:] = 1.0 + s[:, None] * np.arange(7)
    log.beta[:] = 0.2 - 0.25 * s[:, None]
    log.x[:] = x
    log.x_d[:] = x + 0.05
    log.e[:] = 0.05
    log.e_n[:] = 0.01
    stop = None
    if stop_at is not None:
        stop = {"time": float(t[-1]), "reason": "joint_limit", "joint": 1, "value": LOWER[0],
                "detail": f"q_1 crossed its lower limit {LOWER[0]:.4f} rad"}  # fmt: skip
    log.meta.update(controller=label, mode="dynamic", dt=dt, t_final=t_final, stop=stop, n=7)
    return log


@pytest.fixture(scope="session")
def run_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A reproduce-like folder: conventional stops at the q1 limit, proposed does not."""
    folder = tmp_path_factory.mktemp("runs")
    sweep_log(label="conventional").save(folder / "conventional.npz")
    sweep_log(stop_at=None, label="proposed", phase=0.5).save(folder / "proposed.npz")
    return folder


@pytest.fixture(scope="session")
def bench_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real ``selfmotion benchmark`` folder (2 scenarios x 2 methods, 0.1 s each)."""
    out = tmp_path_factory.mktemp("bench") / "bench"
    cmd = [sys.executable, "-m", "selfmotion.cli", "benchmark", "--scenarios", "2",
           "--t-final", "0.1", "--workers", "1", "--no-feasibility", "--loop", "python",
           "--no-progress", "--controllers", "conventional", "proposed",
           "--out", str(out)]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return out


@pytest.fixture(scope="session")
def browser() -> Iterator[Any]:
    sync_api = pytest.importorskip("playwright.sync_api")
    pytest.importorskip("viser")
    exe = os.environ.get("SELFMOTION_CHROMIUM", CHROMIUM)
    if not Path(exe).is_file() and shutil.which(exe) is None:
        pytest.skip(f"no Chromium at {exe} (apt-get install chromium)")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS)
        yield b
        b.close()
