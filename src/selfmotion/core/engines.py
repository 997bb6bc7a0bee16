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

An engine that starts its own workers never starts more than there are jobs:
the local pool is sized ``min(workers, len(xs))`` at its first batch (and
grown to ``workers`` if a later batch is larger); :func:`make_engine` passes
``jobs`` on to size a Dask LocalCluster or a local Ray the same way.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import socket
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from types import TracebackType
from typing import Any, Literal, Protocol, TypeVar

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.interrupts import deferred_sigint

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


class DaskEngine(_Base):
    """Dask distributed: a scheduler at ``address``, or a LocalCluster of
    ``workers`` single-threaded worker processes started (and stopped) here.

    An address nothing answers at fails within ``timeout`` seconds with one
    SelfmotionError (Dask's own connect timeout is 30 s, then a chained
    traceback)."""

    name = "dask"

    def __init__(
        self, workers: int | None = None, address: str | None = None, timeout: float = 5.0
    ) -> None:
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise SelfmotionError(
                "the dask engine needs the 'distributed' package: pip install distributed"
            ) from None
        self._cluster: Any = None
        self._client: Any = None
        if address:
            _check_dask_reachable(address, timeout)
            try:
                self._client = Client(address, timeout=timeout)
            except (OSError, TimeoutError, ValueError) as exc:
                raise SelfmotionError(
                    f"could not connect to the Dask scheduler at {address}: {exc}"
                ) from None
            info = self._client.scheduler_info()
            self.workers = max(1, sum(w.get("nthreads", 1) for w in info["workers"].values()))
        else:
            self.workers = _check_workers(workers)
            self._cluster = LocalCluster(
                n_workers=self.workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=40,
            )
            self._client = Client(self._cluster)

    def map(
        self, fn: Callable[[Any], T], xs: Sequence[Any], on_done: OnDone | None = None
    ) -> list[T]:
        from distributed import as_completed

        futures = self._client.map(fn, list(xs), pure=False)
        try:
            return _collect(futures, on_done, as_completed)
        except KeyboardInterrupt:
            self._client.cancel(futures)
            raise

    def close(self) -> None:
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None


class RayEngine(_Base):
    """Ray: the cluster at ``address`` (``host:port``, ``auto`` or ``ray://...``),
    or a new local Ray of ``workers`` CPUs started (and shut down) here. If this
    process already has a Ray session, that session is used and left running.

    One task per candidate, each asking for one CPU, at most ``workers`` in
    flight (see :meth:`map`); Ray's worker processes are reused, so each builds
    the scenario once. On a remote cluster every node must have selfmotion
    installed and see scenario files at the same absolute path.
    """

    name = "ray"

    def __init__(self, workers: int | None = None, address: str | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise SelfmotionError(
                "the ray engine needs the 'ray' package: pip install ray"
            ) from None
        self._ray: Any = ray
        self._started = not ray.is_initialized()
        if self._started:
            quiet: dict[str, Any] = {"log_to_driver": False, "logging_level": logging.WARNING}
            if address:
                _check_reachable(address)
            try:
                if address:
                    ray.init(address=address, **quiet)
                else:
                    # "local": a new instance, never one found via RAY_ADDRESS or `ray start`.
                    ray.init(
                        address="local", num_cpus=_check_workers(workers),
                        include_dashboard=False, **quiet,
                    )
            except (ConnectionError, ValueError, RuntimeError) as exc:
                self._started = False
                where = f"the Ray cluster at {address}" if address else "a local Ray"
                raise SelfmotionError(f"could not start {where}: {exc}") from None
        self.workers = max(1, int(ray.cluster_resources().get("CPU", 1)))
        self._call: Any = ray.remote(num_cpus=1)(_call)
        self._open = True

    def map(
        self, fn: Callable[[Any], T], xs: Sequence[Any], on_done: OnDone | None = None
    ) -> list[T]:
        """At most ``workers`` tasks are submitted at a time, the next one as one
        finishes, so nothing is ever queued in Ray: on Ctrl-C the candidates not
        yet started are simply never submitted, and the running ones (at most
        ``workers``) finish unobserved, as with the local engine. Ray's own
        ``ray.cancel`` is not used: cancelling a task at the moment it completes
        aborted the driver in Ray 2.61 ("Tried to complete task that was not
        pending"), 1 in 10 terminal Ctrl-Cs on short runs."""
        if not self._open:
            raise SelfmotionError("the ray engine is closed")
        ray = self._ray
        items = list(xs)
        results: list[Any] = [None] * len(items)
        running: dict[Any, int] = {}
        fn_ref = ray.put(fn)  # serialised once per batch, not once per task
        nxt = 0

        def submit() -> None:
            nonlocal nxt
            running[self._call.remote(fn_ref, items[nxt])] = nxt
            nxt += 1

        while nxt < len(items) and len(running) < self.workers:
            submit()
        while running:
            done, _ = ray.wait(list(running), num_returns=1)
            for r in done:
                with deferred_sigint():  # as in _collect: a fetched result is reported
                    i = running.pop(r)
                    results[i] = ray.get(r)
                    if nxt < len(items):
                        submit()
                    if on_done is not None:
                        on_done(i, results[i])
        return results

    def close(self) -> None:
        if self._started and self._ray.is_initialized():
            self._ray.shutdown()
        self._started = False
        self._open = False


def _check_reachable(address: str, timeout: float = 5.0) -> None:
    """Fail fast on a Ray address nothing answers at: ``ray.init`` itself keeps
    retrying for minutes (over 5 min seen with Ray 2.61). ``auto`` is left to Ray."""
    if address == "auto":
        return
    hostport = address.removeprefix("ray://")
    host, sep, port = hostport.rpartition(":")
    if not sep or not host or not port.isdigit():
        raise SelfmotionError(
            f"a Ray address is host:port, ray://host:port or auto, got {address!r}"
        )
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as exc:
        raise SelfmotionError(f"no Ray cluster answers at {address}: {exc}") from None


def _check_dask_reachable(address: str, timeout: float) -> None:
    """Fail fast on a Dask address nothing answers at (``tcp://host:port``,
    ``host:port``, ``tls://``, ``ws://``, ``wss://``); other schemes (``inproc``,
    ``ucx``) are left to Dask's connect timeout."""
    scheme, sep, location = address.partition("://")
    if not sep:
        scheme, location = "tcp", address
    if scheme not in ("tcp", "tls", "ws", "wss"):
        return
    host, sep, port = location.rstrip("/").rpartition(":")
    host = host.strip("[]")
    if not sep or not host or not port.isdigit():
        raise SelfmotionError(
            f"a Dask scheduler address is tcp://host:port or host:port, got {address!r}"
        )
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as exc:
        raise SelfmotionError(f"no Dask scheduler answers at {address}: {exc}") from None


def _call(fn: Callable[[Any], T], x: Any) -> T:
    return fn(x)


def _check_workers(workers: int | None) -> int:
    if workers is None:
        return max(1, len(os.sched_getaffinity(0)))
    if workers < 1:
        raise SelfmotionError(f"workers must be >= 1, got {workers}")
    return int(workers)


def make_engine(
    name: str,
    workers: int | None = None,
    address: str | None = None,
    *,
    start_method: str = "spawn",
    jobs: int | None = None,
) -> Engine:
    """The engine called ``name``: "local" (processes started with
    ``start_method``; "serial" if workers == 1), "serial", "dask" or "ray";
    ``address`` is a Dask scheduler or Ray cluster. ``jobs``, when known, caps
    the workers a LocalCluster or a local Ray is started with (the local pool
    sizes itself per batch)."""
    if jobs is not None and jobs < 1:
        raise SelfmotionError(f"jobs must be >= 1, got {jobs}")
    if name == "local":
        if address:
            raise SelfmotionError("--address is only for the dask and ray engines")
        w = _check_workers(workers)
        return SerialEngine() if w == 1 else ProcessEngine(w, start_method)
    if name == "serial":
        return SerialEngine()
    if name in ("dask", "ray"):
        w = _check_workers(workers)
        if jobs is not None:
            w = min(w, jobs)
        if name == "dask":
            return DaskEngine(w, address)
        return RayEngine(w, address)
    raise SelfmotionError(f"unknown engine {name!r}: use local, dask or ray")
