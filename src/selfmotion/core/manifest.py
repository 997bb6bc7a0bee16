"""The run manifest of an output folder, and the rerun policy.

The manifest. A command opens its output folder with :class:`RunOutput`
(``with RunOutput(folder, "tune", argv) as run:``), which writes
``manifest.json`` at once (status ``running``) and at the end (status
``complete``, ``interrupted`` or ``failed``): the command, its argv and
options, start and end time (UTC, ISO 8601), and every file this run wrote
with its size in bytes and SHA-256. Each atomic write inside the folder is
recorded in the open run by itself (selfmotion.core.output.atomic), so the
report writers need no manifest argument. The rerun policy (docs/usage.md,
"Outputs, reruns and interruptions"):

- a folder with a manifest of the same command: the earlier run's files that
  this run does not write again are deleted when this run ends, whatever its
  status, so the folder never mixes two runs; a run that fails or is
  interrupted before writing any file leaves the folder as it was;
- a non-empty folder with no manifest of ours, or a manifest of another
  command, or of a run that is still going: refused (:class:`SelfmotionError`,
  exit 2) unless ``force``; with ``force`` a foreign manifest's files are
  replaced as for a rerun, and files no manifest names are never deleted.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import socket
import time
from collections.abc import Sequence
from datetime import UTC, datetime
from pathlib import Path
from types import TracebackType
from typing import Any

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.interrupts import deferred_sigint
from selfmotion.core.output import _ACTIVE, TMP_MARK, atomic, write_text

__all__ = [
    "FORMAT",
    "MANIFEST",
    "STATUSES",
    "TOOL",
    "RunOutput",
    "active_run",
    "manifest_files",
    "read_manifest",
]

MANIFEST = "manifest.json"
TOOL = "selfmotion"
FORMAT = 1
STATUSES = ("running", "complete", "interrupted", "failed")
# Left behind by commands.common.prepare_output_dir's write probe at worst.
_PROBE = ".selfmotion-write-test"


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def read_manifest(folder: str | Path) -> dict[str, Any] | None:
    """The manifest of ``folder`` if it has one of ours (None otherwise)."""
    p = Path(folder) / MANIFEST
    try:
        data = json.loads(p.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("tool") != TOOL:
        return None
    return data


def manifest_files(manifest: dict[str, Any]) -> list[str]:
    """Every file a manifest says its run wrote, or had still to remove (a run
    that died while ``running`` leaves both lists for the next one)."""
    names = [str(f["name"]) for f in manifest.get("files", []) if isinstance(f, dict)]
    names += [str(n) for n in manifest.get("stale", [])]
    return list(dict.fromkeys(names))


def _ours(name: str) -> bool:
    return name in (MANIFEST, _PROBE) or TMP_MARK in name


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class RunOutput:
    """One command's run into one output folder: its manifest and its files.

    Use as a context manager; leaving it normally ends the run ``complete``
    (or with :attr:`status` if the command set it, e.g. ``interrupted`` when it
    kept what finished), by KeyboardInterrupt ``interrupted``, by any other
    exception ``failed``. ``extra`` is stored in the manifest as is (the
    benchmark keeps its configuration there for ``--resume``).
    """

    def __init__(
        self,
        folder: str | Path,
        command: str,
        argv: Sequence[str] | None = None,
        options: dict[str, Any] | None = None,
        *,
        force: bool = False,
        resume: bool = False,
        extra: dict[str, Any] | None = None,
    ) -> None:
        self.folder = Path(folder)
        self.command = command
        self.argv = list(argv) if argv is not None else None
        self.options = options or {}
        self.force = force
        self.resume = resume
        self.extra = dict(extra or {})
        self.status = "running"
        self.error: str | None = None
        self.previous: dict[str, Any] | None = None
        self._previous_text: str | None = None
        self._files: dict[str, None] = {}  # names in write order
        self._stale: list[str] = []
        self._started = ""
        self._t0 = 0.0
        self._open = False

    # -- policy --------------------------------------------------------------

    def _check_folder(self) -> None:
        prev = read_manifest(self.folder)
        if prev is None:
            if (self.folder / MANIFEST).exists() and not self.force:
                raise SelfmotionError(
                    f"{self.folder / MANIFEST} is not a selfmotion manifest; "
                    "use another --out or --force"
                )
            others = sorted(
                p.name for p in self.folder.iterdir() if not _ours(p.name)
            ) if self.folder.is_dir() else []
            if others and not self.force:
                raise SelfmotionError(
                    f"output folder {self.folder} is not empty and was not written by "
                    f"selfmotion ({len(others)} entries, e.g. {others[0]}); use an empty "
                    "or new --out, or --force to write beside those files"
                )
            if self.resume:
                raise SelfmotionError(
                    f"nothing to resume in {self.folder}: it has no selfmotion manifest"
                )
            return
        self.previous = prev
        self._previous_text = (self.folder / MANIFEST).read_text()
        if prev.get("command") != self.command and not self.force:
            raise SelfmotionError(
                f"output folder {self.folder} holds the results of `selfmotion "
                f"{prev.get('command')}`; use another --out, or --force to replace them"
            )
        pid, host = prev.get("pid"), prev.get("host")
        if (
            prev.get("status") == "running"
            and isinstance(pid, int)
            and host == socket.gethostname()
            and pid != os.getpid()
            and _alive(pid)
            and not self.force
        ):
            raise SelfmotionError(
                f"another selfmotion run (pid {pid}) is writing into {self.folder}; "
                "wait for it, or use another --out"
            )
        self._stale = [n for n in manifest_files(prev) if n != MANIFEST]

    def _clean_temporaries(self) -> None:
        for p in self.folder.glob(f"*{TMP_MARK}*"):
            with contextlib.suppress(OSError):
                p.unlink()

    # -- files ---------------------------------------------------------------

    def name_of(self, path: str | Path) -> str | None:
        """``path`` relative to the folder (POSIX), or None if it is outside."""
        try:
            rel = Path(path).resolve().relative_to(self.folder.resolve())
        except ValueError:
            return None
        return rel.as_posix()

    def record(self, path: str | Path) -> None:
        """Note that this run wrote ``path`` (called by :func:`atomic`)."""
        name = self.name_of(path)
        if name is None or name == MANIFEST or name in self._files:
            return
        self._files[name] = None
        self._write_manifest()

    def discard(self, path: str | Path) -> None:
        """Delete ``path`` (a file this run or the earlier one wrote) and forget it."""
        name = self.name_of(path)
        Path(path).unlink(missing_ok=True)
        if name is not None:
            self._files.pop(name, None)
            if name in self._stale:
                self._stale.remove(name)
            self._write_manifest()

    @property
    def files(self) -> list[str]:
        """The names of the files this run wrote, in write order."""
        return list(self._files)

    # -- the manifest --------------------------------------------------------

    def manifest(self, final: bool = False) -> dict[str, Any]:
        """The manifest's content now (``final``: with sizes and hashes)."""
        from selfmotion import __version__

        entries: list[dict[str, Any]] = []
        for name in self._files:
            p = self.folder / name
            entry: dict[str, Any] = {"name": name}
            if final and p.is_file():
                entry["bytes"] = p.stat().st_size
                entry["sha256"] = _sha256(p)
            entries.append(entry)
        doc: dict[str, Any] = {
            "tool": TOOL,
            "format": FORMAT,
            "version": __version__,
            "command": self.command,
            "argv": self.argv,
            "options": self.options,
            "status": self.status,
            "started": self._started,
            "finished": _now() if final else None,
            "wall_time_s": round(time.monotonic() - self._t0, 3) if final else None,
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "files": entries,
        }
        if self._stale:
            doc["stale"] = list(self._stale)
        if self.error is not None:
            doc["error"] = self.error
        if self.previous is not None:
            doc["previous"] = {
                k: self.previous.get(k) for k in ("command", "status", "started", "finished")
            }
        if self.resume:
            doc["resumed"] = True
        doc.update(self.extra)
        return doc

    def _write_manifest(self, final: bool = False) -> None:
        if not self._open:
            return
        with atomic(self.folder / MANIFEST, record=False) as tmp:
            tmp.write_text(json.dumps(self.manifest(final), indent=2, default=str))

    # -- life cycle ----------------------------------------------------------

    def start(self) -> RunOutput:
        """Check the folder against the policy and write the ``running`` manifest."""
        self.folder.mkdir(parents=True, exist_ok=True)
        self._check_folder()
        self._clean_temporaries()
        self._started = _now()
        self._t0 = time.monotonic()
        self._open = True
        self._write_manifest()
        _ACTIVE.append(self)
        return self

    def finish(self, status: str | None = None) -> None:
        """Delete the earlier run's files this run did not write again and write
        the final manifest (``status``, default :attr:`status` or ``complete``)."""
        if not self._open:
            return
        with deferred_sigint():
            if status is not None:
                self.status = status
            elif self.status == "running":
                self.status = "complete"
            if self.status not in STATUSES[1:]:
                raise SelfmotionError(f"unknown run status {self.status!r}")
            if self.status != "complete" and not self._files and self._previous_text:
                # ended (error, Ctrl-C) before writing any result: the earlier
                # run's files and manifest stay as they were
                self._restore_previous()
                return
            for name in list(self._stale):
                if name not in self._files:
                    p = self.folder / name
                    with contextlib.suppress(OSError):
                        if p.is_file() or p.is_symlink():
                            p.unlink()
            self._stale = []
            try:
                self._write_manifest(final=True)
            finally:
                self._open = False
                if self in _ACTIVE:
                    _ACTIVE.remove(self)

    def _restore_previous(self) -> None:
        try:
            write_text(self.folder / MANIFEST, self._previous_text or "")
        finally:
            self._open = False
            if self in _ACTIVE:
                _ACTIVE.remove(self)

    def __enter__(self) -> RunOutput:
        return self.start()

    def __exit__(
        self, et: type[BaseException] | None, ev: BaseException | None, tb: TracebackType | None
    ) -> None:
        if et is None:
            self.finish()
        elif issubclass(et, KeyboardInterrupt):
            self.finish("interrupted")
        else:
            self.error = f"{et.__name__}: {ev}"[:2000]
            self.finish("failed")


def active_run() -> RunOutput | None:
    """The innermost open run of this process, if any."""
    return _ACTIVE[-1] if _ACTIVE else None
