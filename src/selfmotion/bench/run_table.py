"""The per-run table of a benchmark as files: runs.csv (always) and runs.parquet
(when pyarrow is installed), written by :func:`write_table` and read back by
:func:`read_table`; and ``runs.partial.csv`` (``STREAM``), one line per run
appended as it finishes (:class:`RowStream`), read back by :func:`read_stream`
for ``selfmotion benchmark --resume``."""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.output import atomic, write_csv

__all__ = ["STREAM", "STREAM_INDEX", "RowStream", "read_stream", "read_table", "write_table"]


_INT_COLUMNS = ("stop_joint", "peak_torque_joint")


def write_table(rows: Sequence[dict[str, Any]], out: Path) -> list[Path]:
    """runs.csv, and runs.parquet if pyarrow is importable."""
    paths = []
    csv_path = out / "runs.csv"
    with atomic(csv_path) as tmp, tmp.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    paths.append(csv_path)
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return paths
    table = pa.Table.from_pylist(list(rows))
    with atomic(out / "runs.parquet") as tmp:
        pq.write_table(table, tmp)
    paths.append(out / "runs.parquet")
    return paths


STREAM = "runs.partial.csv"
"""The per-run table as the runs finish (``selfmotion benchmark``; docs/usage.md)."""
STREAM_INDEX = "scenario_index"


def _row_types() -> dict[str, str]:
    """Column -> "str" | "float" | "int" | "bool", from RunMetrics' annotations."""
    from dataclasses import fields

    from selfmotion.bench.metrics import RunMetrics

    return {f.name: str(f.type) for f in fields(RunMetrics)}


def _parse(value: str, kind: str) -> Any:
    if kind == "bool":
        if value not in ("True", "False"):
            raise ValueError(f"not a bool: {value!r}")
        return value == "True"
    if kind == "int":
        return int(value)
    if kind == "float":
        return float(value)
    return value


class RowStream:
    """``runs.partial.csv``: one line per finished run, appended and flushed as
    it finishes, so a Ctrl-C or a crash keeps every run that finished.

    Columns: ``scenario_index`` then the RunMetrics fields, without
    ``feasible`` (the oracle's verdicts come at the end). Values are written
    with ``str``, i.e. floats with ``repr``, which :func:`read_stream` reads
    back to the same float, so rows read back equal the rows that were run.
    ``rows`` (an interrupted run's, when resuming) are written first, as a
    new file (atomically); then the file is opened for appending.
    """

    def __init__(self, path: Path, rows: Sequence[tuple[int, dict[str, Any]]] = ()) -> None:
        self.path = path
        self.columns = [STREAM_INDEX, *_row_types()]
        write_csv(path, self.columns, (self._cells(i, r) for i, r in rows))
        self._fh: Any = path.open("a", newline="")

    def _cells(self, index: int, row: dict[str, Any]) -> list[Any]:
        return [index, *(row[c] for c in self.columns[1:])]

    def append(self, index: int, row: dict[str, Any]) -> None:
        """One run's row: formatted first, then written in one call and flushed
        (a KeyboardInterrupt comes between Python calls, so never mid-line)."""
        buf = io.StringIO()
        csv.writer(buf).writerow(self._cells(index, row))
        line = buf.getvalue()
        self._fh.write(line)
        self._fh.flush()

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None


def read_stream(path: Path) -> list[tuple[int, dict[str, Any]]]:
    """(scenario index, row) of every complete line of a ``runs.partial.csv``.

    A last line without its line end (the writer was killed while writing it)
    and lines that do not parse are dropped; a repeated (index, controller)
    keeps its first row."""
    types = _row_types()
    try:
        with path.open(newline="") as fh:
            text = fh.read()
    except OSError as exc:
        raise SelfmotionError(f"cannot read {path}: {exc.strerror or exc}") from None
    lines = text.splitlines(keepends=True)
    if lines and not lines[-1].endswith("\n"):
        lines = lines[:-1]
    reader = csv.reader(lines)
    header = next(reader, None)
    if header is None:
        return []
    if header != [STREAM_INDEX, *types]:
        raise SelfmotionError(
            f"{path} does not have the columns of this selfmotion's per-run table; "
            "rerun without --resume"
        )
    out: list[tuple[int, dict[str, Any]]] = []
    seen: set[tuple[int, str]] = set()
    for cells in reader:
        if len(cells) != len(header):
            continue
        try:
            index = int(cells[0])
            row = {c: _parse(v, types[c]) for c, v in zip(header[1:], cells[1:], strict=True)}
        except ValueError:
            continue
        key = (index, str(row["controller"]))
        if key not in seen:
            seen.add(key)
            out.append((index, row))
    return out


def read_table(path: Path) -> list[dict[str, Any]]:
    """Rows of a runs.csv written by :func:`write_table`, with bools and numbers restored."""
    rows: list[dict[str, Any]] = []
    with path.open(newline="") as fh:
        for raw in csv.DictReader(fh):
            row: dict[str, Any] = {}
            for k, v in raw.items():
                if v in ("True", "False"):
                    row[k] = v == "True"
                else:
                    try:
                        row[k] = float(v) if k not in _INT_COLUMNS else int(v)
                    except ValueError:
                        row[k] = v
            rows.append(row)
    return rows
