"""Ctrl-C at random moments, resuming, and reruns (issue 11).

Each interrupt case starts the CLI in a subprocess, waits for its
manifest.json (the command has checked its input and started work), waits a
delay drawn from a seeded RNG and sends SIGINT, as ``timeout -s INT`` would.
Then: the exit code is 130 (or 0 if the run had already ended, with the
manifest saying "complete"), no traceback, no temporary file, every file
the manifest lists is there with its size and hash and nothing else is, and
every file is whole (JSON parses, CSV rows complete, images and npz load).
``tune``: tuning.json always, ``best_z`` exactly when a run finished, and
then it is the best z of runs.csv. ``benchmark``: the finished runs are in
runs.partial.csv (interrupted) or runs.csv.

Set SELFMOTION_INTERRUPT_LOG=FILE to get one JSON line per case (delay,
command, exit code, files, result). The numba cache is warmed in this
process first, so no case pays a cold compile.
"""

from __future__ import annotations

import csv
import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import selfmotion
from selfmotion import cli
from selfmotion.core.manifest import MANIFEST, read_manifest
from selfmotion.core.output import TMP_MARK

pytestmark = pytest.mark.slow

SRC = Path(selfmotion.__file__).resolve().parents[1]
RNG = np.random.default_rng(20261216)

TUNE = ["tune", "--no-progress", "--restarts", "5", "--max-length", "5", "--t-final", "0.3"]
BENCH = ["benchmark", "--no-progress", "--controllers", "proposed", "dls", "--scenarios", "4",
         "--t-final", "0.4", "--no-feasibility"]
REPRO = ["reproduce", "--mode", "kinematic"]

# (name, argv, delay range in s after the manifest appears; the commands take
# longer than the range on a free core, so the signal lands mid-work): the delays are
# drawn below, once, in this order. A spawned worker pool needs a few seconds
# to start, hence the later range for tune on 2 workers.
CASES: list[tuple[str, list[str], float, float]] = [
    ("tune-w1", [*TUNE, "--robustness-runs", "2", "--workers", "1"], 0.0, 2.5),
    ("tune-w1", [*TUNE, "--robustness-runs", "2", "--workers", "1"], 0.0, 2.5),
    ("tune-w2", [*TUNE, "--robustness-runs", "0", "--workers", "2"], 1.0, 6.0),
    ("benchmark-w1", [*BENCH, "--workers", "1"], 0.0, 2.5),
    ("benchmark-w1", [*BENCH, "--workers", "1"], 0.0, 2.5),
    ("benchmark-w2", [*BENCH, "--workers", "2"], 0.0, 2.5),
    ("reproduce", REPRO, 0.0, 2.5),
]
DELAYS = [round(float(RNG.uniform(lo, hi)), 3) for _, _, lo, hi in CASES]


@pytest.fixture(scope="module", autouse=True)
def warm_numba_cache() -> None:
    """Compile (or load) the compiled loop here, so its cache files exist for the
    subprocesses (they read the same __pycache__ beside the sources)."""
    from selfmotion.scenarios import paper_scenario
    from selfmotion.sim.run import run_scenario

    short = paper_scenario().with_(t_final=0.01)
    for mode in ("kinematic", "dynamic"):
        run_scenario(short, "proposed", mode)


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(SRC), env.get("PYTHONPATH", "")])
    env["MPLBACKEND"] = "Agg"
    return env


def _interrupt(argv: list[str], out: Path, delay: float) -> tuple[int, str]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "selfmotion.cli", *argv, "--out", str(out)],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=_env(), text=True,
    )
    deadline = time.monotonic() + 120.0
    while not (out / MANIFEST).exists() and proc.poll() is None:
        assert time.monotonic() < deadline, "the command never started its run"
        time.sleep(0.005)
    time.sleep(delay)
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=180)
    return proc.returncode, err


def _whole(path: Path) -> None:
    """Raise if ``path`` is not a complete file of its kind."""
    suffix = path.suffix
    if suffix == ".json":
        json.loads(path.read_text())
    elif suffix == ".csv":
        text = path.read_text()
        assert text.endswith("\n"), f"{path.name}: last line cut"
        rows = list(csv.reader(text.splitlines()))
        assert all(len(r) == len(rows[0]) for r in rows), f"{path.name}: a short row"
    elif suffix in (".png", ".gif"):
        from PIL import Image

        with Image.open(path) as im:
            im.verify()
    elif suffix == ".npz":
        with np.load(path) as data:
            for k in data.files:
                data[k]
    elif suffix == ".md":
        path.read_text()


def check_folder(out: Path, rc: int, err: str) -> dict[str, Any]:
    """The checks every interrupted command must pass; returns the manifest."""
    assert rc in (0, 130), f"exit code {rc}: {err[-800:]}"
    assert "Traceback" not in err, err[-2000:]
    m = read_manifest(out)
    assert m is not None
    assert m["status"] == ("complete" if rc == 0 else "interrupted")
    listed = {f["name"]: f for f in m["files"]}
    present = {p.name for p in out.iterdir()} - {MANIFEST}
    assert not [n for n in present if TMP_MARK in n], present
    assert present == set(listed), (present, set(listed))
    for name, entry in listed.items():
        p = out / name
        assert entry["bytes"] == p.stat().st_size
        assert entry["sha256"] == hashlib.sha256(p.read_bytes()).hexdigest()
        _whole(p)
    return m


def check_tune(out: Path) -> str:
    data = json.loads((out / "tuning.json").read_text())
    with (out / "runs.csv").open() as fh:
        runs = list(csv.DictReader(fh))
    assert data["runs"] == len(runs)
    if not runs:
        assert "best_z" not in data
        return "no run: no best_z"
    best = min(runs, key=lambda r: float(r["value"]))
    assert data["best_z"] == [float(best[f"z{k}"]) for k in range(1, 7)]
    return f"{len(runs)} runs, best_z of the best"


def check_benchmark(out: Path, rc: int) -> str:
    from selfmotion.bench.run_table import STREAM, read_stream

    if (out / "runs.csv").exists():
        with (out / "runs.csv").open() as fh:
            rows = list(csv.DictReader(fh))
        meta = json.loads((out / "summary.json").read_text())["meta"]
        assert meta["runs"] == len(rows)
        if (out / STREAM).exists():
            assert len(read_stream(out / STREAM)) == len(rows)
        return f"{len(rows)} of {meta['runs_total']} runs in runs.csv"
    assert rc == 130 and (out / STREAM).exists()
    return f"{len(read_stream(out / STREAM))} runs in {STREAM}"


def _log(record: dict[str, Any]) -> None:
    path = os.environ.get("SELFMOTION_INTERRUPT_LOG")
    if path:
        with open(path, "a") as fh:
            fh.write(json.dumps(record) + "\n")


@pytest.mark.parametrize(
    ("case", "delay"),
    [(i, d) for i, d in enumerate(DELAYS)],
    ids=[f"{CASES[i][0]}-{d}s" for i, d in enumerate(DELAYS)],
)
def test_sigint_at_a_random_moment(tmp_path: Path, case: int, delay: float) -> None:
    name, argv, _, _ = CASES[case]
    out = tmp_path / "out"
    rc, err = _interrupt(argv, out, delay)
    record: dict[str, Any] = {"command": name, "delay_s": delay, "exit": rc,
                              "files": sorted(p.name for p in out.iterdir())}
    try:
        check_folder(out, rc, err)
        if name.startswith("tune"):
            record["result"] = check_tune(out)
        elif name.startswith("benchmark"):
            record["result"] = check_benchmark(out, rc)
        else:
            record["result"] = "complete" if rc == 0 else "interrupted"
        record["pass"] = True
    except AssertionError:
        record["pass"] = False
        raise
    finally:
        _log(record)


_TIMING = {"resolve_us_median", "resolve_us_p95", "step_us_median", "step_us_p95", "wall_time"}


def _table(folder: Path) -> list[dict[str, str]]:
    with (folder / "runs.csv").open() as fh:
        return [{k: v for k, v in r.items() if k not in _TIMING} for r in csv.DictReader(fh)]


def _summary(folder: Path) -> Any:
    def strip(d: Any) -> Any:
        if isinstance(d, dict):
            return {k: strip(v) for k, v in d.items() if k != "meta" and "_us_" not in k}
        return d

    return strip(json.loads((folder / "summary.json").read_text()))


def test_resume_gives_the_outputs_of_an_uninterrupted_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from selfmotion.bench.run_table import STREAM, RowStream, read_stream

    argv = [*BENCH, "--workers", "1"]
    clean, cut = tmp_path / "clean", tmp_path / "cut"
    assert cli.main([*argv, "--out", str(clean)]) == 0
    # an interruption after k = 2 of the 8 runs, right after the second row was streamed
    append = RowStream.append
    calls = {"n": 0}

    def interrupt_after_two(self: RowStream, index: int, row: dict[str, Any]) -> None:
        append(self, index, row)
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt

    monkeypatch.setattr(RowStream, "append", interrupt_after_two)
    assert cli.main([*argv, "--out", str(cut)]) == 130
    monkeypatch.setattr(RowStream, "append", append)
    m = read_manifest(cut)
    assert m is not None and m["status"] == "interrupted"
    assert len(read_stream(cut / STREAM)) == 2
    assert len(_table(cut)) == 2  # the runs that finished are also tabulated
    # other settings: refused, and the folder is left as it was
    before = (cut / MANIFEST).read_text()
    capsys.readouterr()
    assert cli.main([*BENCH, "--seed", "1", "--workers", "1",
                     "--out", str(cut), "--resume"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "seed 0 there, 1 here" in err[0]
    assert (cut / MANIFEST).read_text() == before
    # the same settings, on 2 workers: only the 6 missing runs are run
    assert cli.main([*BENCH, "--workers", "2", "--out", str(cut), "--resume"]) == 0
    m = read_manifest(cut)
    assert m is not None and m["status"] == "complete" and m["resumed"] is True
    assert not (cut / STREAM).exists()
    meta = json.loads((cut / "summary.json").read_text())["meta"]
    assert meta["runs_resumed"] == 2 and meta["runs"] == 8
    assert _table(cut) == _table(clean)
    assert _summary(cut) == _summary(clean)


def test_rerun_with_another_command_replaces_the_earlier_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    tune = ["tune", "--no-progress", "--restarts", "1", "--max-length", "3", "--t-final", "0.2",
            "--robustness-runs", "0", "--workers", "1", "--out", str(out)]
    assert cli.main(tune) == 0
    assert {"tuning.json", "convergence.png", "runs.csv"} <= {p.name for p in out.iterdir()}
    bench = ["benchmark", "--no-progress", "--controllers", "dls", "--scenarios", "1",
             "--t-final", "0.2", "--no-feasibility", "--workers", "1", "--out", str(out)]
    capsys.readouterr()
    assert cli.main(bench) == 2
    assert "holds the results of `selfmotion tune`" in capsys.readouterr().err
    assert cli.main([*bench, "--force"]) == 0
    names = {p.name for p in out.iterdir()}
    assert "tuning.json" not in names and "convergence.png" not in names
    m = read_manifest(out)
    assert m is not None and m["command"] == "benchmark"
    assert names == {MANIFEST, *(f["name"] for f in m["files"])}
    with (out / "runs.csv").open() as fh:
        assert next(csv.reader(fh))[0] == "scenario"  # the benchmark's table, not tune's
