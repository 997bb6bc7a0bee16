"""The subtask interface: a block of functions beta_i(q) that must stay positive."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from selfmotion.core.validation import FloatArray
from selfmotion.robot.model import Kinematics

__all__ = ["Subtask", "SubtaskValues", "evaluate_subtasks"]


@dataclass(frozen=True)
class SubtaskValues:
    """beta_i(q), shape (j,), and d beta_i / d q, shape (j, n)."""

    beta: FloatArray
    gradient: FloatArray


class Subtask(Protocol):
    """A block of subtask functions; the objective is beta_i(q) > 0."""

    name: str
    size: int

    def evaluate(self, q: FloatArray, kin: Kinematics) -> SubtaskValues:
        """beta(q) and its gradient at q (kin is the forward kinematics at q)."""
        ...

    def labels(self) -> list[str]:
        """One label per beta_i, for logs and plots."""
        ...


def evaluate_subtasks(subtasks: Sequence[Subtask], q: FloatArray, kin: Kinematics) -> SubtaskValues:
    """Stack every block's beta and gradient, in order."""
    parts = [s.evaluate(q, kin) for s in subtasks]
    return SubtaskValues(
        beta=np.concatenate([p.beta for p in parts]),
        gradient=np.concatenate([p.gradient for p in parts], axis=0),
    )
