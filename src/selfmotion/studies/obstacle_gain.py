"""How the obstacle push gain k_clear of gradient projection and WLN + null space was
chosen (docs/obstacles.md section 9, the k_c table): success on a *training*
seed of the ``obstacle`` family, never on the test seed 0 of the benchmark table.

Each (gain, method, feasible scenario) is one dynamic 4 s run on the
benchmark's set-up (:mod:`selfmotion.bench.runner`: the obstacle subtask, the
collision monitor); :func:`gain_sweep` counts successes, contact stops and
joint-limit stops per (method, gain).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from selfmotion.bench import single_run
from selfmotion.bench.metrics import score_run
from selfmotion.bench.obstacles import obstacle_verdict
from selfmotion.bench.robots import load_robot
from selfmotion.bench.scenarios import benchmark_scenario
from selfmotion.core.criteria import DEFAULT_TOLERANCE
from selfmotion.core.errors import SelfmotionError
from selfmotion.methods.obstacle_constraint import ClearanceRows
from selfmotion.scenarios.generate import OBSTACLE, GeneratorSettings
from selfmotion.scenarios.paper import Scenario
from selfmotion.sim.loop import simulate_scenario
from selfmotion.sim.scene_setup import score_clearance
from selfmotion.studies.defaults import DEFAULT_GAINS, GAIN_METHODS

__all__ = ["DEFAULT_GAINS", "METHODS", "GainRow", "GainSweep", "gain_sweep", "run_with_gain"]

METHODS = GAIN_METHODS
"""The methods with an obstacle push k_clear."""


@dataclass(frozen=True)
class GainRow:
    """One (method, gain): counts over the sweep's feasible scenarios."""

    method: str
    gain: float
    scenarios: int
    successes: int
    contact_stops: int
    limit_stops: int
    other_stops: int


@dataclass(frozen=True)
class GainSweep:
    """The sweep: robot, seed, the feasible scenarios' indices, a row per (method, gain)."""

    robot: str
    seed: int
    feasible: list[int]
    rows: list[GainRow]


def run_with_gain(scenario: Scenario, method: str, gain: float) -> tuple[bool, str]:
    """One dynamic run of ``method`` with k_clear = ``gain``: (success, stop reason or "")."""
    ctrl, plant, monitor = single_run._setup(scenario, method, "dynamic")
    res = ctrl.resolver
    res.settings = dataclasses.replace(res.settings, k_clear=gain)
    res.use_clearance(res.clearance)
    result = simulate_scenario(scenario, ctrl, plant, monitor, "dynamic", engine="auto")
    rows = ClearanceRows.of(ctrl.subtasks)
    if rows is None:
        raise SelfmotionError(f"{scenario.name} has no obstacle rows: not an obstacle scenario")
    m = score_run(
        result,
        scenario.robot.lower,
        scenario.robot.upper,
        scenario=scenario.name,
        family=OBSTACLE,
        controller=method,
        mode="dynamic",
        tolerance=DEFAULT_TOLERANCE,
        clearance=(rows, score_clearance(result, rows)),
    )
    return bool(m.success), result.stop.reason if result.stop is not None else ""


def gain_sweep(
    robot: str = "wam",
    seed: int = 1,
    scenarios: int = 40,
    gains: Sequence[float] = DEFAULT_GAINS,
    methods: Sequence[str] = METHODS,
    progress: Callable[[GainRow], None] | None = None,
) -> GainSweep:
    """Every (method, gain) on the feasible scenarios among the first ``scenarios`` of
    ``seed`` (seed 0, the test seed, is refused); ``progress`` sees each row."""
    if seed == 0:
        raise SelfmotionError(
            "seed 0 is the test seed of the benchmark table: choose the gain on another"
        )
    unknown = [m for m in methods if m not in METHODS]
    if unknown:
        raise SelfmotionError(f"method {unknown[0]!r} has no k_clear: use {', '.join(METHODS)}")
    model = load_robot(robot, None)
    gen = GeneratorSettings(families=(OBSTACLE,))
    feasible = [i for i in range(scenarios) if obstacle_verdict(gen, i) == "feasible"]
    cases = [benchmark_scenario(model, seed, i, gen) for i in feasible]
    rows: list[GainRow] = []
    for method in methods:
        for gain in gains:
            outcomes = [run_with_gain(sc, method, float(gain)) for sc in cases]
            reasons = [r for _, r in outcomes]
            row = GainRow(
                method=method,
                gain=float(gain),
                scenarios=len(cases),
                successes=sum(ok for ok, _ in outcomes),
                contact_stops=reasons.count("collision"),
                limit_stops=reasons.count("joint_limit"),
                other_stops=sum(bool(r) and r not in ("collision", "joint_limit") for r in reasons),
            )
            rows.append(row)
            if progress is not None:
                progress(row)
    return GainSweep(robot, seed, feasible, rows)
