"""Compile a cold run's method kernels on the second core, while this process compiles the rest.

A cold start compiles independent things one after the other on one core:
the generic real-time step (``control.realtime_step``, the kernel called
through its address; the compiled loop, ``sim.compiled_loop.loop_for``, takes
that step as its control step), and each method's kernel. :func:`start` hands the
kernels to a child process (``python -m selfmotion.control.prewarm``), which
compiles each for the argument types of
:data:`selfmotion.control.dispatch.KERNEL_SIGNATURE` and so
writes numba's disk cache; this process meanwhile compiles the loop or the
step, and :func:`wait_for` blocks before this process needs a kernel until the
child has written it, and the kernel is then loaded from the cache instead of
compiled. The machine code is the same whichever process compiles it, so
results do not change, only the wall time of a cold start.

It is used only when it can help: a cold kernel (:func:`is_cached`), at least
two CPUs this process may run on, and ``SELFMOTION_PREWARM`` not ``0``. A child
that fails or is slower costs nothing but its core: :func:`wait_for` returns
when the child exits, and this process compiles what is missing itself. The
child is killed when this process exits (numba writes its cache files by
rename, so a killed compile leaves no half entry).
"""

from __future__ import annotations

import atexit
import hashlib
import importlib
import os
import subprocess
import sys
from collections.abc import Sequence
from typing import IO, Any

__all__ = ["ENV_VAR", "Prewarm", "enabled", "is_cached", "start", "wait_for"]

ENV_VAR = "SELFMOTION_PREWARM"
_DONE = "done "


def _key(kernel: Any) -> str:
    py = kernel.py_func
    return f"{py.__module__}:{py.__name__}"


def is_cached(dispatcher: Any) -> bool:
    """Whether numba holds valid cached machine code of ``dispatcher`` (an ``njit(cache=True)``
    function, a closure included) on disk or in memory; True when that cannot be told.

    numba keeps one index file per cached function, valid only for the stamp of
    the sources it was written for (core.jit); it is read through numba's own
    cache object, without compiling. A closure made per spec
    (sim.compiled_loop.specialised_loop) shares one index file with its
    siblings; its entries are those whose key holds the hash of the values it
    captures, as numba's cache computes it.
    """
    try:
        if dispatcher.overloads:
            return True  # compiled or loaded in this process already
        index = dispatcher._cache._cache_file._load_index()
        closure = dispatcher.py_func.__closure__
        if closure is None:
            return bool(index)
        from numba.core.serialize import dumps

        cvars = tuple(c.cell_contents for c in closure)
        want = hashlib.sha256(dumps(cvars)).hexdigest()
        return any(key[2][1] == want for key in index)
    except Exception:  # numba internals differ: never claim a cold cache
        return True


def enabled() -> bool:
    """A second CPU is available to this process and ``SELFMOTION_PREWARM`` is not ``0``."""
    if os.environ.get(ENV_VAR, "1").strip() == "0":
        return False
    try:
        cpus = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cpus = os.cpu_count() or 1
    return cpus >= 2


class Prewarm:
    """A child process compiling ``keys`` (``module:name``) in order."""

    def __init__(self, keys: Sequence[str]) -> None:
        self.keys = list(keys)
        self.done: set[str] = set()
        self.process = subprocess.Popen(
            [sys.executable, "-m", "selfmotion.control.prewarm", *self.keys],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
        )

    def wait_for(self, key: str) -> None:
        """Block until the child reports ``key`` compiled, or exits."""
        out: IO[str] | None = self.process.stdout
        while key not in self.done and out is not None:
            line = out.readline()
            if not line:  # the child exited
                self.process.wait()
                return
            if line.startswith(_DONE):
                self.done.add(line[len(_DONE) :].strip())
        if self.done >= set(self.keys):
            # the child exits after its last kernel: let it go before this process
            # starts timing-critical work (a control loop right after the constructor)
            try:
                self.process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.stop()

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait()


_RUNNING: list[Prewarm] = []


@atexit.register
def _stop_all() -> None:
    for handle in _RUNNING:
        handle.stop()
    _RUNNING.clear()


def start(kernels: Sequence[Any]) -> Prewarm | None:
    """Compile those of ``kernels`` (numba dispatchers of methods.kernel, defined at a
    module's top level) that are not cached, in a child process; None when
    :func:`enabled` is false or none is cold."""
    keys = list(dict.fromkeys(_key(k) for k in kernels if not is_cached(k)))
    if not keys or not enabled():
        return None
    handle = Prewarm(keys)
    _RUNNING.append(handle)
    return handle


def wait_for(kernel: Any) -> None:
    """Before this process needs ``kernel``: wait for a child compiling it (no-op otherwise)."""
    try:
        key = _key(kernel)
    except AttributeError:
        return
    for handle in _RUNNING:
        if key in handle.keys:
            handle.wait_for(key)


def _main(keys: Sequence[str]) -> int:
    from selfmotion.control.dispatch import KERNEL_SIGNATURE

    for key in keys:
        module, name = key.split(":")
        # by the argument types: the cache key a direct call and the step use
        # (control.kernel_pointer.kernel_addresses)
        getattr(importlib.import_module(module), name).compile(tuple(KERNEL_SIGNATURE.args))
        print(_DONE + key, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
