"""docs/experiment.md's result tables, as Markdown (the runs from
:mod:`selfmotion.studies.experiment_table`).

:func:`tables` renders the tables, :func:`ideal_lines` the rigid-body
comparison, :func:`footer` the run count and times; :func:`experiment_markdown`
all three, as ``selfmotion tables experiment`` prints them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from selfmotion.studies.experiment_cases import KINDS, Case
from selfmotion.studies.experiment_table import STOP_WINDOW, ExperimentTable

__all__ = [
    "PAPER",
    "SENSITIVITY",
    "cell",
    "completed_detail",
    "experiment_markdown",
    "footer",
    "ideal_lines",
    "outcome",
    "tables",
]

# Section 5.2 of the paper (Figs. 6 to 8, in words), for the first table's
# paper column.
PAPER = {
    "conventional": "q1 tries to cross -2.6 rad; the safety system stops it at **0.512 s** "
    "(3.91 A fault); the arm then moves under gravity and comes to rest",
    "proposed": "completes; all joints inside their limits, all beta_i > 0, e -> 0",
}
# The rows of the doc's sensitivity table, in its order (the payload and Coulomb
# sweeps follow "sec51_p0").
SENSITIVITY = (
    "defaults",
    "payload0",
    "sec51",
    "sec51_p0",
    "sec51_p0_zoh",
    "sec51_p0_dt1",
    "ff0",
    "sec51_digital",
    "cap",
    "cap_sec51",
    "cap_sec51_p0",
    "nolimit",
    "sec51_nolimit",
)


def outcome(r: dict[str, Any]) -> str:
    """The stop as text: "joint limit 0.528 s", "current fault, motor 3, 0.5 ms",
    "completes", "blow-up (NaN) at 4.0 ms"."""
    if r["status"] == "error":
        return f"raises {r['error']}"
    stop = r["stop"]
    if stop is None:
        return "completes"
    t = stop["time"]
    when = f"{t * 1e3:.1f} ms" if t < 0.1 else f"{t:.3f} s"
    if stop["reason"] == "joint_limit":
        return f"joint limit {when}"
    if stop["reason"] == "motor_current_fault":
        return f"current fault, motor {stop['motor']}, {when}"
    if stop["reason"] == "non_finite":
        return f"blow-up (NaN) at {when}"
    return f"{stop['reason']} {when}"


def completed_detail(r: dict[str, Any]) -> str:
    return (
        f"min beta {r['min_beta']:.4f} (beta_{r['min_beta_index']}), q{r['min_margin_joint']} "
        f"margin {r['min_margin'] * 1e3:.1f} mrad, e_end {r['final_error'] * 1e3:.1f} mm"
    )


def cell(r: dict[str, Any] | None, detail: bool = True) -> str:
    if r is None:
        return "-"
    text = outcome(r)
    if r["status"] == "completed" and detail:
        text = f"**completes**, {completed_detail(r)}"
        if r["past_limit"] > 0.0:
            text += (
                f", q{r['past_limit_joint']} {r['past_limit'] * 1e3:.1f} mrad past its limit "
                f"for {r['time_past_limit'] * 1e3:.0f} ms"
            )
    elif r["stop"] is not None and r["stop"]["reason"] == "joint_limit":
        text += f" (q{r['stop']['joint']})"
    return text


def tables(results: dict[tuple[str, str], dict[str, Any]], all_cases: list[Case]) -> str:
    get = results.get
    lines: list[str] = []

    def row(label: str, key: str) -> None:
        lines.append(
            f"| {label} | {cell(get((key, 'conventional')))} | {cell(get((key, 'proposed')))} |"
        )

    lines += ["## The paper beside ours", ""]
    lines += [
        "| | paper, real WAM | ours, defaults (`eq45`, 0.3 kg tool) | ours, `--projection sec51` "
        "| ours, `--projection sec51 --payload 0` |",
        "|---|---|---|---|---|",
    ]
    for kind in KINDS:
        cells = [PAPER[kind]]
        for key in ("defaults", "sec51", "sec51_p0"):
            r = results[(key, kind)]
            text = cell(r)
            peak = r["peak_after_startup"]
            if peak is not None:
                text += (
                    f", peak \\|I\\| after start-up {peak['value']:.1f} A (motor {peak['motor']})"
                )
            cells.append(text)
        lines.append(f"| {kind} | " + " | ".join(cells) + " |")

    lines += ["", "## Fault-filter sweep (`--projection sec51 --payload 0`)", ""]
    lines += [
        "| `--fault-filter` (s) | conventional (`sec51`, no payload) "
        "| proposed (`sec51`, no payload) |",
        "|---|---|---|",
    ]
    notes = {0.0: " (literal)", 0.05: " (default)"}
    for f in (0.0, 0.002, 0.005, 0.01, 0.02, 0.05):
        key = "sec51_p0" if f == 0.05 else f"sec51_p0_ff{f:g}"
        row(f"{f:g}{notes.get(f, '')}", key)

    lines += ["", "## Sensitivity", "", "| variant | conventional | proposed |", "|---|---|---|"]
    payload_keys = [c.key for c in all_cases if c.key.startswith("sec51_m")]
    coulomb_keys = [c.key for c in all_cases if c.key.startswith("sec51_p0_c")]
    by_key = {c.key: c for c in all_cases}
    sweeps = (
        (
            "`sec51`, payload "
            + " / ".join(f"{by_key[k].payload:g}" for k in payload_keys)
            + " kg",
            payload_keys,
        ),
        (
            "`sec51 --payload 0`, Coulomb "
            + " / ".join(f"{by_key[k].coulomb * 100:g} %" for k in coulomb_keys),
            coulomb_keys,
        ),
    )
    for key in SENSITIVITY:
        row(by_key[key].flags, key)
        if key == "sec51_p0":
            for label, keys in sweeps:
                sweep = " / ".join(cell(results[(k, "proposed")]) for k in keys)
                lines.append(f"| {label} | - | {sweep} |")

    lines += [
        "",
        "## Step sizes, literal fault rule with the gain cap, digital loop unguarded",
        "",
        "| variant | conventional | proposed |",
        "|---|---|---|",
    ]
    for key in (
        "dt1",
        "sec51_dt1",
        "sec51_p0_dt1",
        "sub8",
        "sec51_p0_sub8",
        "cap_ff0",
        "sec51_digital_free",
    ):
        row(next(c.flags for c in all_cases if c.key == key), key)

    lines += [
        "",
        f"## Joint-stop stiffness (conventional, `--no-joint-limit-stop`; |I| in "
        f"{STOP_WINDOW[0]:g} to {STOP_WINDOW[1]:g} s)",
        "",
        "| joint-stop time constant | max \\|I\\| (motor) | motor 1 | q1 past the limit |",
        "|---|---|---|---|",
    ]
    for tc, key in (
        (20.0, "nolimit"),
        (5.0, "nolimit_stop5ms"),
        (2.0, "nolimit_stop2ms"),
        (1.0, "nolimit_stop1ms"),
    ):
        r = results[(key, "conventional")]
        p = r["peak_stop_window"]
        lines.append(
            f"| {tc:g} ms | {p['value']:.2f} A ({p['motor']}) | {p['motor1']:.2f} A | "
            f"{r['past_limit'] * 1e3:.1f} mrad for {r['time_past_limit'] * 1e3:.0f} ms |"
        )

    lines += [
        "",
        "## Start-up currents (instantaneous, both controllers)",
        "",
        "| variant | controller | tau(0) joints 2, 3 (N m) | command's max \\|I\\|(0) | "
        "max \\|I\\| first step | time above 3.91 A | peak \\|I\\| overall |",
        "|---|---|---|---|---|---|---|",
    ]
    for key in ("defaults", "sec51_p0", "cap", "sec51_digital", "sec51_digital_free"):
        for kind in KINDS:
            r = results[(key, kind)]
            if r["status"] == "error":
                continue
            cmd = np.abs(np.asarray(r["command_current0"]))
            first = r["first_overcurrent"]
            first_txt = (
                "-"
                if first is None
                else (
                    f"{abs(first['value']):.1f} A (motor {first['motor']}) "
                    f"at {first['time'] * 1e3:.1f} ms"
                )
            )
            p = r["peak_overall"]
            lines.append(
                f"| {by_key[key].flags} | {kind} | {r['tau0'][1]:.1f}, {r['tau0'][2]:.1f} | "
                f"{cmd.max():.1f} A (motor {int(np.argmax(cmd)) + 1}) | {first_txt} | "
                f"{r['startup_time_above_fault'] * 1e3:.0f} ms | "
                f"{p['value']:.3g} A (motor {p['motor']}) |"
            )
    k_cap = results[("cap", "conventional")]["velocity_gain_K"]
    lines += ["", "Capped K (`--gain-cap 1`): (" + ", ".join(f"{v:.3g}" for v in k_cap) + ")"]
    return "\n".join(lines)


def ideal_lines(ideal: dict[str, dict[str, Any]]) -> str:
    """The rigid-body runs of ``selfmotion reproduce`` (dt = 1 ms), one line each."""
    lines = ["## Ideal rigid-body simulation (`selfmotion reproduce`, dt = 1 ms)", ""]
    for key, r in ideal.items():
        stop = r["stop"]
        text = (
            "completes"
            if stop is None
            else f"{stop['reason']} {stop['time']:.4f} s (q{stop['joint']})"
        )
        lines.append(
            f"- {key}: {text}, min margin {r['min_margin'] * 1e3:.1f} mrad ({r['engine']} loop)"
        )
    return "\n".join(lines)


def footer(table: ExperimentTable) -> str:
    """How many MuJoCo runs, on which loop, the wall time and the sum of run times."""
    runs = table.runs()
    engines = sorted({str(r.get("engine")) for r in runs if "engine" in r})
    return (
        f"{len(runs)} MuJoCo runs ({', '.join(engines)} loop), {table.workers} workers, "
        f"wall {table.wall_time:.1f} s; sum of run times {sum(r['wall_time'] for r in runs):.1f} s"
    )


def experiment_markdown(table: ExperimentTable) -> str:
    """The tables, the ideal runs (if any) and the footer, as the command prints them."""
    parts = [tables(table.results, table.cases)]
    if table.ideal:
        parts.append(ideal_lines(table.ideal))
    parts.append(footer(table))
    return "\n\n".join(parts)
