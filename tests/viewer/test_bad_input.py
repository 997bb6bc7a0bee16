"""`selfmotion view` on bad input: one line on stderr and exit 2 (in-process, fast)."""

from __future__ import annotations

import socket
from pathlib import Path

import pytest

from selfmotion.cli import main
from tests.viewer.conftest import sweep_log

pytest.importorskip("viser")

URDF = """<robot name="two">
  <link name="base"/>
  <link name="l1"><visual><geometry><mesh filename="{mesh}"/></geometry></visual></link>
  <link name="l2"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
</robot>
"""


def _one_line_exit_2(capsys: pytest.CaptureFixture[str], args: list[str], words: str) -> None:
    assert main(["view", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("selfmotion: error: "), err
    assert words in err[0], err[0]


def test_folder_without_a_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "notes.txt").write_text("nothing here")
    _one_line_exit_2(capsys, [str(tmp_path), "--port", "0"], "holds no run")


def test_corrupt_log(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "run.npz"
    bad.write_bytes(b"PK\x03\x04 this is not a zip")
    _one_line_exit_2(capsys, [str(bad), "--port", "0"], "cannot read run log")


def test_missing_path(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _one_line_exit_2(capsys, [str(tmp_path / "nope.npz")], "does not exist")


def test_port_in_use(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    sweep_log(t_final=0.2, stop_at=None).save(tmp_path / "run.npz")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        _one_line_exit_2(capsys, [str(tmp_path / "run.npz"), "--port", str(port)], "in use")


def test_missing_mesh(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    urdf = tmp_path / "two.urdf"
    urdf.write_text(URDF.format(mesh=str(tmp_path / "meshes" / "gone.stl")))
    log = sweep_log(t_final=0.2, stop_at=None)
    log.q = log.q[:, :2].copy()
    log.save(tmp_path / "run.npz")
    _one_line_exit_2(capsys, [str(tmp_path / "run.npz"), "--robot", str(urdf), "--port", "0"],
                     "mesh")  # fmt: skip


def test_a_wrong_arm_for_the_log(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = sweep_log(t_final=0.2, stop_at=None)
    log.q = log.q[:, :3].copy()
    log.save(tmp_path / "run.npz")
    _one_line_exit_2(capsys, [str(tmp_path / "run.npz")], "--robot")
