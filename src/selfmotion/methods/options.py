"""The documented choices the paper leaves open, shared by every method's controller.

``ControllerOptions`` configures the APF resolvers (the projection of (45),
the fuzzy engine) and the torque law (41) around any method (the reference
hold and the acceleration feed-forward, docs/discrete_time.md), and says
which simulation loop runs a scenario.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FUZZY_INPUT_SCALE, W_ITERATIONS, check_choice
from selfmotion.fuzzy.membership import family_by_name

if TYPE_CHECKING:  # a Literal alias: importing subtasks.apf at run time loads numba
    from selfmotion.subtasks.apf import Projection

__all__ = ["ControllerOptions", "Engine", "Kind"]

Engine = Literal["auto", "python", "compiled"]
"""Which simulation loop runs a scenario: the compiled one where the run has a
packed form ("auto"), or one of the two explicitly (sim/loop.py)."""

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
