"""Plants, the safety monitor, the closed loop and its log."""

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
