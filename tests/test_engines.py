"""The engine layer (selfmotion.core.engines): pools sized by the jobs, the fork
start method sharing the parent's state, a dead Dask address failing fast."""

from __future__ import annotations

import multiprocessing
import os
import socket
import time

import pytest

from selfmotion.core import engine_factory, engines
from selfmotion.core.engine_factory import make_engine
from selfmotion.core.engines import ProcessEngine
from selfmotion.core.errors import SelfmotionError

_PARENT_STATE: dict[str, int] = {}


def _pid(x: int) -> int:
    return os.getpid()


def _parent_state(key: str) -> int:
    return _PARENT_STATE.get(key, -1)


@pytest.mark.slow
def test_the_local_pool_starts_no_more_processes_than_jobs() -> None:
    with ProcessEngine(64, start_method="fork") as e:
        assert e.pool_size == 0  # nothing started before the first batch
        assert e.map(_pid, [0]) != [os.getpid()]
        assert e.pool_size == 1 and len(multiprocessing.active_children()) == 1
        pids = e.map(_pid, [0, 1])  # a larger batch: the pool grows to workers
        assert e.pool_size == 64 and os.getpid() not in pids
    assert not multiprocessing.active_children()


def test_a_forked_pool_sees_state_set_in_the_parent_after_import() -> None:
    _PARENT_STATE["x"] = 41
    try:
        with ProcessEngine(2, start_method="fork") as e:
            assert e.map(_parent_state, ["x", "x"]) == [41, 41]
        with ProcessEngine(2, start_method="spawn") as e:
            assert e.map(_parent_state, ["x", "x"]) == [-1, -1]
    finally:
        _PARENT_STATE.clear()


def test_make_engine_passes_the_start_method_and_checks_it() -> None:
    with make_engine("local", 3, start_method="fork") as e:
        assert isinstance(e, ProcessEngine) and e.start_method == "fork" and e.workers == 3
    with pytest.raises(SelfmotionError, match="unknown start method"):
        ProcessEngine(2, start_method="teleport")
    with pytest.raises(SelfmotionError, match="jobs must be >= 1"):
        make_engine("dask", 2, jobs=0)


def _unused_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.parametrize("scheme", ["tcp://", ""])
def test_a_dask_address_nothing_answers_at_fails_fast_with_one_line(scheme: str) -> None:
    pytest.importorskip("distributed")
    address = f"{scheme}127.0.0.1:{_unused_port()}"
    start = time.monotonic()
    with pytest.raises(SelfmotionError, match="no Dask scheduler answers at") as info:
        make_engine("dask", address=address)
    assert time.monotonic() - start < 5.0
    assert "\n" not in str(info.value)
    assert info.value.__cause__ is None and info.value.__suppress_context__


def test_a_malformed_dask_address_is_rejected() -> None:
    pytest.importorskip("distributed")
    with pytest.raises(SelfmotionError, match="host:port"):
        make_engine("dask", address="tcp://headnode")


def test_tune_parallel_is_the_same_module() -> None:
    from selfmotion.tune import parallel

    assert parallel.ProcessEngine is engines.ProcessEngine
    assert parallel.make_engine is engine_factory.make_engine


def test_a_dask_local_cluster_is_no_larger_than_the_jobs() -> None:
    pytest.importorskip("distributed")
    with make_engine("dask", 8, jobs=2) as e:
        assert e.workers == 2
        assert e.map(_pid, [0, 1, 2]) and len(set(e.map(_pid, list(range(6))))) <= 2
