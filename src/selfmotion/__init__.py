"""selfmotion: redundancy resolution for robot manipulators.

The first system is the fuzzy weighted subtask controller of Yoo, Jung, Jang
and Won, "Fuzzy weighted subtask controller for redundant manipulator",
Robotica (2014). Equation numbers in docstrings refer to that paper.

The public API is flat (docs/api.md)::

    import selfmotion as sm
    result = sm.run_scenario(sm.paper_scenario(), "proposed")
    rc = sm.RealtimeController(sm.paper_scenario(), "proposed")

Names are imported on first use, so ``import selfmotion`` stays cheap and the
package's layers (docs/architecture.md) are not all loaded by a script that
needs one of them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from selfmotion.core.errors import SelfmotionError

if TYPE_CHECKING:
    from selfmotion.control.build import build_controller
    from selfmotion.control.realtime import RealtimeController
    from selfmotion.core.status import Status
    from selfmotion.methods.options import ControllerOptions
    from selfmotion.methods.registry import names as methods
    from selfmotion.methods.registry import register
    from selfmotion.robot.catalogue import load_arm
    from selfmotion.scenarios.files import load_scenario
    from selfmotion.scenarios.generate import GeneratorSettings, generate_scenario
    from selfmotion.scenarios.orientation import (
        AxisRotation,
        ConstantOrientation,
        PoseTrajectory,
        SlerpOrientation,
    )
    from selfmotion.scenarios.paper import Scenario, paper_scenario
    from selfmotion.sim.log import RunLog
    from selfmotion.sim.loop import RunResult
    from selfmotion.sim.run import run_scenario
    from selfmotion.tasks.pose import PoseTask

__version__ = "0.1.0"

_PUBLIC: dict[str, tuple[str, str]] = {
    "ArmLimits": ("selfmotion.robot.limits", "ArmLimits"),
    "AxisRotation": ("selfmotion.scenarios.orientation", "AxisRotation"),
    "ConstantOrientation": ("selfmotion.scenarios.orientation", "ConstantOrientation"),
    "ControllerOptions": ("selfmotion.methods.options", "ControllerOptions"),
    "GeneratorSettings": ("selfmotion.scenarios.generate", "GeneratorSettings"),
    "PoseTask": ("selfmotion.tasks.pose", "PoseTask"),
    "PoseTrajectory": ("selfmotion.scenarios.orientation", "PoseTrajectory"),
    "RealtimeController": ("selfmotion.control.realtime", "RealtimeController"),
    "RunLog": ("selfmotion.sim.log", "RunLog"),
    "RunResult": ("selfmotion.sim.loop", "RunResult"),
    "Scenario": ("selfmotion.scenarios.paper", "Scenario"),
    "SlerpOrientation": ("selfmotion.scenarios.orientation", "SlerpOrientation"),
    "Status": ("selfmotion.core.status", "Status"),
    "arm_limits": ("selfmotion.robot.limits", "arm_limits"),
    "build_controller": ("selfmotion.control.build", "build_controller"),
    "generate_scenario": ("selfmotion.scenarios.generate", "generate_scenario"),
    "load_arm": ("selfmotion.robot.catalogue", "load_arm"),
    "load_scenario": ("selfmotion.scenarios.files", "load_scenario"),
    "methods": ("selfmotion.methods.registry", "names"),
    "paper_scenario": ("selfmotion.scenarios.paper", "paper_scenario"),
    "register": ("selfmotion.methods.registry", "register"),
    "run_scenario": ("selfmotion.sim.run", "run_scenario"),
}

__all__ = [
    "ArmLimits",
    "AxisRotation",
    "ConstantOrientation",
    "ControllerOptions",
    "GeneratorSettings",
    "PoseTask",
    "PoseTrajectory",
    "RealtimeController",
    "RunLog",
    "RunResult",
    "Scenario",
    "SelfmotionError",
    "SlerpOrientation",
    "Status",
    "arm_limits",
    "build_controller",
    "generate_scenario",
    "load_arm",
    "load_scenario",
    "methods",
    "paper_scenario",
    "register",
    "run_scenario",
]


def __getattr__(name: str) -> Any:
    try:
        module, attr = _PUBLIC[name]
    except KeyError:
        raise AttributeError(f"module 'selfmotion' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module), attr)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_PUBLIC))
