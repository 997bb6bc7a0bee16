"""Atomic writes, the run manifest and the rerun policy (selfmotion.core.output and
selfmotion.core.manifest), the per-run stream of the benchmark, and ``reproduce --z``
on a tuning without best_z. All in-process and fast; the subprocess interrupt tests are in
tests/test_interrupts.py."""

from __future__ import annotations

import json
import math
import os
import signal
from pathlib import Path

import numpy as np
import pytest

from selfmotion import cli
from selfmotion.bench.run_table import STREAM_INDEX, RowStream, read_stream
from selfmotion.core import output
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.interrupts import deferred_sigint, surfaced_sigint
from selfmotion.core.manifest import MANIFEST, RunOutput, read_manifest
from selfmotion.core.output import TMP_MARK


def _names(folder: Path) -> set[str]:
    return {p.name for p in folder.iterdir()}


def test_atomic_write_replaces_whole_file_and_leaves_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "a.json"
    output.write_json(target, {"x": 1})
    output.write_json(target, {"x": 2})
    assert json.loads(target.read_text()) == {"x": 2}
    assert _names(tmp_path) == {"a.json"}


def test_a_failing_writer_keeps_the_old_file_and_removes_its_temporary(tmp_path: Path) -> None:
    target = tmp_path / "fig.png"
    target.write_bytes(b"old")

    class Boom(RuntimeError):
        pass

    with pytest.raises(Boom), output.atomic(target) as tmp:
        tmp.write_bytes(b"half")
        raise Boom
    assert target.read_bytes() == b"old"
    assert _names(tmp_path) == {"fig.png"}


def test_temporary_keeps_the_suffix_so_formats_are_inferred(tmp_path: Path) -> None:
    arrays = {"t": np.arange(3.0)}
    p = output.save_npz(tmp_path / "log.npz", **arrays)
    with np.load(p) as data:
        np.testing.assert_array_equal(data["t"], arrays["t"])
    assert _names(tmp_path) == {"log.npz"}  # savez did not append a second .npz


def test_a_write_error_is_one_selfmotion_error(tmp_path: Path) -> None:
    with pytest.raises(SelfmotionError, match="cannot write"):
        output.write_text(tmp_path / "missing-folder" / "x.txt", "x")


def test_manifest_lists_the_files_with_size_and_hash(tmp_path: Path) -> None:
    with RunOutput(tmp_path, "reproduce", ["reproduce"]) as run:
        output.write_text(tmp_path / "summary.md", "hello")
        assert read_manifest(tmp_path)["status"] == "running"  # type: ignore[index]
        assert run.files == ["summary.md"]
    m = read_manifest(tmp_path)
    assert m is not None and m["status"] == "complete" and m["argv"] == ["reproduce"]
    (entry,) = m["files"]
    assert entry["name"] == "summary.md" and entry["bytes"] == 5
    assert len(entry["sha256"]) == 64 and m["finished"] >= m["started"]


def test_rerun_removes_what_the_earlier_run_wrote_and_this_one_did_not(tmp_path: Path) -> None:
    with RunOutput(tmp_path, "experiment"):
        for name in ("summary.json", "fig8.png", "motion.gif"):
            output.write_text(tmp_path / name, name)
    (tmp_path / "notes.txt").write_text("mine")  # not ours: never deleted
    with RunOutput(tmp_path, "experiment"):  # e.g. --no-render
        output.write_text(tmp_path / "summary.json", "new")
    assert _names(tmp_path) == {"summary.json", "notes.txt", MANIFEST}
    m = read_manifest(tmp_path)
    assert m is not None and [f["name"] for f in m["files"]] == ["summary.json"]
    assert m["previous"]["command"] == "experiment"


def test_interrupted_and_failed_runs_also_leave_only_their_own_files(tmp_path: Path) -> None:
    with RunOutput(tmp_path, "tune"):
        output.write_text(tmp_path / "a.txt", "1")
        output.write_text(tmp_path / "b.txt", "1")
    with pytest.raises(KeyboardInterrupt), RunOutput(tmp_path, "tune"):
        output.write_text(tmp_path / "a.txt", "2")
        raise KeyboardInterrupt
    m = read_manifest(tmp_path)
    assert m is not None and m["status"] == "interrupted"
    assert _names(tmp_path) == {"a.txt", MANIFEST}
    with pytest.raises(ValueError), RunOutput(tmp_path, "tune"):
        output.write_text(tmp_path / "c.txt", "3")
        raise ValueError("boom")
    m = read_manifest(tmp_path)
    assert m is not None and m["status"] == "failed" and "boom" in m["error"]
    assert _names(tmp_path) == {"c.txt", MANIFEST}


def test_a_run_that_ends_before_writing_anything_leaves_the_folder_as_it_was(
    tmp_path: Path,
) -> None:
    with RunOutput(tmp_path, "tune"):
        output.write_text(tmp_path / "tuning.json", "{}")
    before = (tmp_path / MANIFEST).read_text()
    for exc in (ValueError("unreachable scheduler"), KeyboardInterrupt()):
        with pytest.raises(type(exc)), RunOutput(tmp_path, "tune"):
            raise exc
        assert (tmp_path / MANIFEST).read_text() == before
        assert _names(tmp_path) == {"tuning.json", MANIFEST}
    with pytest.raises(ValueError), RunOutput(tmp_path / "new", "tune"):
        raise ValueError("boom")  # a new folder: the failure is recorded
    m = read_manifest(tmp_path / "new")
    assert m is not None and m["status"] == "failed"


def test_a_run_killed_while_running_is_cleaned_by_the_next(tmp_path: Path) -> None:
    run = RunOutput(tmp_path, "benchmark").start()
    output.write_text(tmp_path / "runs.partial.csv", "x")
    (tmp_path / f".runs{TMP_MARK}123-ab.csv").write_text("half")  # a temporary left behind
    output._ACTIVE.remove(run)  # as if the process had died: no finish()
    with RunOutput(tmp_path, "benchmark"):
        output.write_text(tmp_path / "runs.csv", "y")
    assert _names(tmp_path) == {"runs.csv", MANIFEST}


@pytest.mark.parametrize("force", [False, True])
def test_a_foreign_non_empty_folder_needs_force(tmp_path: Path, force: bool) -> None:
    (tmp_path / "data.csv").write_text("precious")
    if not force:
        with pytest.raises(SelfmotionError, match="not empty and was not written by selfmotion"):
            RunOutput(tmp_path, "tune").start()
        assert _names(tmp_path) == {"data.csv"}
        return
    with RunOutput(tmp_path, "tune", force=True):
        output.write_text(tmp_path / "tuning.json", "{}")
    assert (tmp_path / "data.csv").read_text() == "precious"


def test_another_commands_folder_is_refused_without_force(tmp_path: Path) -> None:
    with RunOutput(tmp_path, "tune"):
        output.write_text(tmp_path / "tuning.json", "{}")
    with pytest.raises(SelfmotionError, match="holds the results of `selfmotion tune`"):
        RunOutput(tmp_path, "benchmark").start()
    with RunOutput(tmp_path, "benchmark", force=True):
        output.write_text(tmp_path / "runs.csv", "x")
    assert _names(tmp_path) == {"runs.csv", MANIFEST}


def test_a_folder_another_live_run_writes_into_is_refused(tmp_path: Path) -> None:
    run = RunOutput(tmp_path, "tune").start()
    m = read_manifest(tmp_path)
    assert m is not None
    m["pid"] = os.getppid()  # a live process that is not us
    (tmp_path / MANIFEST).write_text(json.dumps(m))
    with pytest.raises(SelfmotionError, match="another selfmotion run"):
        RunOutput(tmp_path, "tune").start()
    run.finish()


def test_deferred_sigint_delivers_once_after_the_block() -> None:
    seen: list[str] = []
    with pytest.raises(KeyboardInterrupt):
        with deferred_sigint():
            signal.raise_signal(signal.SIGINT)
            seen.append("block finished")
    assert seen == ["block finished"]
    with pytest.raises(KeyboardInterrupt), deferred_sigint(patience=2):
        signal.raise_signal(signal.SIGINT)
        signal.raise_signal(signal.SIGINT)  # the impatient second one raises here
        seen.append("not reached")
    assert seen == ["block finished"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_surfaced_sigint_raises_after_code_that_swallowed_it() -> None:
    seen: list[str] = []
    with pytest.raises(KeyboardInterrupt), surfaced_sigint():
        try:
            signal.raise_signal(signal.SIGINT)
            seen.append("not reached: the handler raises inside the block")
        except KeyboardInterrupt:
            seen.append("swallowed")  # what CasADi's IPOPT interface does with it
        seen.append("block returned")
    assert seen == ["swallowed", "block returned"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    with surfaced_sigint():  # no signal: nothing raised, the handler put back
        seen.append("quiet")
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_surfaced_sigint_leaves_an_ignored_sigint_ignored() -> None:
    """A pool worker ignores SIGINT (its parent takes the Ctrl-C): the block must not
    start answering it."""
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with surfaced_sigint():
            signal.raise_signal(signal.SIGINT)
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, previous)


def test_surfaced_sigint_inside_a_deferral_stops_the_deferred_block() -> None:
    """The serial engine defers Ctrl-C over a candidate; an aborted solve inside it must
    still end the candidate, not hand its non-result on."""
    seen: list[str] = []
    with pytest.raises(KeyboardInterrupt), deferred_sigint(patience=2):
        with surfaced_sigint():
            try:
                signal.raise_signal(signal.SIGINT)
            except KeyboardInterrupt:
                pass
        seen.append("not reached")
    assert seen == []
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def _row(i: int) -> dict[str, object]:
    from dataclasses import fields

    from selfmotion.bench.metrics import RunMetrics

    values: dict[str, object] = {}
    for k, f in enumerate(fields(RunMetrics)):
        kind = str(f.type)
        values[f.name] = (
            f"{f.name}-{i}" if kind == "str" else k + i if kind == "int"
            else bool((k + i) % 2) if kind == "bool" else (0.1 + k) / 3.0 + i
        )
    values["final_error"] = math.nan
    values["min_beta"] = -0.0
    return values


def test_stream_rows_read_back_equal_and_a_cut_last_line_is_dropped(tmp_path: Path) -> None:
    path = tmp_path / "runs.partial.csv"
    stream = RowStream(path, [(0, _row(0))])
    stream.append(3, _row(3))
    stream.close()
    back = read_stream(path)
    assert [i for i, _ in back] == [0, 3]
    for (_, got), want in zip(back, (_row(0), _row(3)), strict=True):
        assert list(got) == list(want)
        for k in want:
            if isinstance(want[k], float) and math.isnan(want[k]):  # type: ignore[arg-type]
                assert math.isnan(got[k])
            else:
                assert got[k] == want[k] and type(got[k]) is type(want[k])
    assert math.copysign(1.0, back[0][1]["min_beta"]) == -1.0
    with path.open("a", newline="") as fh:  # a writer killed mid-line
        fh.write("5,proposed,half a ro")
    assert [i for i, _ in read_stream(path)] == [0, 3]
    assert path.read_text().splitlines()[0].startswith(STREAM_INDEX)


@pytest.mark.parametrize(
    "tuning",
    [
        {"status": "interrupted", "evaluations": 0, "runs": 0},  # this version: no best_z
        {"status": "interrupted", "evaluations": 0, "runs": 0, "best_z": [1, 2, 3, 0.1, 0.4, 0.8],
         "cost": None},  # before issue 11: the unevaluated middle of the box
    ],
)
def test_load_z_refuses_a_tuning_that_evaluated_nothing(
    tmp_path: Path, tuning: dict[str, object]
) -> None:
    from selfmotion.commands.common import load_z

    z = tmp_path / "tuning.json"
    z.write_text(json.dumps(tuning))
    with pytest.raises(SelfmotionError, match=r"evaluated no z .* it has no best_z"):
        load_z(z)


@pytest.mark.slow  # the first cli.main imports every command (about 2 s)
def test_reproduce_refuses_a_tuning_without_best_z(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    z = tmp_path / "tuning.json"
    z.write_text(json.dumps({"status": "interrupted", "evaluations": 0, "runs": 0}))
    code = cli.main(["reproduce", "--z", str(z), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert "evaluated no z" in err[0] and "no best_z" in err[0]
    assert not (tmp_path / "out").exists()  # refused before the folder was made


@pytest.mark.slow
def test_cli_refuses_a_foreign_folder_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "thesis.tex").write_text("x")
    code = cli.main(["sensitivity", "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--force" in err[0]
    assert _names(tmp_path) == {"thesis.tex"}


def test_a_ctrl_c_while_a_figure_is_drawn_comes_after_the_whole_file(tmp_path: Path) -> None:
    """save_figure holds SIGINT while matplotlib draws (a SIGINT inside the Agg renderer
    once came out as "ValueError: Invalid bounding box"): the PNG is whole, and the
    interrupt arrives as a KeyboardInterrupt once it is written."""
    import threading

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from PIL import Image

    fig, ax = plt.subplots()
    rng = np.random.default_rng(0)
    for _ in range(6):
        ax.plot(rng.random(200_000))  # about half a second to draw here
    path = tmp_path / "fig.png"
    timer = threading.Timer(0.05, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            output.save_figure(fig, path, dpi=80)
            import time

            time.sleep(2.0)  # the interrupt lands here at the latest
    finally:
        timer.cancel()
        plt.close(fig)
    with Image.open(path) as im:
        im.verify()
    assert not [p for p in tmp_path.iterdir() if TMP_MARK in p.name]
