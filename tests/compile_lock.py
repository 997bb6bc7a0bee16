"""One compile of each numba function across the xdist workers of a cold suite.

On a cold cache both workers start by compiling the same kernels (the control
step, the fuzzy inference, the chain kinematics), each for itself, since numba
takes no lock across processes. This plugin, installed in every xdist worker by
``tests/conftest.py``, wraps ``Dispatcher.compile`` in an advisory file lock per
function: the second worker to need a function waits for the first, and then
numba's own ``compile`` finds the overload in the disk cache the first one just
wrote and loads it instead of compiling it again.

The lock is per function, closure values and signature (:func:`_key`), so two
workers compiling two variants of one closure do not wait for each other.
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


def _name(dispatcher: Any) -> str:
    func = dispatcher.py_func
    return f"{func.__module__}.{func.__qualname__}"


def _key(dispatcher: Any, args: Any) -> str:
    """The function, its closure's values and the signature: the variants of one closure
    (the real-time step per spec, the compiled loop per plant) and the signatures of one
    function are different compiles, so two workers may compile them at once."""
    cells = getattr(dispatcher.py_func, "__closure__", None) or ()
    values = []
    for cell in cells:
        try:
            value = cell.cell_contents
        except ValueError:  # an empty cell
            value = None
        simple = isinstance(value, str | int | float | bool | tuple) or value is None
        values.append(repr(value) if simple else type(value).__qualname__)
    key = "|".join([_name(dispatcher), *values, str(tuple(args))])
    return hashlib.sha1(key.encode()).hexdigest()[:16]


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
        with open(LOCKS / _key(self, args), "a") as fh:
            fcntl.flock(fh, fcntl.LOCK_EX)
            try:
                return original(self, sig)
            finally:
                fcntl.flock(fh, fcntl.LOCK_UN)

    compile._selfmotion_locked = True  # type: ignore[attr-defined]
    nd.Dispatcher.compile = compile

    # Every variant and signature of a function shares one index file in the cache,
    # which numba rewrites (read, add, write) on each save: two workers saving two
    # variants at once could each drop the other's entry, and a later test would
    # compile it again. The save takes a lock per index file.
    from numba.core import caching

    save = caching.Cache.save_overload

    def save_overload(self: Any, sig: Any, data: Any) -> Any:
        name = hashlib.sha1(f"index|{self._cache_file._index_path}".encode()).hexdigest()[:16]
        with open(LOCKS / name, "a") as fh:
            fcntl.flock(fh, fcntl.LOCK_EX)
            try:
                return save(self, sig, data)
            finally:
                fcntl.flock(fh, fcntl.LOCK_UN)

    caching.Cache.save_overload = save_overload
