"""Engines that evaluate a batch of candidates: in this process, on local
processes (the default), on a Dask distributed cluster, or on Ray.

Every engine has the same contract: ``map(fn, xs, on_done)`` returns
``[fn(x) for x in xs]`` in input order, calls ``on_done(i, result)`` as each
one finishes (in completion order), and on Ctrl-C cancels what is still queued
and re-raises KeyboardInterrupt. ``fn`` must be picklable for every engine but
the serial one (a module-level function or a frozen dataclass such as
:class:`selfmotion.tune.cost.ControllerCost`).
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from types import TracebackType
from typing import Any, Literal, Protocol, TypeVar

from selfmotion.errors import SelfmotionError
from selfmotion.validation import FloatArray

T = TypeVar("T")
EngineName = Literal["serial", "local", "dask", "ray"]
OnDone = Callable[[int, Any], None]


class Engine(Protocol):
    """Evaluates batches of candidates; usable as a context manager."""

    name: str
    workers: int

    def map(
        self, fn: Callable[[FloatArray], T], xs: Sequence[FloatArray], on_done: OnDone | None = None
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
    """Evaluates in the calling process, one candidate after another."""

    name = "serial"

    def map(
        self, fn: Callable[[FloatArray], T], xs: Sequence[FloatArray], on_done: OnDone | None = None
    ) -> list[T]:
        out = []
        for i, x in enumerate(xs):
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
    """A pool of ``workers`` local processes (spawned, so no state is shared)."""

    name = "local"

    def __init__(self, workers: int | None = None, start_method: str = "spawn") -> None:
        self.workers = _check_workers(workers)
        ctx = multiprocessing.get_context(start_method)
        self._pool: ProcessPoolExecutor | None = ProcessPoolExecutor(
            max_workers=self.workers, mp_context=ctx, initializer=_ignore_sigint
        )

    def map(
        self, fn: Callable[[FloatArray], T], xs: Sequence[FloatArray], on_done: OnDone | None = None
    ) -> list[T]:
        if self._pool is None:
            raise SelfmotionError("the local engine is closed")
        futures = [self._pool.submit(fn, x) for x in xs]
        try:
            return _collect(futures, on_done, _as_completed_local)
        except KeyboardInterrupt:
            for f in futures:
                f.cancel()
            raise

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


class DaskEngine(_Base):
    """Dask distributed: a scheduler at ``address``, or a LocalCluster of
    ``workers`` single-threaded worker processes started (and stopped) here."""

    name = "dask"

    def __init__(self, workers: int | None = None, address: str | None = None) -> None:
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise SelfmotionError(
                "the dask engine needs the 'distributed' package: pip install distributed"
            ) from None
        self._cluster: Any = None
        if address:
            self._client: Any = Client(address)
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
        self, fn: Callable[[FloatArray], T], xs: Sequence[FloatArray], on_done: OnDone | None = None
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
    """Ray: the cluster at ``address``, or a local Ray started with ``workers`` CPUs."""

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
            if address:
                ray.init(address=address, log_to_driver=False)
            else:
                ray.init(num_cpus=_check_workers(workers), log_to_driver=False)
        self.workers = max(1, int(ray.cluster_resources().get("CPU", 1)))
        self._call = ray.remote(_call)

    def map(
        self, fn: Callable[[FloatArray], T], xs: Sequence[FloatArray], on_done: OnDone | None = None
    ) -> list[T]:
        ray = self._ray
        refs = [self._call.remote(fn, x) for x in xs]
        index = {r: i for i, r in enumerate(refs)}
        results: list[Any] = [None] * len(refs)
        pending = list(refs)
        try:
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                for r in done:
                    i = index[r]
                    results[i] = ray.get(r)
                    if on_done is not None:
                        on_done(i, results[i])
        except KeyboardInterrupt:
            for r in pending:
                ray.cancel(r)
            raise
        return results

    def close(self) -> None:
        if self._started and self._ray.is_initialized():
            self._ray.shutdown()
        self._started = False


def _call(fn: Callable[[FloatArray], T], x: FloatArray) -> T:
    return fn(x)


def _check_workers(workers: int | None) -> int:
    if workers is None:
        return max(1, len(os.sched_getaffinity(0)))
    if workers < 1:
        raise SelfmotionError(f"workers must be >= 1, got {workers}")
    return int(workers)


def make_engine(name: str, workers: int | None = None, address: str | None = None) -> Engine:
    """The engine called ``name``: "local" (processes; "serial" if workers == 1),
    "serial", "dask" or "ray"; ``address`` is a Dask scheduler or Ray cluster."""
    if name == "local":
        if address:
            raise SelfmotionError("--address is only for the dask and ray engines")
        w = _check_workers(workers)
        return SerialEngine() if w == 1 else ProcessEngine(w)
    if name == "serial":
        return SerialEngine()
    if name == "dask":
        return DaskEngine(workers, address)
    if name == "ray":
        return RayEngine(workers, address)
    raise SelfmotionError(f"unknown engine {name!r}: use local, dask or ray")
