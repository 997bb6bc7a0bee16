"""Per-step timing of a resolver and of a whole controller step (microseconds)."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from selfmotion.control.torque import TaskSpaceController
from selfmotion.methods.base import Resolution, Resolver, ResolverInput

__all__ = ["TimedResolver", "median_p95_us", "time_controller_steps"]


class TimedResolver:
    """Wraps a Resolver and records the wall time of every ``resolve`` call (ns)."""

    def __init__(self, inner: Resolver) -> None:
        self.inner = inner
        self.name = inner.name
        # A torque-keeping resolver still gets its TorqueMap (methods/base.py).
        self.needs_torque_map = bool(getattr(inner, "needs_torque_map", False))
        self.samples_ns: list[int] = []

    def reset(self) -> None:
        self.inner.reset()
        self.samples_ns.clear()

    def resolve(self, inp: ResolverInput) -> Resolution:
        start = time.perf_counter_ns()
        res = self.inner.resolve(inp)
        self.samples_ns.append(time.perf_counter_ns() - start)
        return res


def time_controller_steps(controller: TaskSpaceController) -> list[int]:
    """Record the wall time (ns) of every ``controller.step`` call from now on.

    The whole torque-level step: kinematics, subtasks, resolver and the law (41).
    """
    samples: list[int] = []
    inner: Callable[..., Any] = controller.step

    def timed(*args: Any, **kwargs: Any) -> Any:
        start = time.perf_counter_ns()
        out = inner(*args, **kwargs)
        samples.append(time.perf_counter_ns() - start)
        return out

    setattr(controller, "step", timed)  # noqa: B010 - instance override of a method
    return samples


def median_p95_us(samples_ns: list[int]) -> tuple[float, float]:
    """(median, 95th percentile) in microseconds; NaN for no samples."""
    if not samples_ns:
        return float("nan"), float("nan")
    a = np.asarray(samples_ns, dtype=float) / 1e3
    return float(np.median(a)), float(np.percentile(a, 95))
