"""The command line answers --help and refuses what it cannot run before it imports
the heavy layers (issue 19: "refused within a second").

Timing a refusal in a test would be flaky on a shared machine; what makes it fast
is that nothing heavy is imported before the refusal, and that is checked here,
in a fresh interpreter per case. The times themselves are in docs/usage.md
("Start-up"), measured from outside the process.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

HEAVY = ("numba", "pinocchio", "matplotlib", "scipy", "casadi", "mujoco")

# A fresh interpreter: fake the missing extra, run main(), report the exit code,
# stderr's line count and which heavy modules got imported.
_PROBE = """
import io, json, sys
from contextlib import redirect_stderr, redirect_stdout
from importlib import metadata
missing = set(json.loads(sys.argv[2]))
for module in missing:
    sys.modules[module] = None  # `import module` now raises ImportError
import selfmotion.core.extras as extras
_real_find, _real_dist = extras.missing_extra, metadata.distribution
extras.missing_extra = lambda m: m in missing or _real_find(m)
def _dist(name):
    if name in missing:
        raise metadata.PackageNotFoundError(name)
    return _real_dist(name)
extras.metadata.distribution = _dist
from selfmotion.cli import main
err, out = io.StringIO(), io.StringIO()
with redirect_stderr(err), redirect_stdout(out):
    try:
        code = main(json.loads(sys.argv[1]))
    except SystemExit as exc:
        code = exc.code
heavy = [m for m in json.loads(sys.argv[3]) if m in sys.modules]
print(json.dumps({"code": code, "stderr": err.getvalue(), "heavy": heavy}))
"""


def _probe(argv: list[str], missing: tuple[str, ...] = ()) -> dict[str, object]:
    done = subprocess.run(
        [sys.executable, "-c", _PROBE, json.dumps(argv), json.dumps(missing), json.dumps(HEAVY)],
        capture_output=True, text=True, timeout=120, check=True,
    )  # fmt: skip
    result: dict[str, object] = json.loads(done.stdout.strip().splitlines()[-1])
    return result


@pytest.mark.parametrize(
    "argv",
    [["--help"], *([c, "--help"] for c in (
        "benchmark", "experiment", "feasibility", "reproduce", "sensitivity", "tables",
        "tune", "view",
    ))],
    ids=lambda a: " ".join(a),
)  # fmt: skip
def test_help_imports_no_heavy_layer(argv: list[str]) -> None:
    result = _probe(argv)
    assert result["code"] == 0
    assert result["heavy"] == []


@pytest.mark.parametrize(
    ("argv", "missing", "says"),
    [
        (["benchmark", "--robot", "panda"], ("example-robot-data",), "example-robot-data"),
        (["feasibility", "--robot", "panda"], ("example-robot-data",), "example-robot-data"),
        (["tune", "--engine", "dask"], ("distributed",), "distributed"),
        (["benchmark", "--engine", "ray"], ("ray",), "'ray'"),
        (["view", "nowhere"], ("viser",), "viser"),
        (["benchmark", "--mode", "sideways"], (), "--mode"),
        (["reproduce", "--no-such-flag"], (), "unrecognized"),
    ],
    ids=lambda v: v if isinstance(v, str) else " ".join(v),
)
def test_a_refusal_comes_before_any_heavy_import(
    argv: list[str], missing: tuple[str, ...], says: str, tmp_path: Path
) -> None:
    result = _probe([*argv, "--out", str(tmp_path / "out")] if argv[0] != "view" else argv,
                    missing)  # fmt: skip
    stderr = str(result["stderr"])
    assert result["code"] == 2
    assert stderr.count("\n") == 1 and stderr.startswith("selfmotion: error:"), stderr
    assert says in stderr
    assert result["heavy"] == []
    assert not (tmp_path / "out").exists()  # refused before the output folder is made
