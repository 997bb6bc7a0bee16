"""What a benchmark runs and where: :class:`BenchmarkConfig` (robot spec, scenario
count and seed, controllers, mode, the simulation loop, what success counts
(``limits``, with per-run velocity / effort overrides), engine, address, workers),
the values its fields take (``MODES``, ``LOOPS``, ``ENGINES``) and
:func:`controllers_for`. Its own module, below both, so the runner
(selfmotion.bench.runner) and the oracle's part of a benchmark
(selfmotion.bench.feasibility) import it at module level."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from selfmotion.bench.choices import ENGINES, LOOPS, MODES
from selfmotion.core.criteria import (
    DEFAULT_ORIENTATION_TOLERANCE,
    DEFAULT_TOLERANCE,
    check_criterion,
)
from selfmotion.core.errors import SelfmotionError
from selfmotion.methods import registry
from selfmotion.robot.limits import ArmLimits, arm_limits
from selfmotion.robot.model import RobotModel
from selfmotion.scenarios.generate import GeneratorSettings

__all__ = ["ENGINES", "LOOPS", "MODES", "BenchmarkConfig", "controllers_for"]




@dataclass(frozen=True)
class BenchmarkConfig:
    """What to run (robot spec, scenario count and seed, controllers, mode, the
    simulation loop) and where (engine, its address, workers)."""

    robot: str = "wam"
    ee_frame: str | None = None
    scenarios: int = 200
    seed: int = 0
    controllers: tuple[str, ...] = ()
    mode: str = "dynamic"
    workers: int = 2
    tolerance: float = DEFAULT_TOLERANCE
    orientation_tolerance: float = DEFAULT_ORIENTATION_TOLERANCE
    generator: GeneratorSettings = field(default_factory=GeneratorSettings)
    loop: str = "auto"
    engine: str = "local"
    address: str | None = None
    base_frame: str | None = None
    limits: str = "all"
    velocity_limit: tuple[float, ...] | None = None
    effort_limit: tuple[float, ...] | None = None
    fault_filter: float | None = None

    def validated(self) -> BenchmarkConfig:
        if self.mode not in MODES:
            raise SelfmotionError(f"unknown mode {self.mode!r}: use 'dynamic' or 'kinematic'")
        if self.scenarios < 1:
            raise SelfmotionError(f"--scenarios must be >= 1, got {self.scenarios}")
        if self.workers < 1:
            raise SelfmotionError(f"--workers must be >= 1, got {self.workers}")
        if self.loop not in LOOPS:
            raise SelfmotionError(f"unknown loop {self.loop!r}: use auto, python or compiled")
        if self.engine not in ENGINES:
            raise SelfmotionError(f"unknown engine {self.engine!r}: use local, dask or ray")
        if not self.tolerance > 0.0:
            raise SelfmotionError(f"the success tolerance must be > 0 m, got {self.tolerance}")
        if not 0.0 < self.orientation_tolerance <= 180.0:
            raise SelfmotionError(
                "the orientation tolerance must be in (0, 180] deg, "
                f"got {self.orientation_tolerance}"
            )
        for name in self.controllers:
            registry.entry(name)
        check_criterion(self.limits)
        return self

    def arm_limits(self, robot: RobotModel) -> ArmLimits:
        """The limits runs are scored on: ``robot``'s, with this run's overrides."""
        return arm_limits(robot).with_overrides(
            self.velocity_limit, self.effort_limit, self.fault_filter
        )

    def controller_names(self) -> tuple[str, ...]:
        return self.controllers or tuple(registry.names())


def controllers_for(names: Sequence[str] | None) -> tuple[str, ...]:
    """Validated controller names (all registered ones when ``names`` is empty)."""
    if not names:
        return tuple(registry.names())
    for n in names:
        registry.entry(n)
    return tuple(names)
