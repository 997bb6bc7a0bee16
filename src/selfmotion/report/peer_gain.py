"""The peers' frame-task gain sweep, as Markdown (the data from
:mod:`selfmotion.studies.peer_gain`; docs/benchmark.md, "Is the peers' 0 % their gain?")."""

from __future__ import annotations

from selfmotion.studies.peer_gain import PeerGainRow, PeerGainSweep

__all__ = ["peer_gain_row", "peer_gain_table"]


def peer_gain_row(r: PeerGainRow, dt: float) -> str:
    """One gain: its rate gain / dt (1/s), the counts and the median velocity ratio."""
    f = r.faults
    other = sum(v for k, v in f.items() if k not in ("velocity_limit", "torque_limit"))
    return (
        f"| {r.peer} | {r.gain:g} | {r.gain / dt:g} | {r.successes}/{r.scenarios} "
        f"| {r.position_successes}/{r.scenarios} | {f.get('velocity_limit', 0)} "
        f"| {f.get('torque_limit', 0)} | {other} | {r.velocity_ratio_median:.2f} |"
    )


def peer_gain_table(sweep: PeerGainSweep) -> str:
    """The line that says what ran, then a row per gain."""
    n = sweep.rows[0].scenarios if sweep.rows else 0
    return "\n".join([
        f"{sweep.peer} on {sweep.robot}, {sweep.task} task, seed {sweep.seed}, scenarios "
        f"0-{n - 1}, dynamic, {sweep.t_final:g} s, success `--limits {sweep.limits}`:",
        "",
        "| peer | frame-task gain | rate gain/dt (1/s) | success | position criterion met "
        "| failed on velocity | failed on torque | failed otherwise "
        "| median of max abs(qd)/qd_max |",
        "|---|---|---|---|---|---|---|---|---|",
        *(peer_gain_row(r, sweep.dt) for r in sweep.rows),
    ])  # fmt: skip
