"""``selfmotion tune``: outputs, bad input, and a clean Ctrl-C."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from selfmotion.cli import main
from selfmotion.commands.common import load_z
from selfmotion.fuzzy.membership import Z_LOWER, Z_UPPER
from selfmotion.tune.cost import CostSpec, ScenarioSource
from selfmotion.tune.functions import sphere
from selfmotion.tune.parallel import SerialEngine
from selfmotion.tune.tuner import GracefulInterrupt, tune
from selfmotion.tune.udeas import UdeasSettings
from tests.tune.progress import read_until_first_run

QUICK = ["--t-final", "0.15", "--projection", "sec51", "--error-tolerance", "1",
         "--no-progress"]


def test_writes_tuning_json_and_convergence_png(tmp_path: Path) -> None:
    out = tmp_path / "t"
    code = main(["tune", "--budget", "6", "--restarts", "2", "--max-length", "4",
                 "--workers", "1", "--out", str(out), *QUICK])
    assert code == 0
    data = json.loads((out / "tuning.json").read_text())
    z = load_z(out / "tuning.json")
    assert np.all(z >= Z_LOWER) and np.all(z <= Z_UPPER)
    assert data["evaluations"] == 6 and data["status"] == "budget" and data["feasible"] is True
    runs = (out / "runs.csv").read_text().splitlines()
    assert len(runs) == 1 + 6
    assert data["cost"] == min(float(r.split(",")[6]) for r in runs[1:])
    assert [h[1] for h in data["history"]][-1] == data["cost"]
    assert (out / "convergence.png").stat().st_size > 10_000
    assert data["cost_spec"]["options"]["projection"] == "sec51"
    spread = data["robustness"]
    assert spread["runs"] == 10 and spread["z"] == data["best_z"]
    assert spread["mean"] == pytest.approx(data["cost"], rel=1e-2)  # same z, same cost class


@pytest.mark.parametrize(
    "argv, word",
    [
        (["--max-length", "1"], "below the initial"),
        (["--budget", "0"], "budget"),
        (["--workers", "0"], "workers"),
        (["--t-final", "-1"], "--t-final"),
        (["--scenario", "/nonexistent.toml"], "scenario"),
        (["--robustness-runs", "1"], "--robustness-runs"),
    ],
)
def test_bad_input_exits_2(argv: list[str], word: str, tmp_path: Path,
                           capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["tune", "--out", str(tmp_path), "--no-progress", *argv]) == 2
    assert word in capsys.readouterr().err


def test_interrupt_inside_a_batch_keeps_the_best(monkeypatch: pytest.MonkeyPatch) -> None:
    calls = 0

    class Interrupting(SerialEngine):
        def map(self, fn, xs, on_done=None):  # type: ignore[no-untyped-def]
            nonlocal calls
            calls += 1
            if calls == 4:
                signal.raise_signal(signal.SIGINT)
            return super().map(fn, xs, on_done)

    monkeypatch.setattr("selfmotion.tune.tuner.ControllerCost",
                        lambda spec: (lambda z: _fake(z)))
    with GracefulInterrupt() as gi:
        res = tune(CostSpec(source=ScenarioSource()), UdeasSettings(restarts=1),
                   Interrupting(), interrupt=gi)
    assert gi.requested and res.status == "interrupted"
    assert res.best is not None and res.best.value == min(r.value for r in res.runs)
    assert res.evaluations == len(res.runs) > 0  # the interrupted round's runs count
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def _fake(z):  # type: ignore[no-untyped-def]
    from selfmotion.tune.cost import CostResult

    v = sphere((np.asarray(z) - Z_LOWER) / (Z_UPPER - Z_LOWER))
    return CostResult(tuple(map(float, z)), v, v, "feasible", None, None, 0.0, 1.0, 0.0)


@pytest.mark.slow
def test_ctrl_c_stops_cleanly_and_writes_the_best(tmp_path: Path) -> None:
    out = tmp_path / "c"
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).parents[2] / "src"))
    proc = subprocess.Popen(
        [sys.executable, "-m", "selfmotion.cli", "tune", "--restarts", "4", "--workers", "2",
         "--out", str(out), *QUICK[:-1]],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    seen = read_until_first_run(proc)
    proc.send_signal(signal.SIGINT)
    stdout, rest = proc.communicate(timeout=60)
    stderr = seen + rest
    assert proc.returncode == 130, stderr
    data = json.loads((out / "tuning.json").read_text())
    assert data["status"] == "interrupted" and data["runs"] >= 1
    assert data["evaluations"] == data["runs"]
    assert "Traceback" not in stderr
    assert "status: interrupted" in stdout


SCENARIO = """
name = "short-paper"
t_final = 0.15
[robot]
name = "wam"
[start]
q0 = [-2.0, -1.0, -2.0, 2.5, -3.0, 0.0, 0.5]
[trajectory]
type = "lissajous"
centre = [-0.1, 0.3, 0.3]
amplitude = [0.1, 0.0, 0.2]
omega = [0.2, 0.0, 0.1]
phase = [0.0, 0.0, 1.5707963267948966]
"""


def test_tunes_a_scenario_file(tmp_path: Path) -> None:
    f = tmp_path / "s.toml"
    f.write_text(SCENARIO)
    out = tmp_path / "o"
    code = main(["tune", "--scenario", str(f), "--budget", "3", "--restarts", "1",
                 "--workers", "1", "--out", str(out), "--projection", "sec51",
                 "--error-tolerance", "1", "--no-progress"])
    assert code == 0
    data = json.loads((out / "tuning.json").read_text())
    assert data["cost_spec"]["scenario"] == str(f.resolve())
    assert data["evaluations"] == 3


def test_a_bad_scenario_file_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = tmp_path / "bad.toml"
    f.write_text(SCENARIO.replace("t_final = 0.15", "t_final = -1"))
    assert main(["tune", "--scenario", str(f), "--out", str(tmp_path), "--no-progress"]) == 2
    assert "t_final" in capsys.readouterr().err
