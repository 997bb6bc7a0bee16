"""One closed-loop run of a registered method on a benchmark scenario (:func:`run_single`).

The controller is built by selfmotion.control.build; the plant is the rigid-body
one (``dynamic`` mode) or the kinematic one. A scenario with a scene (the
``obstacle`` family) gets the obstacle subtask, the damper rows and the collision
monitor of selfmotion.sim.scene_setup, and its row the clearance columns.

Timing columns. On the Python loop (``loop`` "python") ``resolve_us_*`` and
``step_us_*`` are the median and p95 over the run's calls of the method's
``resolve`` and of the whole controller step (dynamic mode), as timed by
wrappers around them. Those wrappers would force the Python loop, so a run on
the compiled loop (``loop`` "compiled") is not wrapped: its ``step_us_median``
= ``step_us_p95`` = the run's wall time / its logged steps (the whole loop:
controller, plant, monitor and log; one process-wide warm-up run first, so no
JIT or cache load is counted) and ``resolve_us_*`` is NaN.
"""

from __future__ import annotations

from typing import Any

from selfmotion.bench.config import LOOPS
from selfmotion.bench.metrics import RunMetrics, score_run
from selfmotion.bench.timing import TimedResolver, median_p95_us, time_controller_steps
from selfmotion.control.build import build_controller
from selfmotion.core.criteria import DEFAULT_ORIENTATION_TOLERANCE, check_criterion
from selfmotion.core.errors import SelfmotionError
from selfmotion.methods.obstacle_constraint import ClearanceRows
from selfmotion.robot.limits import ArmLimits, arm_limits
from selfmotion.scenarios.paper import Scenario
from selfmotion.sim.loop import simulate_scenario
from selfmotion.sim.plant import KinematicPlant, Plant, RigidBodyPlant
from selfmotion.sim.safety import SafetyMonitor
from selfmotion.sim.scene_setup import add_scene, score_clearance

__all__ = ["no_compiled_form", "run_single"]


def _setup(scenario: Scenario, controller: str, mode: str) -> tuple[Any, Plant, SafetyMonitor]:
    ctrl = build_controller(scenario, controller)
    robot = scenario.robot
    plant: Plant
    if mode == "dynamic":
        plant = RigidBodyPlant(robot, scenario.plant_substeps)
    else:
        plant = KinematicPlant(robot.n)
    if scenario.scene is not None:  # the obstacle family (selfmotion.sim.scene_setup)
        monitor, _ = add_scene(ctrl, scenario)
        return ctrl, plant, monitor
    return ctrl, plant, SafetyMonitor(robot.lower, robot.upper)


def no_compiled_form(scenario: Scenario, controller: str, mode: str) -> str | None:
    """Why ``controller`` has no compiled loop on ``scenario`` (None if it has one)."""
    from selfmotion.sim import compiled

    setup = compiled.prepare(*_setup(scenario, controller, mode))
    return setup if isinstance(setup, str) else None


# (controller, mode) pairs this process has run once on the compiled loop.
_WARM: set[tuple[str, str]] = set()


def _warm_up(scenario: Scenario, controller: str, mode: str) -> None:
    """One 2-step compiled run, so a timed run never includes JIT compilation or
    loading numba's cache."""
    if (controller, mode) in _WARM:
        return
    short = scenario.with_(t_final=2 * scenario.dt)
    ctrl, plant, monitor = _setup(short, controller, mode)
    simulate_scenario(short, ctrl, plant, monitor, mode, engine="compiled")
    _WARM.add((controller, mode))


def run_single(
    scenario: Scenario,
    controller: str,
    mode: str,
    tolerance: float,
    loop: str = "python",
    orientation_tolerance: float = DEFAULT_ORIENTATION_TOLERANCE,
    *,
    limits: str = "all",
    arm: ArmLimits | None = None,
) -> RunMetrics:
    """One closed-loop run of registered method ``controller`` on ``scenario``.

    ``loop`` "python" (the default here, for per-call timings), "compiled"
    (raises if the method has no compiled form) or "auto" (compiled where there
    is one); the module docstring says what the timing columns hold for each.
    ``limits`` is what success counts (selfmotion.core.criteria.LIMIT_CRITERIA,
    default ``all``) and ``arm`` the limits it is scored on (default
    :func:`~selfmotion.robot.limits.arm_limits` of the scenario's arm).
    """
    check_criterion(limits)
    if loop not in LOOPS:
        raise SelfmotionError(f"unknown loop {loop!r}: use auto, python or compiled")
    ctrl, plant, monitor = _setup(scenario, controller, mode)
    if arm is not None and hasattr(ctrl.resolver, "use_limits"):
        ctrl.resolver.use_limits(arm)  # a torque-keeping method keeps the limits it is scored on
    on_compiled = loop == "compiled" or (
        loop == "auto" and no_compiled_form(scenario, controller, mode) is None
    )
    resolve_us = step_us = (float("nan"), float("nan"))
    if on_compiled:
        _warm_up(scenario, controller, mode)
        result = simulate_scenario(scenario, ctrl, plant, monitor, mode, engine="compiled")
        per_step = result.wall_time * 1e6 / max(1, result.log.t.size)
        step_us = (per_step, per_step)
    else:
        timed = TimedResolver(ctrl.resolver)
        ctrl.resolver = timed
        step_samples = time_controller_steps(ctrl) if mode == "dynamic" else []
        result = simulate_scenario(scenario, ctrl, plant, monitor, mode, engine="python")
        resolve_us = median_p95_us(timed.samples_ns)
        step_us = median_p95_us(step_samples)
    family = scenario.name.rsplit("-", 1)[-1]
    robot = scenario.robot
    rows = ClearanceRows.of(ctrl.subtasks) if scenario.scene is not None else None
    return score_run(
        result,
        robot.lower,
        robot.upper,
        scenario=scenario.name,
        family=family,
        controller=controller,
        mode=mode,
        loop=str(result.log.meta.get("engine", "compiled" if on_compiled else "python")),
        tolerance=tolerance,
        resolve_us=resolve_us,
        step_us=step_us,
        clearance=None if rows is None else (rows, score_clearance(result, rows)),
        effort_limit=robot.model.effortLimit,
        orientation_tolerance=orientation_tolerance,
        arm=arm_limits(robot) if arm is None else arm,
        criterion=limits,
    )
