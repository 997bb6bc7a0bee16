"""selfmotion.studies.folders: a committed (gzipped) folder reads as a fresh one."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.studies.folders import read_json, read_runs, read_walltime, runs_file

from .helpers import row, write_runs


def test_gzipped_rows_read_as_the_plain_ones(tmp_path: Path) -> None:
    rows = [row(0, "conventional"), row(1, "qp", success=False)]
    write_runs(tmp_path / "plain", rows)
    write_runs(tmp_path / "packed", rows, "runs.csv.gz")
    plain, packed = read_runs(tmp_path / "plain"), read_runs(tmp_path / "packed")
    assert [r["scenario"] for r in plain] == [r["scenario"] for r in packed]
    assert [r["success"] for r in packed] == [True, False]  # booleans restored
    assert packed[1]["final_error"] == pytest.approx(0.0026)


def test_stream_csv_is_the_last_resort(tmp_path: Path) -> None:
    write_runs(tmp_path, [row(0, "qp")], "stream.csv")
    assert runs_file(tmp_path).name == "stream.csv"
    write_runs(tmp_path, [row(0, "qp")], "runs.csv")
    assert runs_file(tmp_path).name == "runs.csv"
    with pytest.raises(SelfmotionError, match=r"no runs\.csv"):
        runs_file(tmp_path / "none")


def test_json_or_its_gzipped_copy(tmp_path: Path) -> None:
    (tmp_path / "f.json.gz").write_bytes(gzip.compress(json.dumps({"a": 1}).encode()))
    assert read_json(tmp_path / "f.json") == {"a": 1}
    (tmp_path / "f.json").write_text('{"a": 2}')
    assert read_json(tmp_path / "f.json") == {"a": 2}  # the plain file first
    with pytest.raises(SelfmotionError):
        read_json(tmp_path / "g.json")


def test_walltime_lines() -> None:
    text = "a_folder 1869 s wall (start 04:53:57)\nnot a time\nb 3 s wall\n"
    assert read_walltime(text) == {"a_folder": 1869, "b": 3}
