"""Shared pieces of the tune tests."""

from __future__ import annotations

import subprocess
import time


def read_until_first_run(proc: subprocess.Popen[str], timeout: float = 120.0) -> str:
    """stderr of ``proc`` up to the progress bar's first "best " (one finished run)."""
    assert proc.stderr is not None
    seen = ""
    deadline = time.monotonic() + timeout
    while "best " not in seen and time.monotonic() < deadline:
        ch = proc.stderr.read(1)
        if not ch:
            break
        seen += ch
    return seen
