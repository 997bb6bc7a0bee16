"""Moved to :mod:`selfmotion.core.engines` (shared by ``tune`` and ``benchmark``);
this module re-exports it so that existing imports keep working."""

from selfmotion.core.engines import (
    DaskEngine,
    Engine,
    EngineName,
    OnDone,
    ProcessEngine,
    RayEngine,
    SerialEngine,
    make_engine,
)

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
