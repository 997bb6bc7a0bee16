"""A per-scenario cache of oracle verdicts, so a rerun does not solve again.

Each verdict is one JSON file ``<key>.json`` in the cache directory: the
``cache_dir`` argument, else the environment variable ``SELFMOTION_CACHE``,
else ``~/.cache/selfmotion/feasibility/``. The key is the SHA-256 of

* the arm: its name and the arrays the oracle reads (joint placements and
  axes, end-effector placement, joint limits, velocity limits), so a URDF
  whose kinematic content changes gets new keys and a renamed copy of the
  same file does not;
* seed, index and the generator settings the scenario was drawn with, and
  the scenario itself (q0, qd0, horizon, dt, the trajectory's repr), so a
  change of the generator's code is noticed too;
* the oracle settings and ``CACHE_VERSION`` (bumped when the method changes);
  under the ``limits`` criterion also the criterion's name, the resolved velocity
  and effort limits it judges on and ``LIMITS_CACHE_VERSION``, so its verdicts
  never share a key with the ``kinematic-legacy`` ones (whose keys are unchanged,
  so caches filled before issue 21 still answer the legacy criterion);
* for a pose scenario (a task with an orientation, issue 20) also the task, the
  angle tolerance, the target pose x_d(T) and ``POSE_CACHE_VERSION``, so pose and
  position verdicts never share a key; a position scenario's key is what it was.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import asdict, is_dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.robot.chain import SerialChain
from selfmotion.robot.limits import velocity_limits
from selfmotion.robot.model import RobotModel

if TYPE_CHECKING:
    from selfmotion.scenarios.paper import Scenario

__all__ = [
    "CACHE_VERSION",
    "ENV_VAR",
    "LIMITS_CACHE_VERSION",
    "POSE_CACHE_VERSION",
    "ResultCache",
    "cache_dir",
    "robot_fingerprint",
    "scenario_key",
]

CACHE_VERSION = 2
LIMITS_CACHE_VERSION = 3
POSE_CACHE_VERSION = 1
ENV_VAR = "SELFMOTION_CACHE"


def cache_dir(path: str | Path | None = None) -> Path:
    """``path``, else $SELFMOTION_CACHE, else ~/.cache/selfmotion/feasibility."""
    if path is not None:
        return Path(path)
    env = os.environ.get(ENV_VAR)
    if env:
        return Path(env)
    return Path.home() / ".cache" / "selfmotion" / "feasibility"


def robot_fingerprint(robot: RobotModel) -> str:
    """SHA-256 of the arm's name and kinematic arrays (see the module docstring)."""
    arrays = SerialChain.from_model(robot).arrays
    h = hashlib.sha256(robot.name.encode())
    for a in (arrays[0], arrays[1], arrays[2], arrays[9], arrays[10]):
        h.update(np.ascontiguousarray(a, dtype=float).tobytes())
    h.update(str(int(arrays[8])).encode())
    for a in (robot.lower, robot.upper, velocity_limits(robot.model.velocityLimit)):
        h.update(np.ascontiguousarray(a, dtype=float).tobytes())
    return h.hexdigest()


def _plain(obj: Any) -> Any:
    if is_dataclass(obj) and not isinstance(obj, type):
        return asdict(obj)
    return obj


def scenario_key(scenario: Scenario, seed: int, index: int, generator: Any, oracle: Any) -> str:
    """The cache key of one verdict (hex SHA-256)."""
    settings = oracle.as_dict() if hasattr(oracle, "as_dict") else _plain(oracle)
    payload: dict[str, Any] = {
        "version": CACHE_VERSION,
        "robot": robot_fingerprint(scenario.robot),
        "seed": int(seed),
        "index": int(index),
        "generator": _plain(generator),
        "oracle": settings,
        "q0": np.asarray(scenario.q0, dtype=float).round(15).tolist(),
        "qd0": np.asarray(scenario.qd0, dtype=float).round(15).tolist(),
        "t_final": scenario.t_final,
        "dt": scenario.dt,
        "trajectory": repr(scenario.trajectory),
    }
    if not getattr(oracle, "legacy", True):
        from selfmotion.feasibility.oracle_settings import (
            joint_effort_limits,
            joint_velocity_limits,
        )

        payload["version"] = LIMITS_CACHE_VERSION
        payload["criterion"] = oracle.criterion
        payload["velocity_limits"] = joint_velocity_limits(scenario.robot, oracle).tolist()
        payload["effort_limits"] = joint_effort_limits(scenario.robot, oracle).tolist()
    task = getattr(scenario, "task", None)
    if task is not None and task.has_orientation:
        # A pose verdict: the task, its angle tolerance and the target pose at T (the
        # trajectory's repr holds the orientation too; the sample makes it explicit),
        # so a pose verdict never answers a position question or another tolerance.
        payload["pose_version"] = POSE_CACHE_VERSION
        payload["task"] = repr(task)
        payload["orientation_tolerance"] = float(oracle.orientation_tolerance)
        x_t = scenario.trajectory(float(scenario.t_final))[0]
        payload["target_pose"] = np.asarray(x_t, dtype=float).round(15).tolist()
    text = json.dumps(payload, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


class ResultCache:
    """Verdict rows (dicts) stored as ``<dir>/<key>.json``."""

    def __init__(self, path: str | Path | None = None) -> None:
        self.path = cache_dir(path)

    def get(self, key: str) -> dict[str, Any] | None:
        """The stored row, or None (also for an unreadable file)."""
        try:
            data = json.loads((self.path / f"{key}.json").read_text())
        except (OSError, json.JSONDecodeError):
            return None
        return data if isinstance(data, dict) else None

    def put(self, key: str, row: dict[str, Any]) -> None:
        """Store ``row`` atomically (write a temporary file, then rename)."""
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            tmp = self.path / f".{key}.{os.getpid()}.tmp"
            tmp.write_text(json.dumps(row, default=float))
            tmp.replace(self.path / f"{key}.json")
        except OSError as exc:
            raise SelfmotionError(
                f"cannot write the feasibility cache {self.path}: {exc.strerror or exc}"
            ) from None
