"""Desired task trajectories x_d(t) (m) and their velocities (m/s)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray, as_vector

__all__ = ["Lissajous", "SampledTrajectory", "Trajectory"]


class Trajectory(Protocol):
    """x_d(t) and xd_d(t)."""

    def __call__(self, t: float) -> tuple[FloatArray, FloatArray]: ...


class SampledTrajectory(Trajectory, Protocol):
    """A trajectory that can also be evaluated at an array of times at once."""

    def sample(self, t: float | FloatArray) -> tuple[FloatArray, FloatArray]:
        """x_d and xd_d (rows for an array of times)."""
        ...


@dataclass(frozen=True)
class Lissajous:
    """x_d,i(t) = centre_i + amplitude_i sin(omega_i t + phase_i).

    The paper's "figure-eight" (Section 5) is centre (-0.1, 0.3, 0.3) m,
    amplitude (0.1, 0, 0.2) m, omega (0.2, 0, 0.1) rad/s, phase (0, 0, pi/2).
    """

    centre: tuple[float, float, float]
    amplitude: tuple[float, float, float]
    omega: tuple[float, float, float]
    phase: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("centre", "amplitude", "omega", "phase"):
            try:
                as_vector(getattr(self, name), 3, f"trajectory {name}")
            except SelfmotionError:
                raise
        object.__setattr__(self, "_c", np.asarray(self.centre, dtype=float))
        object.__setattr__(self, "_a", np.asarray(self.amplitude, dtype=float))
        object.__setattr__(self, "_w", np.asarray(self.omega, dtype=float))
        object.__setattr__(self, "_p", np.asarray(self.phase, dtype=float))

    def __call__(self, t: float) -> tuple[FloatArray, FloatArray]:
        return self.sample(t)

    def sample(self, t: float | FloatArray) -> tuple[FloatArray, FloatArray]:
        """x_d and xd_d at a time (shape (3,)) or at each of an array of times (rows)."""
        arg = np.multiply.outer(t, self._w) + self._p  # type: ignore[attr-defined]
        x = self._c + self._a * np.sin(arg)  # type: ignore[attr-defined]
        xd = self._a * self._w * np.cos(arg)  # type: ignore[attr-defined]
        return x, xd
