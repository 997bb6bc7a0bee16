"""The command line: the reproduction end to end and bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from selfmotion.cli import main


@pytest.mark.slow
def test_reproduce_writes_figures_and_summary(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    out = tmp_path / "repro"
    assert main(["reproduce", "--out", str(out)]) == 0
    for name in ("fig4a.png", "fig4b.png", "fig5.png", "summary.json", "summary.md"):
        assert (out / name).stat().st_size > 0
    summary = json.loads((out / "summary.json").read_text())
    for kind in ("conventional", "proposed"):
        s = summary[kind]
        assert s["status"] in ("completed", "stopped")
        assert (s["stop_time"] is None) == (s["status"] == "completed")
        assert len(s["min_beta"]) == 8
        for key in ("stop_reason", "stop_joint", "min_limit_margin", "final_error", "cost_C"):
            assert key in s
    assert summary["conventional"]["stop_joint"] == 1
    printed = capsys.readouterr().out
    assert "0.4816" in printed  # the paper's figure is shown beside ours


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "selfmotion.cli", *args], capture_output=True, text=True, timeout=120
    )


@pytest.mark.slow
@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["reproduce", "--mode", "fast"], "unknown --mode 'fast'"),
        (["reproduce", "--q0=nan,0,0,0,0,0,0"], "q0 contains NaN"),
        (["reproduce", "--q0=-3,0,0,0,0,0,0"], "q0[1] = -3.0000 rad is outside the joint limits"),
        (["reproduce", "--z", "/nonexistent/z.json"], "cannot read z file"),
        (["reproduce", "--torque-limit", "1,2"], "--torque-limit must have 7 entries, got 2"),
    ],
)
def test_bad_input_gives_one_line_and_exit_code_2(
    tmp_path: Path, args: list[str], message: str
) -> None:
    proc = run_cli(*args, "--out", str(tmp_path / "o"))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0]
    assert "Traceback" not in proc.stderr


@pytest.mark.slow
def test_unwritable_output_folder(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("")
    proc = run_cli("reproduce", "--out", str(blocker / "sub"))
    assert proc.returncode == 2
    assert "cannot write to output folder" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.slow
def test_torque_limit_stops_both_runs(tmp_path: Path) -> None:
    """The paper's law asks ~100 N m at J2 at t = 0 (K r with the arm at rest)."""
    out = tmp_path / "tl"
    assert main(["reproduce", "--out", str(out), "--torque-limit=25,20,15,15,5,5,5"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    for kind in ("conventional", "proposed"):
        assert summary[kind]["stop_reason"] == "torque_limit"
        assert summary[kind]["stop_time"] == 0.0


@pytest.mark.slow
def test_reproduce_on_a_user_scenario_file(tmp_path: Path) -> None:
    scenario = tmp_path / "line.toml"
    scenario.write_text(
        'name = "line"\nt_final = 0.5\n\n[robot]\nname = "wam"\n\n[start]\n'
        "q0 = [0.0, 0.5, 0.0, 1.5, 0.0, 0.3, 0.0]\n\n[trajectory]\n"
        'type = "line"\nstart = [0.3, 0.0, 0.5]\nend = [0.4, 0.2, 0.4]\nperiod = 6.0\n'
    )
    out = tmp_path / "o"
    assert main(["reproduce", "--scenario", str(scenario), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"] == "line" and summary["paper"] is None
    assert summary["proposed"]["t_end"] == pytest.approx(0.5)
    assert "paper" not in (out / "summary.md").read_text().splitlines()[2]


@pytest.mark.slow
def test_a_failure_during_a_run_is_a_stop_not_bad_input(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Exit code 2 is for bad input; a run that raises while stepping is reported
    as a stop ("run_error") beside the other run, and the command succeeds."""
    from selfmotion.core.errors import SelfmotionError
    from selfmotion.studies import reproduction

    real = reproduction.run_scenario

    def failing(scenario, kind, *args, **kwargs):  # type: ignore[no-untyped-def]
        if kind == "proposed":
            raise SelfmotionError("no fuzzy rule fired: the input sets do not cover the input")
        return real(scenario, kind, *args, **kwargs)

    monkeypatch.setattr(reproduction, "run_scenario", failing)
    out = tmp_path / "o"
    with pytest.warns(RuntimeWarning):  # nanmin over the failed run's empty signals
        code = main(["reproduce", "--mode", "kinematic", "--out", str(out)])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["proposed"]["status"] == "stopped"
    assert summary["proposed"]["stop_reason"] == "run_error"
    assert summary["conventional"]["stop_reason"] == "joint_limit"
