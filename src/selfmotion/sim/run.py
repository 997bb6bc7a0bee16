"""One closed-loop run of any registered method on a scenario: the library's entry point."""

from __future__ import annotations

from typing import Literal

from selfmotion.control.build import build_controller
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import TORQUE_LIMIT, FloatArray, check_choice, check_entries
from selfmotion.methods.options import ControllerOptions
from selfmotion.scenarios.paper import Scenario
from selfmotion.sim.loop import RunResult, simulate_scenario
from selfmotion.sim.plant import KinematicPlant, Plant, RigidBodyPlant
from selfmotion.sim.safety import SafetyMonitor

__all__ = ["Mode", "run_scenario"]

Mode = Literal["dynamic", "kinematic"]


def run_scenario(
    scenario: Scenario,
    method: str,
    mode: Mode = "dynamic",
    options: ControllerOptions | None = None,
    torque_limit: FloatArray | None = None,
) -> RunResult:
    """One closed-loop run of registered method ``method`` ("conventional", "proposed",
    "dls", ...: ``selfmotion.methods.registry.names()``) on ``scenario``.

    Everything is checked before the run starts (SelfmotionError otherwise):
    the scenario (:meth:`Scenario.validated`), ``method``, ``mode``, the
    options and ``torque_limit`` (N m, one finite positive limit per joint;
    dynamic mode only, since a kinematic run forms no torque). Failures
    while the run steps are stops (``result.stop``), not exceptions. A
    scenario with a ``scene`` gets the obstacle subtask after (62), (63) and
    the contact stop (selfmotion.sim.scene_setup.add_scene), as in the benchmark.
    """
    if not isinstance(scenario, Scenario):
        raise SelfmotionError(f"scenario must be a Scenario, got {type(scenario).__name__}")
    scenario.validated()
    check_choice(mode, "mode", ("dynamic", "kinematic"))
    robot = scenario.robot
    if torque_limit is not None:
        if mode != "dynamic":
            raise SelfmotionError(
                "a torque limit applies only to mode 'dynamic': a kinematic run forms no torque"
            )
        torque_limit = check_entries(torque_limit, robot.n, "torque_limit", TORQUE_LIMIT)
    controller = build_controller(scenario, method, options)
    plant: Plant = (
        RigidBodyPlant(robot, scenario.plant_substeps)
        if mode == "dynamic"
        else KinematicPlant(robot.n)
    )
    monitor: SafetyMonitor
    if scenario.scene is not None:  # the obstacle subtask and the contact stop
        from selfmotion.sim.scene_setup import add_scene

        monitor, _ = add_scene(controller, scenario, torque_limit)
    else:
        monitor = SafetyMonitor(robot.lower, robot.upper, torque_limit)
    loop = options.loop if options is not None else "auto"
    return simulate_scenario(scenario, controller, plant, monitor, mode, loop)
