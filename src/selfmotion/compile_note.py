"""A one-line note on stderr when numba is about to compile the control step.

numba compiles the control kernels on first use (about 4 minutes for the
compiled simulation loop on one free core, see :data:`ETA`) and caches the
machine code on disk next to the sources; every later run loads it in well
under a second. Without a word a first run looks like a hang, so the CLI
calls :func:`announce_compile` once the input is checked and before the work
starts.

A cold cache is detected cheaply and without compiling: numba keeps one index
file per cached kernel, and the index is valid only if it was written for the
kernel's current source file (numba compares a stamp of the file stored in the
index); :func:`is_cached` reads that index through numba's own cache object. Any
failure to tell (a numba version without these internals) counts as "cached",
so the note can be missing but never printed on a warm run.
"""

from __future__ import annotations

import sys
from typing import Any, Literal, TextIO

Path_ = Literal["compiled", "python"]

NOTE = "selfmotion: compiling the control step (first use, {eta}; cached afterwards)"
ETA: dict[str, str] = {
    "compiled": "about 4 minutes on a free core",
    "python": "up to about 90 s",
}
"""How long the first use takes. The compiled simulation loop with every built-in
method's kernel: 220-280 s on one free core of this 2-core machine (measured
2026-12-16: 220 s at the sixth session's start, 242 s after it; an earlier,
smaller loop took about 90 s, and 626 s at a load average of 12); the Python
loop's kernels: 81 s wall at that load, less on a free core."""


def is_cached(dispatcher: Any) -> bool:
    """Whether numba holds valid cached machine code of ``dispatcher`` (an ``njit(cache=True)``
    function) on disk or in memory; True when that cannot be told."""
    try:
        if dispatcher.overloads:
            return True  # compiled or loaded in this process already
        index = dispatcher._cache._cache_file._load_index()
    except Exception:  # numba internals differ: never claim a cold cache
        return True
    return bool(index)


def _kernels(path: Path_) -> list[Any]:
    """The top-level kernels a run on ``path`` calls (their callees are compiled into them)."""
    if path == "compiled":
        from selfmotion.step.loop import run_loop

        return [run_loop]
    from selfmotion.control.apf_kernel import resolve_apf
    from selfmotion.step.stages import matrix_y_phi

    return [resolve_apf, matrix_y_phi]  # the APF resolver and the torque law (41)


def cold(path: Path_ = "compiled") -> bool:
    """True if a run on ``path`` ("compiled": the compiled simulation loop; "python":
    the Python loop's compiled stages) will have to compile first."""
    return not all(is_cached(k) for k in _kernels(path))


def announce_compile(path: Path_ = "compiled", stream: TextIO | None = None) -> bool:
    """Print the note on ``stream`` (stderr) if the cache is cold; return whether it printed."""
    if not cold(path):
        return False
    out = sys.stderr if stream is None else stream
    print(NOTE.format(eta=ETA[path]), file=out, flush=True)
    return True
