"""docs/obstacles.md section 9's k_clear sweep, as Markdown (the data from
:mod:`selfmotion.studies.obstacle_gain`)."""

from __future__ import annotations

from selfmotion.studies.obstacle_gain import GainRow, GainSweep

__all__ = ["gain_header", "gain_row", "gain_table"]


def gain_header(sweep_robot: str, seed: int, feasible: int) -> str:
    """The line above the table and the table's head."""
    return (
        f"{sweep_robot} seed {seed}: {feasible} feasible obstacle scenarios\n"
        "| method | k_clear | success | contact stops | joint-limit stops | other stops |\n"
        "|---|---|---|---|---|---|"
    )


def gain_row(r: GainRow) -> str:
    """One (method, gain) row."""
    return (
        f"| {r.method} | {r.gain:g} | {r.successes}/{r.scenarios} | {r.contact_stops} "
        f"| {r.limit_stops} | {r.other_stops} |"
    )


def gain_table(sweep: GainSweep) -> str:
    """The whole sweep."""
    head = gain_header(sweep.robot, sweep.seed, len(sweep.feasible))
    return "\n".join([head, *(gain_row(r) for r in sweep.rows)])
