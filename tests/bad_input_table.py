"""Print the bad-input table of docs/usage.md ("Bad input") as markdown.

Runs every case of tests/bad_input_cases.py through ``selfmotion.cli.main`` in
this process, in a scratch folder (shown as ``DIR``), and prints one row per
case: the input, the command line, the exit code and the stderr line.

    python -m tests.bad_input_table [--limit N]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import tempfile
from pathlib import Path

from selfmotion.cli import main
from tests.bad_input_cases import CASES, Case, make_files


def run_case(case: Case, tmp: Path) -> tuple[int, str]:
    """Exit code and stderr of one case (environment set for the call only)."""
    saved = {k: os.environ.get(k) for k in case.env}
    os.environ.update(case.env)
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = main(case.args(tmp))
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    return code, err.getvalue().strip()


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def table(limit: int | None = None) -> str:
    """The markdown table of the first ``limit`` cases (all by default)."""
    rows = ["| input | command | exit | message (stderr) |", "|---|---|---|---|"]
    with tempfile.TemporaryDirectory() as name:
        tmp = Path(name)
        make_files(tmp)
        for case in CASES[:limit]:
            code, err = run_case(case, tmp)
            line = " ".join(case.args(tmp)).replace(str(tmp), "DIR")
            env = " ".join(f"{k}={v}" for k, v in case.env.items())
            command = f"{env} selfmotion {line}".strip()
            rows.append(
                f"| {_cell(case.what)} | `{_cell(command)}` | {code} | "
                f"{_cell(err.replace(str(tmp), 'DIR'))} |"
            )
    return "\n".join(rows)


def main_() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--limit", type=int, help="only the first N cases")
    args = parser.parse_args()
    print(table(args.limit))


if __name__ == "__main__":
    main_()
