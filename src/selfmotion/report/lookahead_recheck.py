"""The ``lookahead_recheck.md`` tables of docs/results/, as Markdown (the data from
:mod:`selfmotion.studies.lookahead_recheck`)."""

from __future__ import annotations

from selfmotion.studies.lookahead_recheck import Outcome, Recheck, RecheckRow

__all__ = ["recheck_row", "recheck_table"]


def _outcome(o: Outcome | None) -> str:
    if o is None:
        return "?"
    return f"{o.success} / {o.final_error:.4f} / {o.stop or '-'}"


def recheck_row(r: RecheckRow) -> str:
    """One touched scenario: old and new outcome side by side."""
    return f"| {r.scenario} | {_outcome(r.old)} | {_outcome(r.new)} |"


def recheck_table(result: Recheck, seconds: float | None = None) -> str:
    """The recheck's first line (with the time taken, if given) and its table."""
    took = "" if seconds is None else f" ({seconds:.0f} s)"
    return "\n".join(
        [
            f"{result.robot} seed {result.seed}: the centred stage ran on {len(result.rows)} of "
            f"{result.scenarios} scenarios{took}",
            "| scenario | old: success / final error (m) / stop "
            "| new: success / final error (m) / stop |",
            "|---|---|---|",
            *(recheck_row(r) for r in result.rows),
        ]
    )
