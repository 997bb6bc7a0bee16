"""One compile of each numba function across the xdist workers of a cold suite.

On a cold cache both workers start by compiling the same kernels (the control
step, the fuzzy inference, the chain kinematics), each for itself, since numba
takes no lock across processes. This plugin, installed in every xdist worker by
``tests/conftest.py``, wraps ``Dispatcher.compile`` in an advisory file lock per
function: the second worker to need a function waits for the first, and then
numba's own ``compile`` finds the overload in the disk cache the first one just
wrote and loads it instead of compiling it again.

Deadlock-free because a compile only ever waits for its callees' locks while
holding its own, and a call graph of compiled functions has no cycle.
"""

from __future__ import annotations

import fcntl
import hashlib
import os
import tempfile
from pathlib import Path
from typing import Any

__all__ = ["LOCKS", "install"]

LOCKS = Path(tempfile.gettempdir()) / f"selfmotion-compile-locks-{os.getuid()}"


def _key(dispatcher: Any) -> str:
    func = dispatcher.py_func
    name = f"{func.__module__}.{func.__qualname__}"
    return hashlib.sha1(name.encode()).hexdigest()[:16]


def install() -> None:
    """Wrap numba's ``Dispatcher.compile`` in this process (idempotent)."""
    from numba.core import dispatcher as nd
    from numba.core import sigutils

    if getattr(nd.Dispatcher.compile, "_selfmotion_locked", False):
        return
    original = nd.Dispatcher.compile
    LOCKS.mkdir(parents=True, exist_ok=True)

    def compile(self: Any, sig: Any) -> Any:
        args, _ = sigutils.normalize_signature(sig)
        if self.overloads.get(tuple(args)) is not None or not self._can_compile:
            return original(self, sig)  # compiled here already: no lock needed
        with open(LOCKS / _key(self), "a") as fh:
            fcntl.flock(fh, fcntl.LOCK_EX)
            try:
                return original(self, sig)
            finally:
                fcntl.flock(fh, fcntl.LOCK_UN)

    compile._selfmotion_locked = True  # type: ignore[attr-defined]
    nd.Dispatcher.compile = compile
