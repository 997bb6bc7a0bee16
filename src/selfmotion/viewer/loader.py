"""PATH -> :class:`Recording`: a run log, an output folder or a scenario file.

* a ``.npz`` run log: its arm is the one named by the folder's manifest.json
  (``reproduce`` / ``experiment`` with ``--scenario``: that file's arm and
  scene), else ``--robot`` (default: the WAM, the only 7-joint arm a bare log
  can be assumed to come from; a log of another joint count needs ``--robot``);
* a ``reproduce`` / ``experiment`` folder: every run log in it (conventional,
  proposed), side by side;
* a ``benchmark`` folder: its runs.csv as a scenarios x methods table; the
  chosen runs are re-run from the manifest's settings (a benchmark keeps no
  per-run logs), see :class:`BenchmarkSource`;
* a ``.toml`` scenario file: the given methods run on it (default: proposed).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from selfmotion.viewer.geometry import ArmShapes, arm_shapes
from selfmotion.viewer.recording import (
    DISPLAY_RATE,
    BenchmarkTable,
    Recording,
    track_from_log,
)
from selfmotion.viewer.sources import (
    FAULT_CURRENT_A,
    Obstacle,
    RunLog,
    Scenario,
    SelfmotionError,
    arm_urdf,
    benchmark_rows,
    load_arm,
    load_run_log,
    load_scenario_file,
    read_manifest,
    rerun_benchmark,
    simulate_method,
)

__all__ = ["BenchmarkSource", "build_recording", "load_path"]


def _effort(arm: ArmShapes) -> np.ndarray | None:
    lim = np.asarray(arm.robot.model.effortLimit, dtype=float)
    return lim if np.isfinite(lim).all() and (lim < 1e30).all() else None


def build_recording(
    title: str,
    arm: ArmShapes,
    logs: list[tuple[str, RunLog]],
    obstacles: list[Obstacle],
    rate: float = DISPLAY_RATE,
    notes: list[str] | None = None,
) -> Recording:
    """Tracks of ``logs`` on one display clock (the longest run's)."""
    for label, log in logs:
        if log.q.shape[1] != arm.robot.n:
            raise SelfmotionError(
                f"run log {label!r} has {log.q.shape[1]} joints but arm {arm.robot.name!r} has "
                f"{arm.robot.n}: give the arm with --robot"
            )
    t_end = max(float(log.t[-1]) for _, log in logs)
    frames = int(np.floor(t_end * rate + 1e-9)) + 1
    tracks = [track_from_log(log, arm, label, obstacles, rate, frames) for label, log in logs]
    return Recording(
        title=title,
        arm=arm,
        tracks=tracks,
        obstacles=obstacles,
        effort_limit=_effort(arm),
        current_limit=FAULT_CURRENT_A if arm.robot.name == "wam7" else None,
        rate=rate,
        notes=list(notes or []),
    )


def _arm_from_spec(spec: str, ee_frame: str | None = None) -> ArmShapes:
    robot = load_arm(spec, ee_frame)
    return arm_shapes(robot, arm_urdf(spec))


def _obstacles(scenario: Scenario | None) -> list[Obstacle]:
    return [] if scenario is None or scenario.scene is None else list(scenario.scene.obstacles)


def _folder_scenario(folder: Path) -> Scenario | None:
    """The scenario file a reproduce/experiment folder was run on (None: the paper's)."""
    manifest = read_manifest(folder) or {}
    options = manifest.get("options") or {}
    name = options.get("scenario") if isinstance(options, dict) else None
    if not name:
        return None
    path = Path(name)
    if not path.is_file() and not path.is_absolute():
        path = folder.parent / name  # the manifest keeps the path as it was typed
    if not path.is_file():
        raise SelfmotionError(f"{folder} was run on scenario file {name}, which is not there now")
    return load_scenario_file(path)


def _is_run_log(path: Path) -> bool:
    return path.suffix == ".npz" and not path.name.endswith("_currents.npz")


class BenchmarkSource:
    """A benchmark folder: the table, and runs re-made on demand (cached)."""

    def __init__(self, folder: Path, rate: float = DISPLAY_RATE) -> None:
        manifest = read_manifest(folder) or {}
        identity = manifest.get("benchmark")
        rows = benchmark_rows(folder)
        if not isinstance(identity, dict) or not rows:
            raise SelfmotionError(f"{folder} holds no finished benchmark run (no runs.csv rows)")
        scenarios: list[str] = []
        methods: list[str] = []
        cells: dict[tuple[str, str], dict[str, Any]] = {}
        for row in rows:
            s, m = str(row["scenario"]), str(row["controller"])
            scenarios += [s] if s not in scenarios else []
            methods += [m] if m not in methods else []
            cells[(s, m)] = row
        self.table = BenchmarkTable(scenarios, methods, cells, identity)
        self.rate = rate
        self.folder = folder
        self._arm: ArmShapes | None = None
        self._runs: dict[tuple[str, str], tuple[Scenario, RunLog]] = {}

    def run(self, scenario: str, method: str) -> tuple[Scenario, RunLog]:
        key = (scenario, method)
        if key not in self._runs:
            rerun = rerun_benchmark(self.table.identity, scenario, method)
            self._runs[key] = (rerun.scenario, rerun.log)
        return self._runs[key]

    def first_choice(self) -> tuple[str, list[str]]:
        """The first scenario on which some method failed (else the first), and
        its first two methods, the failing one first."""
        t = self.table
        for s in t.scenarios:
            failed = [m for m in t.methods if (s, m) in t.cells and not t.cells[(s, m)]["success"]]
            if failed:
                rest = [m for m in t.methods if m != failed[0]]
                return s, [failed[0], *rest[:1]]
        return t.scenarios[0], t.methods[:2]

    def recording(self, scenario: str, methods: list[str]) -> Recording:
        runs = [self.run(scenario, m) for m in methods]
        scen = runs[0][0]
        if self._arm is None:
            ident = self.table.identity
            self._arm = arm_shapes(scen.robot, arm_urdf(str(ident.get("robot", "wam"))))
        rec = build_recording(
            f"benchmark {self.folder.name}: {scenario}",
            self._arm,
            [(m, log) for m, (_, log) in zip(methods, runs, strict=True)],
            _obstacles(scen),
            self.rate,
            ["benchmark runs are re-run from the folder's manifest (no per-run logs are kept)"],
        )
        rec.benchmark = self.table
        return rec


def load_path(
    path: Path,
    robot: str | None = None,
    methods: list[str] | None = None,
    rate: float = DISPLAY_RATE,
) -> Recording | BenchmarkSource:
    """What ``selfmotion view PATH`` opens (module docstring); SelfmotionError on bad input."""
    if not path.exists():
        raise SelfmotionError(f"{path} does not exist")
    if path.is_dir():
        manifest = read_manifest(path) or {}
        if manifest.get("command") == "benchmark" or (path / "runs.csv").is_file():
            return BenchmarkSource(path, rate)
        logs = sorted(p for p in path.glob("*.npz") if _is_run_log(p))
        if not logs:
            raise SelfmotionError(
                f"{path} holds no run: no run log (.npz) and no benchmark runs.csv"
            )
        scenario = _folder_scenario(path)
        if scenario is not None and not robot:
            arm = arm_shapes(scenario.robot)
        else:
            arm = _arm_from_spec(robot or "wam")
        loaded = [(p.stem, load_run_log(p)) for p in logs]
        return build_recording(f"{manifest.get('command', 'runs')} {path.name}", arm, loaded,
                               _obstacles(scenario), rate)  # fmt: skip
    if path.suffix == ".npz":
        log = load_run_log(path)
        scenario = _folder_scenario(path.parent) if robot is None else None
        notes = []
        if scenario is not None:
            arm = arm_shapes(scenario.robot)
        else:
            if robot is None and log.q.shape[1] != 7:
                raise SelfmotionError(
                    f"run log {path} has {log.q.shape[1]} joints: name its arm with --robot"
                )
            arm = _arm_from_spec(robot or "wam")
            if robot is None:
                notes.append("arm assumed: the WAM (a bare run log does not name its arm)")
        return build_recording(path.name, arm, [(path.stem, log)], _obstacles(scenario), rate,
                               notes)  # fmt: skip
    if path.suffix == ".toml":
        scenario = load_scenario_file(path)
        arm = arm_shapes(scenario.robot)
        chosen = methods or ["proposed"]
        runs = [(m, simulate_method(scenario, m)) for m in chosen]
        return build_recording(f"scenario {scenario.name}", arm, runs, _obstacles(scenario), rate)
    raise SelfmotionError(
        f"{path}: give a run log (.npz), an output folder or a scenario file (.toml)"
    )
