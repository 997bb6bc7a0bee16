"""Engines: results in input order, one on_done per item, same tuning on every engine."""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.methods.options import ControllerOptions
from selfmotion.tune.cost import CostSpec, ScenarioSource
from selfmotion.tune.functions import rastrigin
from selfmotion.tune.parallel import DaskEngine, ProcessEngine, SerialEngine, make_engine
from selfmotion.tune.tuner import tune
from selfmotion.tune.udeas import UdeasSettings

POINTS = [np.array([0.1 * i, -0.2 * i]) for i in range(7)]
SPEC = CostSpec(
    source=ScenarioSource(t_final=0.15),
    options=ControllerOptions(projection="sec51"),
    error_tolerance=1.0,
)
SETTINGS = UdeasSettings(restarts=2, initial_length=2, max_length=4, budget=8, seed=3)


def check_engine(engine: SerialEngine | ProcessEngine | DaskEngine) -> None:
    done: list[int] = []
    out = engine.map(rastrigin, POINTS, lambda i, r: done.append(i))
    assert out == [rastrigin(x) for x in POINTS]
    assert sorted(done) == list(range(len(POINTS)))


def test_serial_engine() -> None:
    with SerialEngine() as e:
        check_engine(e)


def test_process_engine() -> None:
    with ProcessEngine(2) as e:
        check_engine(e)
        assert e.workers == 2


@pytest.fixture(scope="module")
def serial_tuning():
    return tune(SPEC, SETTINGS, SerialEngine())


@pytest.mark.slow
def test_small_tuning_on_local_processes_matches_serial(serial_tuning) -> None:
    with ProcessEngine(2) as e:
        par = tune(SPEC, SETTINGS, e)
    assert np.array_equal(par.best_z, serial_tuning.best_z)
    assert par.best is not None and serial_tuning.best is not None
    assert par.best.value == serial_tuning.best.value
    assert par.evaluations == serial_tuning.evaluations == len(par.runs) == 8


@pytest.mark.slow
def test_small_tuning_on_a_dask_local_cluster_matches_serial(serial_tuning) -> None:
    pytest.importorskip("distributed")
    with DaskEngine(workers=2) as e:
        check_engine(e)
        res = tune(SPEC, SETTINGS, e)
    assert np.array_equal(res.best_z, serial_tuning.best_z)
    assert res.best is not None and res.best.value == serial_tuning.best.value
    assert res.status == "budget" and res.evaluations == 8


def test_make_engine() -> None:
    assert isinstance(make_engine("local", 1), SerialEngine)
    with pytest.raises(SelfmotionError, match="unknown engine"):
        make_engine("mpi", 2)
    with pytest.raises(SelfmotionError, match="workers must be >= 1"):
        make_engine("local", 0)
    with pytest.raises(SelfmotionError, match="only for the dask and ray"):
        make_engine("local", 2, "tcp://127.0.0.1:8786")
