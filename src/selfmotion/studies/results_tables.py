"""The figures of the result tables of docs/benchmark.md and docs/feasibility.md.

docs/benchmark.md, "Reaching the ceiling", quotes four tables made from
``selfmotion benchmark`` folders: the feasibility ceiling of each set
(``ceiling``), the per-method success and torque figures (``methods``), the
planner's solve times (``lookahead``) and the run times (``runtimes``);
docs/feasibility.md quotes the oracle's own runs (``oracle``). A *set* is one
configuration (robot, seed, horizon) made of one or more folders (say the
baselines in one and ``lookahead`` in another): their rows are merged, a
controller in two folders taking the later folder's rows for the figures, and
every figure is recomputed from the rows with :mod:`selfmotion.bench.summary`
(success rates and Wilson intervals, the oracle's verdicts in the ``feasible``
column, the peak-torque and task-cost columns), so no table holds a
hand-copied number.

No run is lost to a later one (issue 21, the held-out protocol of
docs/benchmark.md): every folder's rows stay in the set (``RunSet.all_rows``),
each labelled with its folder, the success criterion it was scored on
(``limits``; ``position`` for folders from before issue 21), the split of its
seed (``development`` / ``test``, selfmotion.bench.labels), the code version
and the date (``before issue 21`` and "" where the folder's meta has none), and
the ``history`` block lists every (folder, controller) with its success and
whether the tables use it or a later folder replaced it.

:func:`results_tables` returns the data; :mod:`selfmotion.report.results_tables`
renders it; ``selfmotion tables results`` runs both.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from selfmotion.bench.feasibility_summary import feasibility_summary
from selfmotion.bench.labels import split_of
from selfmotion.bench.summary import aggregate
from selfmotion.core.errors import SelfmotionError
from selfmotion.studies.ceiling import SetCeiling, set_ceiling
from selfmotion.studies.folders import read_json, read_runs
from selfmotion.studies.lookahead_events import load_events

__all__ = [
    "LABELS",
    "OracleRun",
    "ResultsTables",
    "RunSet",
    "history",
    "load_oracle",
    "load_set",
    "results_tables",
    "run_labels_of",
    "set_figures",
]


# The labels of every row of a set (module docstring), as keys of RunSet.all_rows.
LABELS = ("run_folder", "run_limits", "run_split", "run_code", "run_date")


@dataclass(frozen=True)
class RunSet:
    """One set: its merged rows (a controller in two folders: the later folder's),
    the ``summary.json`` meta of each folder (with the folder's name under
    ``"folder"``), in the order given, and every folder's rows with their labels
    (``LABELS``), none replaced."""

    label: str
    rows: list[dict[str, Any]]
    metas: list[dict[str, Any]]
    all_rows: list[dict[str, Any]] = field(default_factory=list)


def run_labels_of(meta: dict[str, Any], folder: str) -> dict[str, Any]:
    """The labels of a folder's rows from its summary.json meta (module docstring)."""
    seed = meta.get("seed")
    return {
        "run_folder": folder,
        "run_limits": str(meta.get("limits", "position")),
        "run_split": str(meta.get("split") or (split_of(int(seed)) if seed is not None else "")),
        "run_code": str(meta.get("code_version", "before issue 21")),
        "run_date": str(meta.get("date", "")),
    }


def history(s: RunSet) -> list[dict[str, Any]]:
    """One entry per (folder, controller) of ``s``, in order: its labels, runs, successes
    and ``used`` (True: the set's figures come from it; False: a later folder's
    rows of that controller replaced it in the figures, not in the data)."""
    last = {str(r["controller"]): str(r["run_folder"]) for r in s.all_rows}
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in s.all_rows:
        groups.setdefault((str(r["run_folder"]), str(r["controller"])), []).append(r)
    out = []
    for (folder, controller), rs in groups.items():
        out.append({
            **{k: rs[0][k] for k in LABELS},
            "controller": controller,
            "runs": len(rs),
            "wins": sum(bool(r["success"]) for r in rs),
            "used": last[controller] == folder,
        })  # fmt: skip
    return out


@dataclass(frozen=True)
class OracleRun:
    """One ``selfmotion feasibility`` folder: its label, its name and its feasibility.json."""

    label: str
    folder: str
    doc: dict[str, Any]


@dataclass(frozen=True)
class ResultsTables:
    """Everything the five tables show (module docstring).

    ``figures``: label -> :func:`set_figures` of the set; ``metas``: label ->
    the set's folder metas; ``oracles``: the oracle runs in the order given;
    ``events``: label -> event summary (:mod:`~selfmotion.studies.lookahead_events`);
    ``times``: folder name -> wall time measured around the command (s);
    ``history``: label -> :func:`history` of the set; ``ceilings``: label -> the
    set's ceiling with its witnesses (:func:`~selfmotion.studies.ceiling.set_ceiling`,
    against the oracle folder given for the set, if any).
    """

    figures: dict[str, dict[str, Any]]
    metas: dict[str, list[dict[str, Any]]]
    oracles: list[OracleRun] = field(default_factory=list)
    events: dict[str, dict[str, Any]] = field(default_factory=dict)
    times: dict[str, int] = field(default_factory=dict)
    history: dict[str, list[dict[str, Any]]] = field(default_factory=dict)
    ceilings: dict[str, SetCeiling] = field(default_factory=dict)


def _check_folder(folder: Path, needs: str) -> None:
    if not folder.is_dir():
        raise SelfmotionError(f"result folder {folder} does not exist")
    if not ((folder / needs).is_file() or (folder / f"{needs}.gz").is_file()):
        raise SelfmotionError(f"result folder {folder} has no {needs}")


def load_set(label: str, folders: Sequence[Path]) -> RunSet:
    """The merged rows of ``folders`` (a controller in two: the later folder's rows
    win for the figures), their metas, and every folder's rows labelled."""
    if not folders:
        raise SelfmotionError(f"set {label!r} names no folder")
    by_controller: dict[str, list[dict[str, Any]]] = {}
    metas: list[dict[str, Any]] = []
    every: list[dict[str, Any]] = []
    for folder in folders:
        _check_folder(folder, "summary.json")
        summary = read_json(folder / "summary.json")
        labels = run_labels_of(summary["meta"], folder.name)
        mine: dict[str, list[dict[str, Any]]] = {}
        for r in read_runs(folder):
            mine.setdefault(str(r["controller"]), []).append(r)
            every.append({**r, **labels})
        by_controller.update(mine)
        metas.append({**summary["meta"], "folder": folder.name})
    rows = [r for rs in by_controller.values() for r in rs]
    return RunSet(label, rows, metas, every)


def _index(scenario: str) -> int:
    """The scenario's index in its seed, from its name (``wam7-0042-line`` -> 42)."""
    return int(scenario.split("-")[1])


def set_figures(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The set's oracle verdicts (``feasibility``, :func:`feasibility_summary`) and per
    controller (``controllers``): :func:`aggregate`, the feasibility figures, the
    failing feasible scenarios' indices (``feasible_failures``), the joint-limit
    stops on feasible scenarios (``limit_stops_feasible``) and the successes
    (``wins``)."""
    controllers = list(dict.fromkeys(str(r["controller"]) for r in rows))
    scenarios = sorted({str(r["scenario"]) for r in rows})
    verdict = {str(r["scenario"]): str(r.get("feasible", "")) for r in rows}
    verdicts = {_index(s): (verdict[s] or "unknown") for s in scenarios}
    feas = feasibility_summary(list(rows), controllers, len(scenarios), verdicts)
    out: dict[str, Any] = {"feasibility": feas, "controllers": {}}
    for c in controllers:
        mine = [r for r in rows if r["controller"] == c]
        fails = sorted(
            _index(str(r["scenario"]))
            for r in mine
            if r.get("feasible") == "feasible" and not r["success"]
        )
        out["controllers"][c] = {
            **aggregate(mine),
            **feas["controllers"][c],
            "feasible_failures": fails,
            "limit_stops_feasible": sum(
                bool(r["limit_violation"]) for r in mine if r.get("feasible") == "feasible"
            ),
            "wins": sum(bool(r["success"]) for r in mine),
        }
    return out


def load_oracle(label: str, folder: Path) -> OracleRun:
    """A ``selfmotion feasibility`` folder's feasibility.json (or .json.gz)."""
    _check_folder(folder, "feasibility.json")
    return OracleRun(label, folder.name, read_json(folder / "feasibility.json"))


def _with_verdicts(
    rows: list[dict[str, Any]], oracle: OracleRun | None
) -> list[dict[str, Any]]:
    """The rows, each without a verdict of its own (a benchmark run without the oracle)
    given the set's oracle folder's (a scenario it does not cover stays unknown)."""
    if oracle is None:
        return rows
    verdict = {int(r["index"]): str(r["status"]) for r in oracle.doc["rows"]}
    return [
        r if r.get("feasible") else {**r, "feasible": verdict.get(_index(str(r["scenario"])), "")}
        for r in rows
    ]


def _same_scenarios(s: RunSet, o: OracleRun) -> None:
    """The oracle run asked about the set's scenarios: same arm, seed and horizon."""
    for m in s.metas:
        for key in ("robot", "seed", "t_final"):
            if key in o.doc and key in m and o.doc[key] != m[key]:
                raise SelfmotionError(
                    f"set {s.label!r}: folder {m['folder']} has {key} {m[key]!r}, the oracle "
                    f"folder {o.folder} {o.doc[key]!r}: not the same scenarios"
                )


def results_tables(
    sets: Sequence[tuple[str, Sequence[Path]]],
    oracles: Sequence[tuple[str, Path]] = (),
    events: Sequence[tuple[str, Path]] = (),
    times: dict[str, int] | None = None,
    set_oracles: Sequence[tuple[str, Path]] = (),
) -> ResultsTables:
    """The data of the tables: ``sets`` (label, folders), ``oracles`` (label,
    feasibility folder), ``events`` (label, event log or events_summary.json) and
    ``times`` (folder name -> s), each in the order the tables list them;
    ``set_oracles`` (set label, feasibility folder): the oracle run whose verdicts
    and proofs a set's ceiling is judged against, and whose verdicts fill the
    ``feasible`` column of the set's rows that have none (a benchmark run with
    ``--no-feasibility``); a set not named: its rows' ``feasible`` column, no proofs."""
    loaded = [load_set(label, folders) for label, folders in sets]
    known = {s.label for s in loaded}
    oracle_of: dict[str, OracleRun] = {}
    for label, folder in set_oracles:
        if label not in known:
            raise SelfmotionError(f"oracle folder {folder} is given for set {label!r}, "
                                  "which is not one of the sets")
        oracle_of[label] = load_oracle(label, folder)
    ceilings = {}
    for s in loaded:
        o = oracle_of.get(s.label)
        if o is not None:
            _same_scenarios(s, o)
        ceilings[s.label] = set_ceiling(
            s.label, s.all_rows, None if o is None else o.doc, None if o is None else o.folder
        )
    return ResultsTables(
        figures={s.label: set_figures(_with_verdicts(s.rows, oracle_of.get(s.label)))
                 for s in loaded},
        metas={s.label: s.metas for s in loaded},
        oracles=[load_oracle(label, folder) for label, folder in oracles],
        events={label: load_events(path) for label, path in events},
        times=dict(times or {}),
        history={s.label: history(s) for s in loaded},
        ceilings=ceilings,
    )
