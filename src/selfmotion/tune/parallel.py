"""Moved to :mod:`selfmotion.core.engines`, :mod:`~selfmotion.core.cluster_engines` and
:mod:`~selfmotion.core.engine_factory` (shared by ``tune`` and ``benchmark``);
this module re-exports them so that existing imports keep working."""

from selfmotion.core.cluster_engines import DaskEngine, RayEngine
from selfmotion.core.engine_factory import make_engine
from selfmotion.core.engines import Engine, EngineName, OnDone, ProcessEngine, SerialEngine

__all__ = [
    "DaskEngine",
    "Engine",
    "EngineName",
    "OnDone",
    "ProcessEngine",
    "RayEngine",
    "SerialEngine",
    "make_engine",
]
