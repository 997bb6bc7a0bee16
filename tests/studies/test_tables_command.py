"""``selfmotion tables``: the actions end to end through the CLI.

Bad input is in the shared table, tests/bad_input_cases.py.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from selfmotion.cli import main

from .helpers import row, table_rows, write_folder


def test_results_prints_and_writes_under_a_manifest(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    a = write_folder(tmp_path / "a", [row(i, c) for c in ("conventional", "qp") for i in range(3)])
    out = tmp_path / "out"
    assert main(["tables", "results", "--set", "S", str(a), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert (out / "results.md").read_text() == printed
    data = json.loads((out / "results.json").read_text())
    assert data["figures"]["S"]["feasibility"]["scenarios"] == 3
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["command"] == "tables" and manifest["status"] == "complete"


def test_fuzzy_limits_labels(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    a = write_folder(tmp_path / "a", [row(i, "fuzzy_limits") for i in range(3)])
    assert main(["tables", "fuzzy-limits", f"z2={a}", str(a)]) == 0
    cells = table_rows(capsys.readouterr().out)
    assert [c[0] for c in cells[1:]] == ["z2", "fuzzy_limits"]


@pytest.mark.slow
def test_a_real_two_scenario_benchmark(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bench = tmp_path / "bench"
    args = ["benchmark", "--scenarios", "2", "--t-final", "0.2", "--workers", "1",
            "--no-feasibility", "--controllers", "conventional", "qp", "--no-progress",
            "--out", str(bench)]  # fmt: skip
    assert main(args) == 0
    capsys.readouterr()
    assert main(["tables", "results", "--set", "two", str(bench)]) == 0
    text = capsys.readouterr().out
    methods = text.split("<!-- methods -->")[1].split("<!-- runtimes -->")[0]
    assert [c[0] for c in table_rows(methods)[1:]] == ["conventional", "qp"]
    assert main(["tables", "fuzzy-limits", str(bench)]) == 0
    assert len(table_rows(capsys.readouterr().out)) == 3
