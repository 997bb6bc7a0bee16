"""A method inside the task-space torque law (41), with the paper's subtasks: a controller.

Every registered method (methods.registry) runs inside the same
:class:`TaskSpaceController` with the subtasks (62), (63), so beta_i, the
torque law and the success criteria mean the same thing for all of them.
"""

from __future__ import annotations

from selfmotion.control.torque import TaskSpaceController, TorqueGains
from selfmotion.core.errors import SelfmotionError
from selfmotion.methods import registry
from selfmotion.methods.options import ControllerOptions
from selfmotion.scenarios.paper import Scenario
from selfmotion.subtasks.base import Subtask
from selfmotion.subtasks.joint_limits import JointLimitSubtask
from selfmotion.subtasks.manipulability import ManipulabilitySubtask

__all__ = ["build_controller", "paper_subtasks"]


def paper_subtasks(scenario: Scenario) -> list[Subtask]:
    """beta_1..beta_n (62) and beta_n+1 (63); a continuous joint has no term (62)
    (subtasks.joint_limits: beta 1/4, zero gradient)."""
    robot = scenario.robot
    active = [kind != "continuous" for kind in robot.joint_kinds]
    return [JointLimitSubtask(robot.lower, robot.upper, active), ManipulabilitySubtask()]


def build_controller(
    scenario: Scenario, method: str, options: ControllerOptions | None = None
) -> TaskSpaceController:
    """Registered method ``method`` (e.g. "conventional", "proposed", "dls") inside the
    torque law (41) with the subtasks (62), (63) and the scenario's gain K.

    ``options`` (validated) sets the reference hold and feed-forward of (41)
    for every method, and the projection and fuzzy engine of the APF methods.
    """
    if not isinstance(options, ControllerOptions | None):
        raise SelfmotionError(f"options must be ControllerOptions, got {type(options).__name__}")
    opts = (options or ControllerOptions()).validated()
    resolver = registry.build_resolver(method, scenario, opts)
    gains = TorqueGains(
        k=scenario.k_gain,
        feedforward_acceleration=opts.feedforward_acceleration,
        reference_hold=opts.reference_hold,
    )
    return TaskSpaceController(
        scenario.robot, resolver, paper_subtasks(scenario), gains, name=method,
        task=scenario.task,
    )  # fmt: skip
