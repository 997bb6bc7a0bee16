"""The feasibility ceiling with its witnesses (issue 21, "Targets").

A method's success is a witness of feasibility: the run is a trajectory the arm
followed from the scenario's start, inside every limit success counted, to the
tolerance. So a scenario is **feasible** when the oracle found a trajectory (its
``feasible`` verdict) *or* some method succeeded on it, and the ceiling is the
union of the two, with how many scenarios came from the oracle only, from the
methods only, and from both. A scenario is **infeasible (proved)** only when the
oracle's infeasible verdict carries a proof (the radial bound, ``proved``); an
infeasible verdict without one (the kinematic-legacy oracle's on the Panda) is
**unknown**, like every scenario with neither a witness nor a proof.

Two checks come with it. No method may succeed on a proved-infeasible scenario
(``contradictions``: a proof and a witness cannot both hold, so one of them is
wrong). A success on an unproved infeasible verdict (``refuted``) is not a
contradiction: it shows the verdict was wrong, and the scenario counts as
feasible.

A witness is only as good as the criterion its run was scored on: the union is
meaningful when the rows' success criterion (``--limits``) is the question the
oracle answered (``position`` with the kinematic-legacy oracle, whose stricter
bounds make its feasible verdicts feasible under ``position`` too; ``all`` with
the ``limits`` oracle on the arm's limits). :class:`SetCeiling` carries both
names so a table can say which it is.

:func:`ceiling` works on rows and verdicts; :func:`set_ceiling` on a result set and
the ``selfmotion feasibility`` folder of its scenarios. Both return data; the
rendering is :func:`selfmotion.report.results_tables.witness_block`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from selfmotion.bench.stats import wilson
from selfmotion.core.errors import SelfmotionError

__all__ = ["Ceiling", "SetCeiling", "ceiling", "oracle_criterion", "scenario_index", "set_ceiling"]


def scenario_index(scenario: str) -> int:
    """The scenario's index in its seed, from its name (``wam7-0042-line`` -> 42)."""
    return int(scenario.split("-")[1])


@dataclass(frozen=True)
class Ceiling:
    """The ceiling of one set of scenarios (module docstring); indices are the
    scenarios' indices in their seed.

    ``oracle_feasible``: the oracle's feasible verdicts; ``witnesses``: index -> the
    methods that succeeded there; ``proved_infeasible`` / ``unproved_infeasible``:
    the oracle's infeasible verdicts with and without a proof; ``contradictions``
    and ``refuted``: (index, method) successes on those."""

    scenarios: int
    oracle_feasible: frozenset[int]
    witnesses: Mapping[int, tuple[str, ...]]
    proved_infeasible: frozenset[int]
    unproved_infeasible: frozenset[int]
    contradictions: tuple[tuple[int, str], ...]
    refuted: tuple[tuple[int, str], ...]

    @property
    def feasible(self) -> list[int]:
        """The union: the oracle's feasible verdicts and every scenario a method won."""
        return sorted(self.oracle_feasible | set(self.witnesses))

    @property
    def from_oracle_only(self) -> int:
        return len(self.oracle_feasible - set(self.witnesses))

    @property
    def from_methods_only(self) -> int:
        return len(set(self.witnesses) - self.oracle_feasible)

    @property
    def from_both(self) -> int:
        return len(self.oracle_feasible & set(self.witnesses))

    @property
    def infeasible(self) -> list[int]:
        """Proved infeasible, and no method succeeded (a contradiction stays listed in
        ``contradictions``; the scenario is then neither, so it is not counted here)."""
        return sorted(self.proved_infeasible - set(self.witnesses))

    @property
    def unknown(self) -> list[int]:
        """Neither a witness nor a proof (an unproved infeasible verdict included)."""
        settled = set(self.feasible) | self.proved_infeasible
        return [i for i in range(self.scenarios) if i not in settled]

    @property
    def rate(self) -> float:
        """The ceiling: feasible / scenarios (unknown counts as not feasible)."""
        return len(self.feasible) / self.scenarios if self.scenarios else float("nan")

    @property
    def ci95(self) -> tuple[float, float]:
        """Wilson 95 % interval of :attr:`rate`."""
        return wilson(len(self.feasible), self.scenarios)

    def witnesses_by_method(self) -> dict[str, int]:
        """Per method, the scenarios it won that the oracle did not call feasible."""
        out: dict[str, int] = {}
        for i, methods in self.witnesses.items():
            if i in self.oracle_feasible:
                continue
            for m in methods:
                out[m] = out.get(m, 0) + 1
        return out

    def as_dict(self) -> dict[str, Any]:
        """Counts and indices, JSON-ready."""
        return {
            "scenarios": self.scenarios,
            "feasible": len(self.feasible),
            "from_oracle_only": self.from_oracle_only,
            "from_methods_only": self.from_methods_only,
            "from_both": self.from_both,
            "infeasible_proved": len(self.infeasible),
            "unknown": len(self.unknown),
            "ceiling": self.rate,
            "ceiling_ci95": list(self.ci95),
            "infeasible_scenarios": self.infeasible,
            "unknown_scenarios": self.unknown,
            "contradictions": [list(c) for c in self.contradictions],
            "refuted": [list(c) for c in self.refuted],
            "witnesses_by_method": self.witnesses_by_method(),
        }


def ceiling(
    rows: Sequence[Mapping[str, Any]],
    verdicts: Mapping[int, str],
    proved: Iterable[int] | None = None,
    scenarios: int | None = None,
) -> Ceiling:
    """The ceiling of ``rows`` (every method's runs, ``scenario`` and ``success``) and
    the oracle's ``verdicts`` (index -> feasible / infeasible / unknown).

    ``proved``: the infeasible verdicts that carry a proof; None: all of them (the
    ``limits`` criterion, which calls nothing infeasible without one).
    ``scenarios``: how many there are (default: every index in ``verdicts`` or in
    the rows, 0 to the largest)."""
    indices = {scenario_index(str(r["scenario"])) for r in rows} | set(verdicts)
    n = scenarios if scenarios is not None else (max(indices) + 1 if indices else 0)
    if any(not 0 <= i < n for i in indices):
        raise SelfmotionError(f"a scenario index lies outside 0..{n - 1}")
    infeasible = {i for i, v in verdicts.items() if v == "infeasible"}
    proofs = infeasible if proved is None else set(proved)
    if not proofs <= infeasible:
        raise SelfmotionError(
            "a proof is given for a scenario the oracle did not call infeasible: "
            + ", ".join(str(i) for i in sorted(proofs - infeasible))
        )
    won: dict[int, list[str]] = {}
    for r in rows:
        if bool(r["success"]):
            methods = won.setdefault(scenario_index(str(r["scenario"])), [])
            if str(r["controller"]) not in methods:
                methods.append(str(r["controller"]))
    pairs = sorted((i, m) for i, ms in won.items() for m in ms)
    return Ceiling(
        scenarios=n,
        oracle_feasible=frozenset(i for i, v in verdicts.items() if v == "feasible"),
        witnesses={i: tuple(ms) for i, ms in sorted(won.items())},
        proved_infeasible=frozenset(proofs),
        unproved_infeasible=frozenset(infeasible - proofs),
        contradictions=tuple(p for p in pairs if p[0] in proofs),
        refuted=tuple(p for p in pairs if p[0] in infeasible - proofs),
    )


@dataclass(frozen=True)
class SetCeiling:
    """:func:`ceiling` of one result set, with what its figures were judged on:
    the rows' success criterion(s) (``success_criteria``, from the folders'
    labels), the oracle's criterion and folder (None: the rows' own ``feasible``
    column, no proofs), and how many scenarios of the set the oracle folder covers."""

    label: str
    ceiling: Ceiling
    success_criteria: tuple[str, ...]
    oracle_criterion: str | None
    oracle_folder: str | None
    oracle_scenarios: int


def oracle_criterion(doc: Mapping[str, Any]) -> str:
    """The criterion of a feasibility.json: its ``oracle.criterion``, or
    ``kinematic-legacy`` for a run from before issue 21 (whose block has none)."""
    return str(doc.get("oracle", {}).get("criterion", "kinematic-legacy"))


def set_ceiling(
    label: str,
    rows: Sequence[Mapping[str, Any]],
    oracle_doc: Mapping[str, Any] | None = None,
    oracle_folder: str | None = None,
) -> SetCeiling:
    """The ceiling of a set's ``rows`` (every folder's, labelled: ``RunSet.all_rows``,
    so an earlier run's successes are witnesses too) against the oracle's
    feasibility.json ``oracle_doc`` (its verdicts and proofs; a scenario past the
    end of a partial oracle run is unknown), or, without one, the rows' own
    ``feasible`` column (no proofs). Where both name a verdict they must agree."""
    scenarios = {scenario_index(str(r["scenario"])) for r in rows}
    n = max(scenarios) + 1 if scenarios else 0
    own = {
        scenario_index(str(r["scenario"])): str(r.get("feasible") or "unknown") for r in rows
    }
    criteria = tuple(sorted({str(r.get("run_limits", "position")) for r in rows}))
    if oracle_doc is None:
        c = ceiling(rows, own, proved=(), scenarios=n)
        return SetCeiling(label, c, criteria, None, None, 0)
    verdicts = {int(r["index"]): str(r["status"]) for r in oracle_doc["rows"]}
    for i, v in own.items():
        if v != "unknown" and i in verdicts and verdicts[i] != v:
            raise SelfmotionError(
                f"set {label!r}: scenario {i} is {v} in the runs and {verdicts[i]} in "
                f"the oracle folder {oracle_folder}: not the same oracle"
            )
    proved = [int(r["index"]) for r in oracle_doc["rows"]
              if r["status"] == "infeasible" and bool(r.get("proved"))]  # fmt: skip
    c = ceiling(rows, verdicts, proved=proved, scenarios=max(n, len(verdicts)))
    return SetCeiling(
        label, c, criteria, oracle_criterion(oracle_doc), oracle_folder, len(verdicts)
    )
