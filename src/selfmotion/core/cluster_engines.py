"""The Dask and Ray engines: batches of jobs on a cluster (or a local one started here).

The contract of every engine is selfmotion.core.engines'; these two run the
jobs on a Dask distributed scheduler (:class:`DaskEngine`) or on Ray
(:class:`RayEngine`), each either at a given address or on a local cluster
of ``workers`` started and stopped here. An address nothing answers at
fails fast with one SelfmotionError.
"""

from __future__ import annotations

import logging
import socket
from collections.abc import Callable, Sequence
from typing import Any

from selfmotion.core.engines import OnDone, T, _Base, _check_workers, _collect
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.interrupts import deferred_sigint

__all__ = ["DaskEngine", "RayEngine"]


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
