"""Engines that run a batch of jobs: in this process, on local processes (the
default), on a Dask distributed cluster, or on Ray. ``selfmotion tune`` runs
its candidates on them, ``selfmotion benchmark`` its (scenario, method) runs.

Every engine has the same contract: ``map(fn, xs, on_done)`` returns
``[fn(x) for x in xs]`` in input order, calls ``on_done(i, result)`` as each
one finishes (in completion order), and on Ctrl-C cancels what is still queued
and re-raises KeyboardInterrupt (the serial engine after the candidate in
progress has finished and been reported). ``fn`` and every ``x`` must be picklable for
every engine but the serial one (module-level functions, frozen dataclasses
such as :class:`selfmotion.tune.cost.ControllerCost`, tuples of those).

This module holds the contract (:class:`Engine`) and the engines that run
in this process or on local processes; the Dask and Ray engines are in
selfmotion.core.cluster_engines, and
:func:`selfmotion.core.engine_factory.make_engine` picks one by name.

An engine that starts its own workers never starts more than there are jobs:
the local pool is sized ``min(workers, len(xs))`` at its first batch (and
grown to ``workers`` if a later batch is larger); ``make_engine`` passes
``jobs`` on to size a Dask LocalCluster or a local Ray the same way.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from types import TracebackType
from typing import Any, Literal, Protocol, TypeVar

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.interrupts import deferred_sigint

__all__ = ["Engine", "EngineName", "OnDone", "ProcessEngine", "SerialEngine", "T"]

T = TypeVar("T")
EngineName = Literal["serial", "local", "dask", "ray"]
OnDone = Callable[[int, Any], None]


class Engine(Protocol):
    """Evaluates batches of candidates; usable as a context manager."""

    name: str
    workers: int

    def map(
        self, fn: Callable[[Any], T], xs: Sequence[Any], on_done: OnDone | None = None
    ) -> list[T]: ...

    def close(self) -> None: ...

    def __enter__(self) -> Engine: ...

    def __exit__(
        self, et: type[BaseException] | None, ev: BaseException | None, tb: TracebackType | None
    ) -> None: ...


class _Base:
    name = "base"
    workers = 1

    def close(self) -> None:
        """Release workers (idempotent)."""

    def __enter__(self) -> Any:
        return self

    def __exit__(
        self, et: type[BaseException] | None, ev: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


class SerialEngine(_Base):
    """Evaluates in the calling process, one candidate after another.

    Ctrl-C is taken between candidates: a SIGINT while one is evaluated is
    held until it has finished and ``on_done`` has seen it, then raised as
    KeyboardInterrupt (so a finished run is never lost, and no
    KeyboardInterrupt is raised inside compiled code, which numba turned into
    a SystemError); a second SIGINT while waiting raises at once.
    """

    name = "serial"

    def map(
        self, fn: Callable[[Any], T], xs: Sequence[Any], on_done: OnDone | None = None
    ) -> list[T]:
        out = []
        for i, x in enumerate(xs):
            with deferred_sigint(patience=2):
                r = fn(x)
                out.append(r)
                if on_done is not None:
                    on_done(i, r)
        return out


def _ignore_sigint() -> None:
    """Worker initializer: Ctrl-C is handled by the parent, which cancels work."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _collect(futures: list[Any], on_done: OnDone | None, done_of: Callable[..., Any]) -> list[Any]:
    """Results in input order, calling on_done in completion order."""
    index = {id(f): i for i, f in enumerate(futures)}
    results: list[Any] = [None] * len(futures)
    for f in done_of(futures):
        # held between fetching a result and reporting it, so a result that
        # came back is never dropped by a Ctrl-C landing in between
        with deferred_sigint():
            i = index[id(f)]
            results[i] = f.result()
            if on_done is not None:
                on_done(i, results[i])
    return results


def _as_completed_local(futures: list[Future[Any]]) -> Any:
    pending = set(futures)
    while pending:
        done, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
        yield from sorted(done, key=futures.index)


class ProcessEngine(_Base):
    """A pool of at most ``workers`` local processes.

    ``start_method`` "spawn" (the default, what ``tune`` uses): fresh
    interpreters, nothing shared with this process. "fork": children of this
    process, so they see its state, such as methods registered with
    :func:`selfmotion.methods.registry.register` (what ``benchmark`` uses;
    POSIX only). The pool is started at the first batch with
    ``min(workers, len(xs))`` processes (``pool_size``) and restarted with
    ``workers`` processes if a later batch has more jobs than that.
    """

    name = "local"

    def __init__(self, workers: int | None = None, start_method: str = "spawn") -> None:
        self.workers = _check_workers(workers)
        if start_method not in multiprocessing.get_all_start_methods():
            raise SelfmotionError(
                f"unknown start method {start_method!r}: use one of "
                f"{', '.join(multiprocessing.get_all_start_methods())}"
            )
        self.start_method = start_method
        self.pool_size = 0  # processes of the current pool (0: none started yet)
        self._ctx = multiprocessing.get_context(start_method)
        self._pool: ProcessPoolExecutor | None = None
        self._open = True
        self._interrupted = False

    def _pool_for(self, jobs: int) -> ProcessPoolExecutor:
        wanted = min(self.workers, jobs)
        if self._pool is None or self.pool_size < wanted:
            size = wanted if self._pool is None else self.workers
            if self._pool is not None:
                self._pool.shutdown(wait=True)
            self._pool = ProcessPoolExecutor(
                max_workers=size, mp_context=self._ctx, initializer=_ignore_sigint
            )
            self.pool_size = size
        return self._pool

    def map(
        self, fn: Callable[[Any], T], xs: Sequence[Any], on_done: OnDone | None = None
    ) -> list[T]:
        if not self._open:
            raise SelfmotionError("the local engine is closed")
        items = list(xs)
        if not items:
            return []
        pool = self._pool_for(len(items))
        futures = [pool.submit(fn, x) for x in items]
        try:
            return _collect(futures, on_done, _as_completed_local)
        except KeyboardInterrupt:
            for f in futures:
                f.cancel()
            self._interrupted = True
            raise

    def close(self) -> None:
        """Stop the pool. After a Ctrl-C its workers are terminated rather than
        waited for: their runs would be dropped anyway, and a freshly spawned
        worker still importing and loading numba's cache kept the command
        alive for 10 s or more after the Ctrl-C."""
        self._open = False
        pool, self._pool = self._pool, None
        if pool is None:
            return
        if self._interrupted:
            # ProcessPoolExecutor has no public way to stop busy workers before 3.14
            processes = list((getattr(pool, "_processes", None) or {}).values())
            pool.shutdown(wait=False, cancel_futures=True)
            for proc in processes:
                if proc.is_alive():
                    proc.terminate()
            for proc in processes:
                proc.join(timeout=5.0)
            return
        pool.shutdown(wait=True, cancel_futures=True)


def _check_workers(workers: int | None) -> int:
    if workers is None:
        return max(1, len(os.sched_getaffinity(0)))
    if workers < 1:
        raise SelfmotionError(f"workers must be >= 1, got {workers}")
    return int(workers)
