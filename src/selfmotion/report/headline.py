"""docs/benchmark.md's opening table and the ceiling with its witnesses, as Markdown.

:func:`witness_block` renders each set's
:class:`~selfmotion.studies.ceiling.SetCeiling` (the ``witness`` block), and
:func:`headline_block` the opening table of
:func:`selfmotion.studies.headline.headline` (the ``headline`` block), one table
per arm; :func:`selfmotion.report.results_tables.blocks` gives both with the others.
"""

from __future__ import annotations

from collections.abc import Sequence

from selfmotion.bench.stats import wilson
from selfmotion.studies.ceiling import SetCeiling
from selfmotion.studies.headline import HeadlineCell, HeadlineColumn, HeadlineData

__all__ = ["DEFAULT_SCOPE", "POSE_SCOPE", "headline_block", "witness_block"]


def _pct(k: int, n: int) -> str:
    return "-" if n == 0 else f"{100.0 * k / n:.1f}% ({k}/{n})"


def _ci(k: int, n: int) -> str:
    if n == 0:
        return "-"
    lo, hi = wilson(k, n)
    return f"{100 * lo:.1f}-{100 * hi:.1f}%"


def _pairs(pairs: tuple[tuple[int, str], ...]) -> str:
    return "; ".join(f"{i} {m}" for i, m in pairs) if pairs else "none"


def witness_block(ceilings: dict[str, SetCeiling]) -> str:
    """Per set, the ceiling as the union of the oracle's feasible verdicts and every
    method's successes (how many from each), the proved-infeasible and unknown
    scenarios, and the successes on infeasible verdicts (none may be on a proved one)."""
    lines = [
        "| set | success criterion | oracle criterion (scenarios it covers) | scenarios | "
        "feasible (oracle or a method) | oracle only | methods only | both | "
        "infeasible (proved) | unknown | ceiling (95 % CI) | successes on proved infeasible | "
        "successes on unproved infeasible |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for label, sc in ceilings.items():
        c = sc.ceiling
        n, k = c.scenarios, len(c.feasible)
        oracle = "- (none)" if sc.oracle_criterion is None else (
            f"{sc.oracle_criterion} ({sc.oracle_scenarios})"
        )
        lines.append(
            f"| {label} | {', '.join(sc.success_criteria)} | {oracle} | {n} | {k} "
            f"| {c.from_oracle_only} | {c.from_methods_only} | {c.from_both} "
            f"| {len(c.infeasible)} | {len(c.unknown)} | {_pct(k, n)} ({_ci(k, n)}) "
            f"| {_pairs(c.contradictions)} | {_pairs(c.refuted)} |"
        )
    return "\n".join(lines)


def _rate_cell(k: int, n: int) -> str:
    return "-" if n == 0 else f"{_pct(k, n)} [{_ci(k, n)}]"


def _headline_cell(cell: HeadlineCell | None, present: bool, feasible: bool) -> str:
    if not present:
        return "not run yet"
    if cell is None:
        return "not run"
    return _rate_cell(cell.wins, cell.feasible if feasible else cell.runs)


def _headline_table(h: HeadlineData, columns: Sequence[HeadlineColumn]) -> list[str]:
    """One arm's table: the ceiling row, then a row per method."""
    head, rule = ["| method |"], ["|---|"]
    for c in columns:
        head.append(f" {c.split}: success | {c.split}: on feasible |")
        rule.append("---|---|")
    lines = ["".join(head), "".join(rule)]
    row = ["| **ceiling**: feasible / infeasible (proved) / unknown |"]
    for c in columns:
        ceil = h.ceilings.get(c.set_label)
        if not h.present[c.set_label] or ceil is None:
            row.append(" not run yet | not run yet |")
            continue
        n, k = ceil["scenarios"], ceil["feasible"]
        row.append(
            f" {k} / {ceil['infeasible_proved']} / {ceil['unknown']} of {n} "
            f"| {_rate_cell(k, n)} |"
        )
    lines.append("".join(row))
    for m in h.methods:
        row = [f"| {m} |"]
        for c in columns:
            present, cell = h.present[c.set_label], h.cells[m][c.set_label]
            row.append(
                f" {_headline_cell(cell, present, False)} "
                f"| {_headline_cell(cell, present, True)} |"
            )
        lines.append("".join(row))
    return lines


def _headline_notes(h: HeadlineData, c: HeadlineColumn) -> list[str]:
    """Where a column's ceiling came from, and the commands that make or complete it."""
    lines: list[str] = []
    ceil = h.ceilings.get(c.set_label)
    if h.present[c.set_label] and ceil is not None:
        oracle = (
            "no oracle run" if ceil["oracle_criterion"] is None
            else f"the oracle ({ceil['oracle_criterion']}) covers {ceil['oracle_scenarios']} "
            f"of {ceil['scenarios']} scenarios"
        )
        lines += ["", (
            f"{c.arm}, {c.split}: the ceiling's {ceil['feasible']} feasible scenarios came "
            f"{ceil['from_oracle_only']} from the oracle only, {ceil['from_methods_only']} "
            f"from the methods only and {ceil['from_both']} from both; {oracle}."
        )]  # fmt: skip
    missing = [m for m in h.methods if h.cells[m][c.set_label] is None]
    if not h.present[c.set_label] or missing:
        what = "To make" if not h.present[c.set_label] else "To complete"
        lines += ["", f"{what} {c.arm}, {c.split} (set `{c.set_label}`):", "", "```bash",
                  *c.commands,
                  "selfmotion tables results --committed --docs docs/benchmark.md "
                  "docs/feasibility.md", "```"]  # fmt: skip
    return lines


DEFAULT_SCOPE = "200 scenarios, dynamic, 4 s, `--limits all`"
"""What every table of the opening block ran on (the heading after the arm's name)."""

POSE_SCOPE = (
    "the pose families (pose_hold, pose_path), 200 scenarios, dynamic, 4 s, "
    "`--limits all` (success also asks the final orientation error under 1 deg)"
)
"""The pose tables' heading (docs/tasks.md: success on a pose task)."""


def headline_block(h: HeadlineData, scope: str = DEFAULT_SCOPE) -> str:
    """docs/benchmark.md's opening table (selfmotion.studies.headline), one per arm: the
    ceiling, then every method's success on all scenarios and on the feasible ones
    per column, with Wilson 95 % intervals; then how each column was made or is to be.
    ``scope`` says what the runs were (the heading after the arm's name)."""
    arms = list(dict.fromkeys(c.arm for c in h.columns))
    lines: list[str] = []
    for arm in arms:
        cols = [c for c in h.columns if c.arm == arm]
        lines += [f"**{arm}**, {scope}:", ""]
        lines += _headline_table(h, cols)
        lines.append("")
    lines.append(
        "Success: `--limits all` (\"Success counts the arm's limits\"); on feasible: "
        "successes / the ceiling's feasible scenarios (the oracle's feasible verdicts and "
        "every method's successes, \"The ceiling and its witnesses\"); [95 % Wilson "
        "interval]. \"not run\": the method has no rows in that set; \"not run yet\": the "
        "set is not committed."
    )
    for c in h.columns:
        lines += _headline_notes(h, c)
    return "\n".join(lines)
