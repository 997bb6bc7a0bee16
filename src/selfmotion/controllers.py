"""Factories for the paper's two controllers on a scenario."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from selfmotion.apf import Projection
from selfmotion.control.apf import ApfResolver, ApfSettings
from selfmotion.control.torque import TaskSpaceController, TorqueGains
from selfmotion.control.weights import IdentityWeights, WeightPolicy
from selfmotion.errors import SelfmotionError
from selfmotion.fuzzy.membership import family_by_name
from selfmotion.fuzzy.weights import FuzzyWeights
from selfmotion.scenarios.paper import Scenario
from selfmotion.sim.loop import Engine, RunResult, simulate_scenario
from selfmotion.sim.plant import KinematicPlant, Plant, RigidBodyPlant
from selfmotion.sim.safety import SafetyMonitor
from selfmotion.subtasks.base import Subtask
from selfmotion.subtasks.joint_limits import JointLimitSubtask
from selfmotion.subtasks.manipulability import ManipulabilitySubtask
from selfmotion.validation import FloatArray

Kind = Literal["conventional", "proposed"]


@dataclass(frozen=True)
class ControllerOptions:
    """The documented choices the paper leaves open (docs/discrete_time.md, docs/fuzzy.md)."""

    projection: Projection = "eq45"
    w_iterations: int = 1
    membership: str = "triangular"
    grid_points: int = 0
    feedforward_acceleration: bool = True
    reference_hold: str = "midpoint"
    fuzzy_input_scale: float = 1.0
    loop: Engine = "auto"
    """Which simulation loop runs the scenario (sim/loop.py): not a modelling
    choice, both loops give the same run to round-off (docs/simulation.md)."""


def paper_subtasks(scenario: Scenario) -> list[Subtask]:
    """beta_1..beta_7 (62) and beta_8 (63)."""
    robot = scenario.robot
    return [JointLimitSubtask(robot.lower, robot.upper), ManipulabilitySubtask()]


def build_controller(
    scenario: Scenario, kind: Kind, options: ControllerOptions | None = None
) -> TaskSpaceController:
    """The conventional APF controller (W = I, (26)) or the proposed one (fuzzy W, (45))."""
    opts = options or ControllerOptions()
    settings = ApfSettings(
        alpha=tuple(scenario.alpha),
        ks=scenario.ks,
        projection=opts.projection,
        w_iterations=opts.w_iterations,
    )
    weights: WeightPolicy
    if kind == "conventional":
        weights = IdentityWeights()
    elif kind == "proposed":
        weights = FuzzyWeights(
            scenario.z, family_by_name(opts.membership), opts.grid_points, opts.fuzzy_input_scale
        )
    else:
        raise SelfmotionError(f"unknown controller {kind!r}: use 'conventional' or 'proposed'")
    resolver = ApfResolver(settings, weights, name=kind)
    gains = TorqueGains(
        k=scenario.k_gain,
        feedforward_acceleration=opts.feedforward_acceleration,
        reference_hold=opts.reference_hold,
    )
    return TaskSpaceController(scenario.robot, resolver, paper_subtasks(scenario), gains, name=kind)


Mode = Literal["dynamic", "kinematic"]


def run_scenario(
    scenario: Scenario,
    kind: Kind,
    mode: Mode = "dynamic",
    options: ControllerOptions | None = None,
    torque_limit: FloatArray | None = None,
) -> RunResult:
    """One closed-loop run of the paper's conventional or proposed controller."""
    if mode not in ("dynamic", "kinematic"):
        raise SelfmotionError(f"unknown mode {mode!r}: use 'dynamic' or 'kinematic'")
    controller = build_controller(scenario, kind, options)
    robot = scenario.robot
    plant: Plant = (
        RigidBodyPlant(robot, scenario.plant_substeps)
        if mode == "dynamic"
        else KinematicPlant(robot.n)
    )
    monitor = SafetyMonitor(robot.lower, robot.upper, torque_limit)
    loop = options.loop if options is not None else "auto"
    return simulate_scenario(scenario, controller, plant, monitor, mode, loop)
