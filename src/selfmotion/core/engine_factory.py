"""The engine a command's ``--engine``, ``--workers`` and ``--address`` name.

:func:`make_engine` picks the serial or local-process engine
(selfmotion.core.engines) or the Dask or Ray engine
(selfmotion.core.cluster_engines) and sizes it.
"""

from __future__ import annotations

from selfmotion.core.cluster_engines import DaskEngine, RayEngine
from selfmotion.core.engines import Engine, ProcessEngine, SerialEngine, _check_workers
from selfmotion.core.errors import SelfmotionError

__all__ = ["make_engine"]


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
