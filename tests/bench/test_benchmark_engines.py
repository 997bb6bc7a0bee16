"""The benchmark on every engine: identical rows on serial, local processes,
Dask and Ray; pools sized by the runs; registered methods reaching forked
workers; the loop option and its timing columns; Ctrl-C keeping finished rows."""

from __future__ import annotations

import csv
import json
import math
import multiprocessing
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from selfmotion.bench import runner
from selfmotion.bench.config import BenchmarkConfig
from selfmotion.bench.runner import make_benchmark_engine, run_benchmark
from selfmotion.cli import main
from selfmotion.core.engines import ProcessEngine, SerialEngine
from selfmotion.core.errors import SelfmotionError
from selfmotion.methods import registry
from selfmotion.scenarios.generate import GeneratorSettings

TIMING = {"resolve_us_median", "resolve_us_p95", "step_us_median", "step_us_p95", "wall_time"}
# conventional has a compiled loop (so "auto" puts it there), dls has not.
CFG = BenchmarkConfig(
    scenarios=2,
    seed=3,
    controllers=("conventional", "dls"),
    mode="dynamic",
    workers=2,
    generator=GeneratorSettings(t_final=0.2),
)


def _same(a: dict[str, Any], b: dict[str, Any], skip: set[str] = TIMING) -> None:
    assert a.keys() == b.keys()
    for k in a:
        if k in skip:
            continue
        x, y = a[k], b[k]
        if isinstance(x, float) and math.isnan(x):
            assert isinstance(y, float) and math.isnan(y), k
        else:
            assert x == y, (k, x, y)


@pytest.fixture(scope="module")
def serial_rows() -> list[dict[str, Any]]:
    res = run_benchmark(CFG, progress=False, engine=SerialEngine())
    assert len(res.rows) == 4 and not res.interrupted
    assert [r["loop"] for r in res.rows] == ["compiled"] * 4  # every built-in is compiled
    return res.rows


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["local", "dask", "ray"])
def test_every_engine_gives_the_serial_rows(
    engine: str, serial_rows: list[dict[str, Any]]
) -> None:
    if engine != "local":
        pytest.importorskip({"dask": "distributed", "ray": "ray"}[engine])
    streamed: list[dict[str, Any]] = []
    cfg = BenchmarkConfig(**{**CFG.__dict__, "engine": engine})
    res = run_benchmark(cfg, progress=False, on_row=streamed.append)
    assert res.engine == engine and res.workers == 2
    assert len(streamed) == 4  # one on_row per finished run
    for a, b in zip(res.rows, serial_rows, strict=True):
        _same(a, b)


def test_a_benchmark_of_two_runs_with_64_workers_starts_two_processes() -> None:
    cfg = BenchmarkConfig(**{**CFG.__dict__, "scenarios": 1, "workers": 64})
    alive: list[int] = []
    with make_benchmark_engine(cfg, 2) as engine:
        assert isinstance(engine, ProcessEngine) and engine.start_method == "fork"
        res = run_benchmark(
            cfg, progress=False, engine=engine,
            on_row=lambda r: alive.append(len(multiprocessing.active_children())),
        )
        assert engine.pool_size == 2 and res.workers == 2
    assert alive and max(alive) == 2


def test_methods_registered_in_the_parent_run_in_forked_workers(tmp_path: Path) -> None:
    conventional = registry.entry("conventional").factory

    def factory(scenario: Any) -> Any:
        (tmp_path / f"pid-{os.getpid()}").touch()
        return conventional(scenario)

    registry.register("my_conventional", factory, "test copy of conventional")
    try:
        cfg = BenchmarkConfig(
            **{**CFG.__dict__, "controllers": ("conventional", "my_conventional")}
        )
        rows = run_benchmark(cfg, progress=False).rows
    finally:
        registry.unregister("my_conventional")
    pids = {int(p.name.split("-")[1]) for p in tmp_path.glob("pid-*")}
    assert pids and os.getpid() not in pids
    mine = [r for r in rows if r["controller"] == "my_conventional"]
    theirs = [r for r in rows if r["controller"] == "conventional"]
    assert len(mine) == len(theirs) == 2
    for a, b in zip(mine, theirs, strict=True):
        _same(a, b, TIMING | {"controller"})


def test_the_loop_option_and_its_timing_columns(serial_rows: list[dict[str, Any]]) -> None:
    py = run_benchmark(BenchmarkConfig(**{**CFG.__dict__, "loop": "python", "workers": 1}),
                       progress=False).rows
    for r in py:
        assert r["loop"] == "python"
        assert math.isfinite(r["resolve_us_median"]) and math.isfinite(r["step_us_p95"])
        assert r["step_us_p95"] >= r["step_us_median"]
    comp = [r for r in serial_rows if r["loop"] == "compiled"]
    for r in comp:
        assert math.isnan(r["resolve_us_median"]) and math.isnan(r["resolve_us_p95"])
        assert r["step_us_median"] == r["step_us_p95"] > 0.0
        # the first compiled run of a process is warmed up: no JIT in its time
        assert r["step_us_median"] < 1000.0
    assert len(comp) == len(py)
    for a, b in zip(py, comp, strict=True):
        assert (a["controller"], a["status"]) == (b["controller"], b["status"])
        assert a["final_error"] == pytest.approx(b["final_error"], rel=1e-6, abs=1e-9)

    class PythonOnly:  # a user's method: no compiled kernel
        name = "python_only"

        def __init__(self, inner: Any) -> None:
            self.inner = inner

        def reset(self) -> None:
            self.inner.reset()

        def resolve(self, inp: Any) -> Any:
            return self.inner.resolve(inp)

    registry.register("python_only", lambda s: PythonOnly(registry.build_resolver("dls", s)))
    try:
        only = {"loop": "compiled", "controllers": ("python_only",)}
        cfg = BenchmarkConfig(**{**CFG.__dict__, **only})
        with pytest.raises(SelfmotionError, match="no compiled loop: python_only"):
            run_benchmark(cfg, progress=False)
    finally:
        registry.unregister("python_only")
    with pytest.raises(SelfmotionError, match="unknown loop"):
        BenchmarkConfig(loop="fast").validated()


def test_ctrl_c_returns_the_finished_rows() -> None:
    seen: list[dict[str, Any]] = []

    def stop_after_first(row: dict[str, Any]) -> None:
        seen.append(row)
        raise KeyboardInterrupt

    res = run_benchmark(
        BenchmarkConfig(**{**CFG.__dict__, "workers": 1}), progress=False,
        on_row=stop_after_first,
    )
    assert res.interrupted and res.total == 4 and res.rows == seen


def _cli(out: Path, *extra: str) -> list[str]:
    return ["benchmark", "--scenarios", "2", "--seed", "3", "--controllers", "conventional",
            "dls", "--t-final", "0.2", "--out", str(out), "--no-progress", *extra]


def test_the_command_writes_the_finished_rows_on_ctrl_c(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    calls: list[int] = []
    job = runner._job

    def interrupted_at_the_third(args: Any) -> dict[str, Any]:
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return job(args)

    monkeypatch.setattr(runner, "_job", interrupted_at_the_third)
    assert main(_cli(tmp_path / "b", "--workers", "1")) == 130
    with (tmp_path / "b" / "runs.csv").open() as fh:
        assert len(list(csv.DictReader(fh))) == 2
    meta = json.loads((tmp_path / "b" / "summary.json").read_text())["meta"]
    assert meta["interrupted"] and meta["runs"] == 2 and meta["runs_total"] == 4
    assert "Interrupted" in (tmp_path / "b" / "summary.md").read_text()
    assert "2 of 4 runs" in capsys.readouterr().err


def test_the_command_reports_pool_size_loop_and_nan_timings(tmp_path: Path) -> None:
    out = tmp_path / "c"
    assert main(_cli(out, "--scenarios", "1", "--workers", "64", "--controllers",
                     "conventional", "proposed", "--loop", "compiled")) == 0
    doc = json.loads((out / "summary.json").read_text())
    assert doc["meta"]["workers"] == 2 and doc["meta"]["workers_requested"] == 64
    assert doc["meta"]["engine"] == "local" and doc["meta"]["loop"] == "compiled"
    assert math.isnan(doc["controllers"]["conventional"]["median_resolve_us_median"])
    assert "| - / - |" in (out / "summary.md").read_text()
    for png in ("success.png", "errors.png", "margins.png"):
        assert (out / png).stat().st_size > 0


def test_the_command_fails_fast_on_a_dead_dask_address(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("distributed")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    start = time.monotonic()
    assert main(_cli(tmp_path, "--engine", "dask", "--address", f"tcp://127.0.0.1:{port}")) == 2
    assert time.monotonic() - start < 10.0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no Dask scheduler answers at" in err


@pytest.mark.slow
def test_ctrl_c_at_the_terminal_writes_the_finished_runs(tmp_path: Path) -> None:
    """SIGINT to the whole process group, as a terminal sends it, on local processes.

    Scored on ``--limits position``, so that the oracle jobs queued before the runs ask
    the position-only question (seconds each): under the default ``all`` the WAM's
    oracle bounds its velocity and motor currents too, and two of these six 1 s
    scenarios need the torque NLP (about a minute each on a loaded machine), which
    would keep every run from starting within the 120 s this test waits."""
    out = tmp_path / "t"
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).parents[2] / "src"))
    proc = subprocess.Popen(
        [sys.executable, "-m", "selfmotion.cli", "benchmark", "--scenarios", "6",
         "--controllers", "dls", "--loop", "python", "--t-final", "1.0", "--workers", "2",
         "--limits", "position", "--out", str(out)],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True,
    )
    assert proc.stderr is not None
    seen, deadline = "", time.monotonic() + 120.0
    while " 1/6" not in seen and time.monotonic() < deadline:
        ch = proc.stderr.read(1)
        if not ch:
            break
        seen += ch
    os.killpg(proc.pid, signal.SIGINT)
    _, rest = proc.communicate(timeout=60)
    err = seen + rest
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    meta = json.loads((out / "summary.json").read_text())["meta"]
    assert meta["interrupted"] and 1 <= meta["runs"] < 6
    with (out / "runs.csv").open() as fh:
        assert len(list(csv.DictReader(fh))) == meta["runs"]
