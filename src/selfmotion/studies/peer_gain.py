"""Is a peer's failure its configuration? pink's and mink's frame-task gain, swept.

The peers run as their documentation recommends (docs/baselines.md, "pink and
mink themselves"): a frame task at gain 1, a dead-beat correction of the whole
error in one control period, bounded by the velocity limit. On the benchmark's
dynamic plant that fails nearly every scenario by a velocity or torque fault
(docs/benchmark.md). A user would lower the gain before giving up on the
library, so this study asks whether some gain makes the peer succeed: each
(gain, scenario) is one benchmark run (:func:`selfmotion.bench.single_run.run_single`,
the Python loop, success under the criterion asked) of the peer built with
``PeerSettings(gain=g)``, its other settings as in the benchmark.

The frame task's law is J v dt = gain (x_d - x), so gain g at the control period
dt is a first-order correction at rate g / dt (1/s): at dt = 1 ms, g = 0.03 is
30 1/s, near selfmotion's alpha.
"""

from __future__ import annotations

import statistics
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

from selfmotion.bench import single_run
from selfmotion.bench.robots import load_robot
from selfmotion.bench.scenarios import benchmark_scenario
from selfmotion.core.criteria import DEFAULT_TOLERANCE
from selfmotion.core.errors import SelfmotionError
from selfmotion.methods import registry
from selfmotion.methods.peer_common import PeerSettings
from selfmotion.scenarios.families import FAMILIES, POSE_FAMILIES
from selfmotion.scenarios.generate import GeneratorSettings

__all__ = ["PEERS", "PeerGainRow", "PeerGainSweep", "peer_gain_sweep"]

PEERS = ("pink", "mink")
"""The peers whose frame-task gain the sweep varies."""


@dataclass(frozen=True)
class PeerGainRow:
    """One (peer, gain) over the sweep's scenarios: successes; the runs that met the
    position criterion (completed, no joint-limit stop, final error under the
    tolerance); the first limit fault of each failed run by kind; the median over
    runs of max_t max_i |qd_i| / qd_max_i (1: on the limit)."""

    peer: str
    gain: float
    scenarios: int
    successes: int
    position_successes: int
    faults: dict[str, int]
    velocity_ratio_median: float


@dataclass(frozen=True)
class PeerGainSweep:
    """The sweep's set-up (arm, peer, seed, task, horizon t_final and control period
    dt, s; the success criterion ``limits``) and a row per gain."""

    robot: str
    peer: str
    seed: int
    task: str
    t_final: float
    dt: float
    limits: str
    rows: list[PeerGainRow]


def peer_gain_sweep(
    robot: str = "wam",
    peer: str = "pink",
    gains: Sequence[float] = (1.0, 0.3, 0.1, 0.03),
    scenarios: int = 20,
    seed: int = 0,
    task: str = "pose",
    t_final: float = 4.0,
    limits: str = "all",
) -> PeerGainSweep:
    """A row per gain: ``peer`` on scenarios 0..``scenarios``-1 of ``seed`` (the pose
    families for ``task="pose"``, else the default cycle), dynamic, ``t_final`` s,
    success counting ``limits``. Gain 1 is the benchmark's own configuration, so its
    runs are the benchmark's rows for the same scenarios."""
    if peer not in PEERS:
        raise SelfmotionError(f"peer must be one of {', '.join(PEERS)}, got {peer!r}")
    if task not in ("position", "pose"):
        raise SelfmotionError(f"task must be position or pose, got {task!r}")
    for g in gains:
        if not g > 0.0:
            raise SelfmotionError(f"every gain must be > 0, got {g!r}")
    arm = load_robot(robot)
    gen = GeneratorSettings(t_final=t_final, families=POSE_FAMILIES if task == "pose" else FAMILIES)
    cases = [benchmark_scenario(arm, seed, i, gen) for i in range(scenarios)]
    name = f"_{peer}_gain_sweep"
    rows: list[PeerGainRow] = []
    for g in gains:
        factory = registry.peer_factory(peer, PeerSettings(gain=g))
        registry.register(name, factory, f"{peer}, frame-task gain {g}")
        try:
            runs = [
                single_run.run_single(s, name, "dynamic", DEFAULT_TOLERANCE, limits=limits)
                for s in cases
            ]
        finally:
            registry.unregister(name)
        faults = Counter(r.limit_fault or "other" for r in runs if not r.success)
        rows.append(PeerGainRow(
            peer=peer, gain=float(g), scenarios=len(runs),
            successes=sum(r.success for r in runs),
            position_successes=sum(r.success_position for r in runs),
            faults=dict(sorted(faults.items())),
            velocity_ratio_median=statistics.median(r.velocity_ratio for r in runs),
        ))  # fmt: skip
    return PeerGainSweep(robot, peer, seed, task, t_final, gen.dt, limits, rows)
