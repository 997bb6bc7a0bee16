"""Ctrl-C held over sections that must not be cut in the middle.

Python raises KeyboardInterrupt at whatever bytecode runs when SIGINT comes.
Two places cannot take that: a compiled numba call (a handler that raises
while the dispatcher is calling back into Python ends in ``SystemError: ...
returned a result with an exception set`` instead of a KeyboardInterrupt,
issue 11) and the few lines that rename a finished file and record it in the
run manifest. :func:`deferred_sigint` notes the signal during such a section
and delivers it right after, to whatever handler was installed before.

The opposite case is C code that catches the KeyboardInterrupt and returns
as if it had finished: CasADi's IPOPT interface takes it as a reason to stop
the solve and returns the status ``NonIpopt_Exception_Thrown``, so the caller
went on with an aborted solve as if it were a result (the oracle cached such
verdicts, and a Ctrl-C did not stop ``selfmotion feasibility``).
:func:`surfaced_sigint` makes that SIGINT raise again once the call is back.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

__all__ = ["deferred_sigint", "surfaced_sigint"]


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


@contextlib.contextmanager
def surfaced_sigint() -> Iterator[None]:
    """Around a call into C code that swallows KeyboardInterrupt: a SIGINT in
    the block raises KeyboardInterrupt inside it (so the C code stops early,
    as it does for Python's own handler), and, if the block then returns
    normally, KeyboardInterrupt again on leaving, so its result is never used.

    Only where Python's handler (or another Python callable) is installed in
    the main thread: a process that ignores SIGINT (a pool worker whose parent
    takes the Ctrl-C), one that left it to the default action, and other
    threads run the block as is.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGINT)
    if not callable(previous):  # SIG_IGN, SIG_DFL or a handler installed from C
        yield
        return
    hits = 0

    def note(signum: int, frame: object) -> None:
        nonlocal hits
        del signum, frame
        hits += 1
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, note)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if hits:
        raise KeyboardInterrupt("interrupted inside a call that had caught it")
