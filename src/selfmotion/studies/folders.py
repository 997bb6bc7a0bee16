"""Reading the output folders of ``selfmotion benchmark`` and ``selfmotion feasibility``.

The copies kept in ``docs/results/`` are compressed (``runs.csv.gz``,
``feasibility.json.gz``); a fresh run's folder is not. Every reader here takes
either, so a table is made the same way from a run just finished and from the
committed copy. Reading only: the studies write no file.
"""

from __future__ import annotations

import gzip
import json
import re
import tempfile
from pathlib import Path
from typing import Any

from selfmotion.bench.run_table import read_table
from selfmotion.core.errors import SelfmotionError

__all__ = ["read_json", "read_runs", "read_walltime", "runs_file"]

_WALLTIME = re.compile(r"(\S+) (\d+) s wall")


def runs_file(folder: Path) -> Path:
    """The rows file of a benchmark folder: runs.csv, runs.csv.gz or (a run stopped
    before it wrote runs.csv) stream.csv; SelfmotionError if there is none."""
    for name in ("runs.csv", "runs.csv.gz", "stream.csv"):
        if (folder / name).is_file():
            return folder / name
    raise SelfmotionError(f"{folder} has no runs.csv, runs.csv.gz or stream.csv")


def read_runs(folder: Path) -> list[dict[str, Any]]:
    """The rows of a benchmark folder, numbers and booleans restored
    (:func:`selfmotion.bench.run_table.read_table`), from whichever file
    :func:`runs_file` finds."""
    path = runs_file(folder)
    if path.suffix != ".gz":
        return read_table(path)
    with tempfile.TemporaryDirectory() as tmp:
        plain = Path(tmp) / "runs.csv"
        plain.write_bytes(gzip.decompress(path.read_bytes()))
        return read_table(plain)


def read_json(path: Path) -> Any:
    """JSON from ``path``, or from ``path``.gz when only the compressed copy is there."""
    if path.is_file():
        return json.loads(path.read_text())
    packed = Path(str(path) + ".gz")
    if packed.is_file():
        return json.loads(gzip.decompress(packed.read_bytes()))
    raise SelfmotionError(f"neither {path} nor {packed.name} exists")


def read_walltime(text: str) -> dict[str, int]:
    """Folder name -> seconds, from lines ``NAME SECONDS s wall ...`` (a folder's
    ``walltime.txt``, or several of them concatenated); other lines are skipped."""
    out: dict[str, int] = {}
    for line in text.splitlines():
        m = _WALLTIME.match(line)
        if m:
            out[m.group(1)] = int(m.group(2))
    return out
