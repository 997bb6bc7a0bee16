"""Plants, the safety monitor, the closed loop and its log."""

from __future__ import annotations

from typing import TYPE_CHECKING

from selfmotion.core.lazy import lazy_exports

if TYPE_CHECKING:
    from selfmotion.sim.log import RunLog
    from selfmotion.sim.loop import RunResult, simulate
    from selfmotion.sim.plant import KinematicPlant, Plant, RigidBodyPlant
    from selfmotion.sim.safety import SafetyMonitor, StopEvent

__all__ = [
    "KinematicPlant",
    "Plant",
    "RigidBodyPlant",
    "RunLog",
    "RunResult",
    "SafetyMonitor",
    "StopEvent",
    "simulate",
]

__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "KinematicPlant": "selfmotion.sim.plant",
        "Plant": "selfmotion.sim.plant",
        "RigidBodyPlant": "selfmotion.sim.plant",
        "RunLog": "selfmotion.sim.log",
        "RunResult": "selfmotion.sim.loop",
        "SafetyMonitor": "selfmotion.sim.safety",
        "StopEvent": "selfmotion.sim.safety",
        "simulate": "selfmotion.sim.loop",
    },
)
