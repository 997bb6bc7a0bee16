"""Bad input on every command: exit code 2, one stderr line naming the field, no
traceback, no file written (tests/bad_input_cases.py holds the table); internal
errors: one line, a report file, exit code 1; the README lists every flag."""

from __future__ import annotations

import errno
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from selfmotion import cli
from selfmotion.cli import build_parser, main
from tests.bad_input_cases import CASES, FILES, Case, make_files

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def scratch(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("bad-input")
    make_files(tmp)
    return tmp


@pytest.fixture
def cold_cache(monkeypatch: pytest.MonkeyPatch) -> None:
    """numba's cache reported cold: a compile note printed before a refusal
    would be a second stderr line (whatever the cache's real state)."""
    from selfmotion.sim import compile_note

    monkeypatch.setattr(compile_note, "cold", lambda path="compiled", methods=(): True)


@pytest.fixture
def warm_cache(monkeypatch: pytest.MonkeyPatch) -> None:
    """numba's cache reported warm: no compile note in the stderr checked."""
    from selfmotion.sim import compile_note

    monkeypatch.setattr(compile_note, "cold", lambda path="compiled", methods=(): False)


def _tree(folder: Path) -> dict[str, bytes | None]:
    """Every entry under ``folder`` with a file's content (a manifest rewritten
    in place counts as a write)."""
    return {
        str(p.relative_to(folder)): p.read_bytes() if p.is_file() else None
        for p in folder.rglob("*")
    }


@pytest.mark.parametrize(
    "case",
    [
        pytest.param(c, id=f"{c.command}: {c.what}", marks=[pytest.mark.slow] if c.slow else [])
        for c in CASES
    ],
)
def test_bad_input_is_one_line_exit_2_and_writes_nothing(
    case: Case,
    scratch: Path,
    capfd: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    cold_cache: None,
) -> None:
    """capfd, not capsys: a C library writing on file descriptor 2 counts too."""
    for key, value in case.env.items():
        monkeypatch.setenv(key, value)
    before = _tree(scratch)
    code = main(case.args(scratch))
    captured = capfd.readouterr()
    lines = captured.err.strip().splitlines()
    assert code == 2, captured.err
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("selfmotion: error: ")
    assert case.field in lines[0]
    assert "Traceback" not in captured.err
    assert captured.out == ""
    assert _tree(scratch) == before  # not even the --out folder


def test_the_table_covers_every_command_and_flag_family() -> None:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    commands = set(sub.choices)  # type: ignore[arg-type]
    assert commands <= {c.command for c in CASES}
    # view and robots write nothing (view --export: docs/viewer.md; robots only prints)
    for command in commands - {"view", "robots"}:
        flags = {a for c in CASES if c.command == command for a in c.argv[1:]}
        assert any(f.startswith("--out") for f in flags), command  # unwritable --out
    text = " ".join(" ".join(c.argv) for c in CASES)
    for family in ("nan", "inf", "-1", " 0", "1e300", "fast", ".toml", ".json", "ur5", "nope"):
        assert family in text, family
    assert {"syntax.toml", "binary.toml", "blocker"} <= set(FILES)


# ------------------------------------------------------------ unexpected errors
def _boom(*args: object, **kwargs: object) -> None:
    raise RuntimeError("boom\nsecond line")


def test_an_internal_error_is_one_line_with_a_report_in_out(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
    warm_cache: None,
) -> None:
    monkeypatch.setattr("selfmotion.studies.sensitivity.sensitivity", _boom)
    out = tmp_path / "out"
    assert main(["sensitivity", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1
    m = re.fullmatch(
        r"selfmotion: internal error: RuntimeError: boom second line; full report written to (.+)",
        lines[0],
    )
    assert m is not None, lines[0]
    report = Path(m.group(1))
    assert report.parent == out
    text = report.read_text()
    assert "Traceback" in text and "RuntimeError: boom" in text and "sensitivity" in text


def test_an_internal_error_before_the_out_folder_reports_to_the_temp_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
    warm_cache: None,
) -> None:
    monkeypatch.setattr("selfmotion.studies.reproduction.check_settings", _boom)
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "temp"))
    (tmp_path / "temp").mkdir()
    out = tmp_path / "out"
    assert main(["reproduce", "--out", str(out)]) == 1
    line = capsys.readouterr().err.strip()
    assert "\n" not in line and "internal error: RuntimeError" in line
    assert not out.exists()
    reports = list((tmp_path / "temp").glob("selfmotion-error-*.txt"))
    assert len(reports) == 1 and str(reports[0]) in line


def test_a_write_failure_is_bad_input_and_ctrl_c_stays_130(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
    warm_cache: None,
) -> None:
    def refuse(*args: object, **kwargs: object) -> None:
        raise PermissionError(errno.EACCES, "Permission denied", str(tmp_path / "summary.md"))

    monkeypatch.setattr("selfmotion.studies.sensitivity.sensitivity", refuse)
    assert main(["sensitivity", "--out", str(tmp_path / "a")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"selfmotion: error: file system: Permission denied: {tmp_path / 'summary.md'}"

    def full(*args: object, **kwargs: object) -> None:
        raise MemoryError("Unable to allocate 75 GiB")

    monkeypatch.setattr("selfmotion.studies.sensitivity.sensitivity", full)
    assert main(["sensitivity", "--out", str(tmp_path / "b")]) == 2
    assert "out of memory" in capsys.readouterr().err

    def interrupt(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr("selfmotion.studies.sensitivity.sensitivity", interrupt)
    assert main(["sensitivity", "--out", str(tmp_path / "c")]) == 130
    assert capsys.readouterr().err.strip() == "selfmotion: interrupted"


def test_help_and_version_return_0(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--version"]) == 0
    assert main(["reproduce", "--help"]) == 0
    assert "--torque-limit" in capsys.readouterr().out


# --------------------------------------------------------- a few real processes
@pytest.mark.slow
@pytest.mark.parametrize(
    ("argv", "env", "field"),
    [
        (["reproduce", "--dt", "1.0"], {}, "--dt"),
        (["experiment"], {"MUJOCO_GL": "nonsense"}, "MUJOCO_GL"),
        (["tune", "--t-final", "1e5", "--dt", "1e-6"], {}, "t_final"),
    ],
)
def test_bad_input_in_a_real_process(
    tmp_path: Path, argv: list[str], env: dict[str, str], field: str
) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "selfmotion.cli", *argv, "--out", str(tmp_path / "out")],
        capture_output=True, text=True, timeout=120, env={**os.environ, **env},
    )
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and field in lines[0] and "Traceback" not in proc.stderr
    assert not (tmp_path / "out").exists()


def test_one_line_even_for_a_multi_line_message(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli._one_line("a\n  b\tc ") == "a b c"


# ------------------------------------------------------------------- the README
def _shown_flags(doc: str, section: str | None = None) -> dict[str, set[str]]:
    """The flags each ``selfmotion CMD [...]`` command line of ``doc`` (of its ``## section``
    if given) shows; ``CMD`` in capitals is a placeholder, not a command."""
    text = (ROOT / doc).read_text()
    if section is not None:
        text = text.split(f"\n## {section}\n", 1)[1].split("\n## ", 1)[0]
    found: dict[str, set[str]] = {}
    for m in re.finditer(r"`selfmotion ([a-z]\w*) ((?:[^`])*)`", text):
        found.setdefault(m.group(1), set()).update(re.findall(r"--[a-z][a-z0-9-]*", m.group(2)))
    return found


def _parser_flags() -> dict[str, set[str]]:
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    return {
        name: {
            s for a in p._actions for s in a.option_strings if s.startswith("--") and s != "--help"
        }
        for name, p in sub.choices.items()  # type: ignore[union-attr]
    }


def test_the_usage_doc_lists_every_flag_of_every_command() -> None:
    shown = _shown_flags("docs/usage.md", "Commands")
    for name, flags in _parser_flags().items():
        assert shown.get(name, set()) == flags, (name, flags ^ shown.get(name, set()))


def test_the_readme_shows_only_commands_and_flags_that_exist() -> None:
    real = _parser_flags()
    for name, flags in _shown_flags("README.md").items():
        assert name in real and flags <= real[name], (name, flags - real.get(name, set()))


# --------------------------------------------------- the scenario file format doc
def _scenario_doc(block: int = 1) -> str:
    """The ``block``-th TOML example of the section (1: the format, 2: a pose task's tables)."""
    text = (ROOT / "docs" / "usage.md").read_text()
    section = text.split("## Scenario files", 1)[1].split("\n## ", 1)[0]
    return section.split("```toml\n")[block].split("```", 1)[0]


def test_the_scenario_format_doc_names_every_table_and_key_and_loads(tmp_path: Path) -> None:
    from selfmotion.scenarios import files

    doc = _scenario_doc()
    pose = _scenario_doc(2)
    keys = set(re.findall(r"^#? ?([a-z_0-9]+) = ", doc + pose, flags=re.M))
    tables = set(re.findall(r"^\[+([a-z.]+)\]+", doc + pose, flags=re.M))
    allowed = (
        files._TOP | files._ROBOT | files._START | files._LISSAJOUS | files._LINE | files._GAINS
        | files._SCENE | set().union(*files._OBSTACLE.values()) | files.TASK_KEYS
        | files.ORIENTATION_KEYS
    )
    assert {"robot", "start", "trajectory", "gains", "scene", "scene.obstacles", "task",
            "orientation"} <= tables  # fmt: skip
    assert allowed - tables - {"obstacles"} <= keys, allowed - keys
    assert keys <= allowed, keys - allowed
    path = tmp_path / "doc.toml"
    path.write_text(doc)
    scenario = files.load_scenario(path)  # the documented example is a valid file
    assert scenario.name == "my-run" and scenario.scene is not None
    path.write_text(doc.split("[scene]", 1)[0] + pose)  # and so is it with the pose tables
    posed = files.load_scenario(path)
    assert posed.task.kind == "pose" and posed.task.size == 5


@pytest.mark.slow
def test_experiment_summary_records_hold_and_fuzzy_input_scale(tmp_path: Path) -> None:
    import json

    out = tmp_path / "exp"
    argv = ["experiment", "--t-final", "0.02", "--no-render", "--hold", "zoh",
            "--fuzzy-input-scale", "2.5", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    choices = json.loads((out / "summary.json").read_text())["choices"]
    assert choices["reference_hold"] == "zoh" and choices["fuzzy_input_scale"] == 2.5


@pytest.mark.parametrize("cold", [True, False])
def test_the_compile_note_is_printed_only_on_a_cold_cache(
    cold: bool, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from selfmotion.sim import compile_note

    def interrupt(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(compile_note, "cold", lambda path="compiled", methods=(): cold)
    monkeypatch.setattr("selfmotion.studies.sensitivity.sensitivity", interrupt)
    assert main(["sensitivity", "--out", str(tmp_path / "s")]) == 130
    lines = capsys.readouterr().err.strip().splitlines()
    note = (
        "selfmotion: compiling the control step (first use, about a minute on a free core; "
        "cached afterwards)"
    )
    assert lines == ([note] if cold else []) + ["selfmotion: interrupted"]
