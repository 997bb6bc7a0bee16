"""Ctrl-C stops ``selfmotion feasibility`` even inside an IPOPT solve.

CasADi's IPOPT interface catches the KeyboardInterrupt of a SIGINT and
returns the status ``NonIpopt_Exception_Thrown``: before
``selfmotion.core.interrupts.surfaced_sigint`` the oracle took that aborted
solve for a result, cached a verdict from it and went on to the next
scenario, so the command ran to its end with exit 0. Here the command is
interrupted once its first verdict is in the cache, as a terminal's Ctrl-C
would (the whole process group), on one worker and on two.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

import selfmotion
from selfmotion.core.manifest import read_manifest

pytest.importorskip("casadi")

SRC = Path(selfmotion.__file__).resolve().parents[1]
SCENARIOS = 200  # far more than are solved before the signal
ABORTED = ("NonIpopt_Exception_Thrown", "User_Requested_Stop")


@pytest.mark.slow  # about 10 s: the interpreter, casadi's functions, a few solves
@pytest.mark.parametrize("workers", [1, 2])
def test_ctrl_c_mid_solve_stops_the_oracle_and_caches_no_aborted_solve(
    tmp_path: Path, workers: int
) -> None:
    out, cache = tmp_path / "out", tmp_path / "cache"
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(SRC), env.get("PYTHONPATH", "")])
    proc = subprocess.Popen(
        [sys.executable, "-m", "selfmotion.cli", "feasibility", "--scenarios", str(SCENARIOS),
         "--t-final", "0.5", "--knots", "10", "--workers", str(workers),
         "--cache-dir", str(cache), "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, text=True,
        start_new_session=True,  # its own process group, as a terminal's job is
    )
    deadline = time.monotonic() + 120.0
    while not (cache.exists() and any(cache.glob("*.json"))):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no verdict in 120 s"
        time.sleep(0.05)
    time.sleep(0.3)  # into the next scenario's solves
    sent = time.monotonic()
    os.killpg(proc.pid, signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    stopped_in = time.monotonic() - sent
    assert proc.returncode == 130, (proc.returncode, stderr[-2000:])
    assert "Traceback" not in stderr, stderr[-2000:]
    assert "interrupted" in stderr
    assert stopped_in < 20.0, f"took {stopped_in:.1f} s to stop"
    manifest = read_manifest(out)
    assert manifest is not None and manifest["status"] == "interrupted"
    data = json.loads((out / "feasibility.json").read_text())
    assert data["interrupted"] is True
    assert 0 < data["decided"] == len(data["rows"]) < SCENARIOS
    assert f"{len(data['rows'])} of {SCENARIOS} scenarios" in stdout
    cached = [json.loads(p.read_text()) for p in cache.glob("*.json")]
    assert len(cached) >= len(data["rows"])
    assert not [c for c in cached if c.get("ipopt_status") in ABORTED], cached
    assert not [r for r in data["rows"] if r.get("ipopt_status") in ABORTED]


@pytest.mark.slow  # about 5 s: casadi's functions for a 4 s scenario, one solve
def test_a_sigint_inside_ipopt_raises_and_caches_nothing(tmp_path: Path) -> None:
    """In process, on a 4 s scenario (its solves take seconds, so the signal lands
    inside IPOPT): check_one raises KeyboardInterrupt and writes no cache entry.
    Before surfaced_sigint it returned a verdict from the aborted solve and cached it."""
    from selfmotion.bench import feasibility_batch as batch
    from selfmotion.feasibility.oracle_settings import OracleSettings
    from selfmotion.scenarios.generate import GeneratorSettings

    job = batch.make_jobs("wam", None, 1, 0, GeneratorSettings(t_final=4.0), OracleSettings(),
                          tmp_path, True)[0]
    batch._oracle(job.robot, job.ee_frame, job.settings)  # built before the clock starts
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    try:
        timer.start()
        with pytest.raises(KeyboardInterrupt):
            batch.check_one(job)
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    assert not list(tmp_path.glob("*.json"))
