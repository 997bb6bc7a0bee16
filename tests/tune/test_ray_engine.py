"""The Ray engine: the engine contract on a local Ray, its start and shutdown,
bad addresses, the same small tuning as the serial engine (through ``tune`` and
``selfmotion tune --engine ray``), Ctrl-C leaving the queued candidates unrun, and a
terminal's Ctrl-C on ``selfmotion tune --engine ray`` in a child process."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from selfmotion.cli import main
from selfmotion.core.errors import SelfmotionError
from selfmotion.tune.functions import rastrigin
from selfmotion.tune.parallel import RayEngine, SerialEngine, make_engine
from selfmotion.tune.tuner import TuningResult, tune
from tests.tune.progress import read_until_first_run
from tests.tune.test_parallel import POINTS, SETTINGS, SPEC

ray = pytest.importorskip("ray")
pytestmark = pytest.mark.slow  # every test here starts or uses a local Ray (seconds)

SRC = Path(__file__).parents[2] / "src"
# SPEC and SETTINGS as command-line flags (t_final 0.15 s, sec51, tol 1 m, seed 3).
CLI_QUICK = ["--t-final", "0.15", "--projection", "sec51", "--error-tolerance", "1",
             "--restarts", "2", "--initial-length", "2", "--max-length", "4", "--seed", "3"]


def _check_contract(engine: RayEngine) -> None:
    done: list[int] = []
    out = engine.map(rastrigin, POINTS, lambda i, r: done.append(i))
    assert out == [rastrigin(x) for x in POINTS]
    assert sorted(done) == list(range(len(POINTS)))


def test_a_local_ray_is_started_here_and_shut_down_on_close() -> None:
    assert not ray.is_initialized()
    engine = make_engine("ray", 2)
    assert isinstance(engine, RayEngine)
    with engine:
        assert ray.is_initialized() and engine.workers == 2
        _check_contract(engine)
    assert not ray.is_initialized()
    with pytest.raises(SelfmotionError, match="closed"):
        engine.map(rastrigin, POINTS)


@pytest.mark.parametrize(
    "address, words",
    [("127.0.0.1:1", "no Ray cluster answers at 127.0.0.1:1"),
     ("ray://127.0.0.1:1", "no Ray cluster answers"),
     ("headnode", "host:port")],
)
def test_a_bad_address_fails_at_once_with_one_message(address: str, words: str) -> None:
    with pytest.raises(SelfmotionError, match=words):
        make_engine("ray", address=address)
    assert not ray.is_initialized()


@pytest.fixture(scope="module")
def engine() -> Iterator[RayEngine]:
    with RayEngine(workers=2) as e:
        yield e


@pytest.fixture(scope="module")
def serial_tuning() -> TuningResult:
    return tune(SPEC, SETTINGS, SerialEngine())


def test_small_tuning_on_a_local_ray_matches_serial(
    engine: RayEngine, serial_tuning: TuningResult
) -> None:
    res = tune(SPEC, SETTINGS, engine)
    assert np.array_equal(res.best_z, serial_tuning.best_z)
    assert res.best is not None and serial_tuning.best is not None
    assert res.best.value == serial_tuning.best.value
    assert res.status == "budget" and res.evaluations == 8 == len(res.runs)
    assert [r.z for r in res.runs] == [r.z for r in serial_tuning.runs]


def test_a_ray_session_already_open_is_used_and_left_running(engine: RayEngine) -> None:
    with RayEngine(workers=5) as inner:  # workers is the running session's, not 5
        assert inner.workers == 2
        _check_contract(inner)
    assert ray.is_initialized()
    _check_contract(engine)


@dataclass(frozen=True)
class _Held:
    """Candidate 0 returns at once; the others wait for ``folder/release``,
    then leave ``folder/ran-i``. A cancelled task never leaves its file."""

    folder: str

    def __call__(self, x: np.ndarray) -> float:
        i = int(x[0])
        if i > 0:
            release = Path(self.folder) / "release"
            deadline = time.monotonic() + 60.0
            while not release.exists() and time.monotonic() < deadline:
                time.sleep(0.01)
            (Path(self.folder) / f"ran-{i}").touch()
        return float(i)


def test_ctrl_c_leaves_the_queued_candidates_unrun(engine: RayEngine, tmp_path: Path) -> None:
    """2 CPUs: at the stop candidates 1 and 2 hold them (waiting for the release)
    and 3..7 wait. Those must never run; the two running ones may finish."""
    xs = [np.array([float(i)]) for i in range(8)]
    done: list[int] = []

    def ctrl_c(i: int, r: float) -> None:
        done.append(i)
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        engine.map(_Held(str(tmp_path)), xs, ctrl_c)
    assert done == [0]
    (tmp_path / "release").touch()
    _check_contract(engine)  # the session still works after the interrupt
    time.sleep(1.0)  # 100 poll periods for a wrongly started candidate to show up
    ran = {int(p.name.split("-")[1]) for p in tmp_path.glob("ran-*")}
    assert ran <= {1, 2}


def _cli(out: Path, *extra: str, **kw: object) -> subprocess.Popen[str]:
    env = dict(os.environ, PYTHONPATH=str(SRC))
    env.pop("RAY_ADDRESS", None)
    return subprocess.Popen(
        [sys.executable, "-m", "selfmotion.cli", "tune", "--engine", "ray", "--workers", "2",
         "--out", str(out), *CLI_QUICK, *extra],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        **kw,  # type: ignore[call-overload]
    )


def test_selfmotion_tune_engine_ray_end_to_end(
    engine: RayEngine, serial_tuning: TuningResult, tmp_path: Path
) -> None:
    """In this process, so on the session of ``engine`` (the child-process test
    below covers a command that starts and stops its own Ray)."""
    out = tmp_path / "r"
    assert main(["tune", "--engine", "ray", "--out", str(out), "--budget", "8",
                 "--no-progress", *CLI_QUICK]) == 0
    data = json.loads((out / "tuning.json").read_text())
    assert data["engine"] == "ray" and data["workers"] == engine.workers == 2
    assert data["status"] == "budget" and data["evaluations"] == 8
    assert serial_tuning.best is not None
    assert np.array_equal(data["best_z"], serial_tuning.best_z)
    assert data["cost"] == serial_tuning.best.value
    assert (out / "convergence.png").stat().st_size > 10_000
    assert ray.is_initialized()


def test_ctrl_c_at_the_terminal_stops_a_ray_tuning_cleanly(tmp_path: Path) -> None:
    """SIGINT to the whole process group, as a terminal's Ctrl-C sends it (Ray's
    own processes get it too)."""
    out = tmp_path / "c"
    proc = _cli(out, "--restarts", "4", start_new_session=True)
    seen = read_until_first_run(proc)
    os.killpg(proc.pid, signal.SIGINT)
    stdout, rest = proc.communicate(timeout=60)
    stderr = seen + rest
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    data = json.loads((out / "tuning.json").read_text())
    assert data["status"] == "interrupted" and data["runs"] >= 1
    assert "status: interrupted" in stdout
