"""The opening table of docs/benchmark.md: every method under the arm's limits.

Issue 21 asks that docs/benchmark.md open with one table: every method, success
under the new criterion (``--limits all``), WAM and Panda, 200 scenarios,
dynamic, with Wilson intervals and the ceiling, on the **test** seeds, next to
the development seeds (docs/benchmark.md, "Development and test seeds"). A
column group of the table is one :class:`HeadlineColumn` (an arm, a split, the
result set it reads and the commands that make that set); :func:`headline`
fills each from the :class:`~selfmotion.studies.results_tables.ResultsTables`
of the committed folders: per method its success on all scenarios and on the
feasible ones (the ceiling of :mod:`selfmotion.studies.ceiling`: the oracle's
feasible verdicts and every method's successes), and the ceiling itself
(feasible / infeasible (proved) / unknown). A set that is not there (the test
seeds before their one run) gives an empty column that says how to fill it; a
method without rows in a set is "not run".

Every figure is computed from the rows; nothing is typed in.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from selfmotion.methods.names import BUILTIN_METHODS
from selfmotion.studies.results_tables import ResultsTables

__all__ = ["HeadlineCell", "HeadlineColumn", "HeadlineData", "headline"]


@dataclass(frozen=True)
class HeadlineColumn:
    """One column group: ``arm`` and ``split`` (its heading), the result set's label
    in :class:`ResultsTables` (``set_label``) and the commands that make it."""

    arm: str
    split: str
    set_label: str
    commands: tuple[str, ...] = ()


@dataclass(frozen=True)
class HeadlineCell:
    """One method in one column: ``wins`` of ``runs`` (all scenarios), ``wins`` of
    ``feasible`` (the set's ceiling; every success is in it); None: not run."""

    runs: int
    wins: int
    feasible: int


@dataclass(frozen=True)
class HeadlineData:
    """The table: ``columns``; ``present`` per column (its set is there);
    ``ceilings`` per column label (:meth:`Ceiling.as_dict` of the set with the
    oracle's ``oracle_scenarios`` and ``oracle_criterion``, or None);
    ``cells[method][column]`` (None: not run); ``methods`` in row order."""

    columns: tuple[HeadlineColumn, ...]
    present: dict[str, bool]
    ceilings: dict[str, dict[str, Any] | None]
    cells: dict[str, dict[str, HeadlineCell | None]] = field(default_factory=dict)
    methods: tuple[str, ...] = ()


def headline(
    data: ResultsTables,
    columns: Sequence[HeadlineColumn],
    methods: Sequence[str] = BUILTIN_METHODS,
) -> HeadlineData:
    """The opening table's figures (module docstring): every method of ``methods``
    (and any other method found in the sets, after them) in every column."""
    present = {c.set_label: c.set_label in data.figures for c in columns}
    ceilings: dict[str, dict[str, Any] | None] = {}
    seen: list[str] = list(methods)
    for c in columns:
        sc = data.ceilings.get(c.set_label)
        ceilings[c.set_label] = None if sc is None else {
            **sc.ceiling.as_dict(),
            "oracle_scenarios": sc.oracle_scenarios,
            "oracle_criterion": sc.oracle_criterion,
        }
        for m in data.figures.get(c.set_label, {}).get("controllers", {}):
            if m not in seen:
                seen.append(m)
    cells: dict[str, dict[str, HeadlineCell | None]] = {}
    for m in seen:
        cells[m] = {}
        for c in columns:
            fig = data.figures.get(c.set_label, {}).get("controllers", {}).get(m)
            ceil = ceilings[c.set_label]
            cells[m][c.set_label] = None if fig is None or ceil is None else HeadlineCell(
                runs=int(fig["runs"]), wins=int(fig["wins"]), feasible=int(ceil["feasible"])
            )
    return HeadlineData(tuple(columns), present, ceilings, cells, tuple(seen))
