"""Result files written atomically.

Atomic writes. Every result file goes through :func:`atomic`: the writer fills
a temporary file in the same folder (same suffix, so matplotlib, Pillow and
numpy pick the right format from it), which is flushed to disk and then
renamed over the target with :func:`os.replace`. A reader, a Ctrl-C or a crash
therefore sees the previous file or the new one, never half of one. The
helpers :func:`write_text`, :func:`write_json`, :func:`write_csv`,
:func:`save_npz`, :func:`save_figure` and :func:`save_image` wrap it.

Each atomic write inside a folder that has an open run
(:class:`selfmotion.core.manifest.RunOutput`) is recorded in that run's
manifest by itself (``_ACTIVE``, the runs open in this process, is kept here
for that), so the report writers need no manifest argument.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import secrets
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.interrupts import deferred_sigint

if TYPE_CHECKING:
    from selfmotion.core.manifest import RunOutput

__all__ = [
    "TMP_MARK",
    "atomic",
    "csv_text",
    "save_figure",
    "save_image",
    "save_npz",
    "write_csv",
    "write_json",
    "write_text",
]

# Marks a temporary file of :func:`atomic`; such files are never results.
TMP_MARK = ".selfmotion-tmp-"

# The runs open in this process, innermost last (a command opens one).
_ACTIVE: list[RunOutput] = []


def _temporary(path: Path) -> Path:
    """A unique hidden name beside ``path`` that keeps its suffix (the format)."""
    tag = f"{os.getpid()}-{secrets.token_hex(4)}"
    return path.with_name(f".{path.stem}{TMP_MARK}{tag}{path.suffix}")


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic(path: str | Path, record: bool = True) -> Iterator[Path]:
    """Yield a temporary path to write ``path``'s content to; on a clean exit it
    is synced and renamed onto ``path`` (and, with ``record``, recorded in the
    open run of that folder, if any: the manifest itself is not), on an
    exception removed. An OSError becomes one :class:`SelfmotionError` naming
    the file."""
    target = Path(path)
    tmp = _temporary(target)
    try:
        yield tmp
        _fsync(tmp)
        with deferred_sigint():
            os.replace(tmp, target)
            if record:
                _record(target)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise SelfmotionError(f"cannot write {target}: {exc.strerror or exc}") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path: str | Path, text: str) -> Path:
    """``text`` into ``path`` (UTF-8, line ends as given), atomically."""
    target = Path(path)
    with atomic(target) as tmp:
        tmp.write_text(text, encoding="utf-8", newline="")
    return target


def write_json(path: str | Path, data: Any, *, indent: int | None = 2, **kwargs: Any) -> Path:
    """``json.dumps(data)`` into ``path``, atomically (``kwargs`` go to json.dumps)."""
    return write_text(path, json.dumps(data, indent=indent, **kwargs))


def csv_text(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A CSV document (csv module dialect "excel", ``\\r\\n`` line ends)."""
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()


def write_csv(path: str | Path, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> Path:
    """A header and rows into ``path`` as CSV, atomically."""
    return write_text(path, csv_text(header, rows))


def save_npz(path: str | Path, **arrays: Any) -> Path:
    """``numpy.savez_compressed(path, **arrays)``, atomically (``path`` ends in .npz)."""
    import numpy as np

    target = Path(path)
    with atomic(target) as tmp:
        np.savez_compressed(tmp, **arrays)
    return target


def save_figure(fig: Any, path: str | Path, **kwargs: Any) -> Path:
    """``fig.savefig(path, **kwargs)`` atomically (format from the suffix).

    A Ctrl-C is held while matplotlib draws and delivered after the file is
    written (a second one aborts at once): a SIGINT inside the Agg renderer's C++
    code surfaced as "ValueError: Invalid bounding box" instead of an interrupt,
    and a command stopped by Ctrl-C then reported an internal error."""
    target = Path(path)
    with deferred_sigint(patience=2), atomic(target) as tmp:
        fig.savefig(tmp, **kwargs)
    return target


def save_image(image: Any, path: str | Path, **kwargs: Any) -> Path:
    """A PIL image's ``save(path, **kwargs)`` atomically (format from the suffix), a
    Ctrl-C held until it is written (:func:`save_figure`)."""
    target = Path(path)
    with deferred_sigint(patience=2), atomic(target) as tmp:
        image.save(tmp, **kwargs)
    return target


def _record(path: Path) -> None:
    for run in reversed(_ACTIVE):
        if run.name_of(path) is not None:
            run.record(path)
            return
