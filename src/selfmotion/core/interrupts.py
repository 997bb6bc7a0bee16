"""Ctrl-C held over sections that must not be cut in the middle.

Python raises KeyboardInterrupt at whatever bytecode runs when SIGINT comes.
Two places cannot take that: a compiled numba call (a handler that raises
while the dispatcher is calling back into Python ends in ``SystemError: ...
returned a result with an exception set`` instead of a KeyboardInterrupt,
issue 11) and the few lines that rename a finished file and record it in the
run manifest. :func:`deferred_sigint` notes the signal during such a section
and delivers it right after, to whatever handler was installed before.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

__all__ = ["deferred_sigint"]


@contextlib.contextmanager
def deferred_sigint(patience: int | None = None) -> Iterator[None]:
    """Hold SIGINT for the duration of the block, then deliver it once.

    In the main thread the SIGINT handler is replaced by one that only counts
    the signal; on leaving, the previous handler is put back and, if a SIGINT
    came, :func:`signal.raise_signal` sends it again, so whatever the caller
    had installed (Python's KeyboardInterrupt, ``GracefulInterrupt``, an outer
    deferral) sees it exactly once, after the block. ``patience`` = n: the n-th
    SIGINT inside the block raises KeyboardInterrupt at once (an impatient
    second Ctrl-C during a long section); None: never. Outside the main thread
    signals cannot be handled there, and the block runs as is.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    count = 0

    def note(signum: int, frame: object) -> None:
        nonlocal count
        del signum, frame
        count += 1
        if patience is not None and count >= patience:
            count = 0  # delivered here: not again on leaving
            raise KeyboardInterrupt

    previous = signal.signal(signal.SIGINT, note)
    try:
        yield
    finally:
        # None: a handler installed from C; Python's default is the nearest match
        signal.signal(signal.SIGINT, signal.default_int_handler if previous is None else previous)
        if count:
            signal.raise_signal(signal.SIGINT)
