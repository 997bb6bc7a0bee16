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
from selfmotion.validation import (
    FUZZY_INPUT_SCALE,
    TORQUE_LIMIT,
    W_ITERATIONS,
    FloatArray,
    check_choice,
    check_entries,
)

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

    def validated(self) -> ControllerOptions:
        """Check every field (for both controllers, also the fuzzy ones the
        conventional controller does not use); return self or raise SelfmotionError."""
        check_choice(self.projection, "projection", ("eq45", "sec51"))
        W_ITERATIONS.check_int(self.w_iterations, "w_iterations")
        family_by_name(self.membership)
        if isinstance(self.grid_points, bool) or not isinstance(self.grid_points, int) or not (
            self.grid_points == 0 or 2 <= self.grid_points <= 100_000
        ):
            raise SelfmotionError(
                f"grid_points must be 0 (exact) or a whole number in [2, 100000], "
                f"got {self.grid_points!r}"
            )
        if not isinstance(self.feedforward_acceleration, bool):
            raise SelfmotionError(
                "feedforward_acceleration must be True or False, got "
                f"{self.feedforward_acceleration!r}"
            )
        check_choice(self.reference_hold, "reference_hold", ("midpoint", "zoh"))
        FUZZY_INPUT_SCALE.check(self.fuzzy_input_scale, "fuzzy_input_scale")
        check_choice(self.loop, "loop", ("auto", "python", "compiled"))
        return self


def paper_subtasks(scenario: Scenario) -> list[Subtask]:
    """beta_1..beta_7 (62) and beta_8 (63)."""
    robot = scenario.robot
    return [JointLimitSubtask(robot.lower, robot.upper), ManipulabilitySubtask()]


def build_controller(
    scenario: Scenario, kind: Kind, options: ControllerOptions | None = None
) -> TaskSpaceController:
    """The conventional APF controller (W = I, (26)) or the proposed one (fuzzy W, (45))."""
    if not isinstance(options, ControllerOptions | None):
        raise SelfmotionError(f"options must be ControllerOptions, got {type(options).__name__}")
    opts = (options or ControllerOptions()).validated()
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
    """One closed-loop run of the paper's conventional or proposed controller.

    Everything is checked before the run starts (SelfmotionError otherwise):
    the scenario (:meth:`Scenario.validated`), ``kind``, ``mode``, the
    options and ``torque_limit`` (N m, one finite positive limit per joint;
    dynamic mode only, since a kinematic run forms no torque). Failures
    while the run steps are stops (``result.stop``), not exceptions. A
    scenario with a ``scene`` gets the obstacle subtask after (62), (63) and
    the contact stop (selfmotion.scene_setup.add_scene), as in the benchmark.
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
    controller = build_controller(scenario, kind, options)
    plant: Plant = (
        RigidBodyPlant(robot, scenario.plant_substeps)
        if mode == "dynamic"
        else KinematicPlant(robot.n)
    )
    monitor: SafetyMonitor
    if scenario.scene is not None:  # the obstacle subtask and the contact stop
        from selfmotion.scene_setup import add_scene

        monitor, _ = add_scene(controller, scenario, torque_limit)
    else:
        monitor = SafetyMonitor(robot.lower, robot.upper, torque_limit)
    loop = options.loop if options is not None else "auto"
    return simulate_scenario(scenario, controller, plant, monitor, mode, loop)
