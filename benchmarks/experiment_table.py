"""The result tables of docs/experiment.md, re-made from one script.

Every row is the same code path as ``selfmotion experiment --no-render``: the
experiment study, ``selfmotion.studies.experiment.experiment``, on the
``ExperimentSettings`` of that row (the paper's scenario, t in [0, 10] s, on
the MuJoCo arm; the Python simulation loop: the compiled loop has no MuJoCo
plant). This script only picks the rows, computes the tables' metrics from
the runs and prints the tables. No figures are written.

Usage::

    python benchmarks/experiment_table.py [--workers N] [--json FILE] [--no-ideal]

``--workers`` (default 2) runs the cases in that many processes. ``--json``
writes every run's metrics. The markdown goes to stdout.

What the rows are (CLI flags of ``selfmotion experiment``; all others at their
defaults: ``eq45``, 0.3 kg tool, 3 % Coulomb friction, 50 ms fault filter,
analogue velocity loop, dt = 2 ms, 4 physics steps per period):

* "paper beside ours": defaults, ``--projection sec51``, ``--projection sec51
  --payload 0``, both controllers.
* fault-filter sweep: ``--projection sec51 --payload 0 --fault-filter F`` for
  F = 0, 0.002, 0.005, 0.01, 0.02, 0.05 s, both controllers.
* sensitivity: one row per flag set listed in its first column; the payload
  and Coulomb sweeps run the proposed controller only.
* step sizes: ``--dt 1e-3`` and ``--substeps 8`` with and without the payload.
* joint-stop stiffness: ``--no-joint-limit-stop`` with MuJoCo's joint-limit
  time constant (``jnt_solref[:, 0]``, default 20 ms) set to 5, 2 and 1 ms.
  This is not a CLI flag: ``ExperimentSettings.joint_stop_timeconst``.
* start-up currents and the digital loop: figures quoted in the doc's text
  (first-step command, instantaneous currents, time above 3.91 A).
* ideal reference (skipped with ``--no-ideal``): ``selfmotion reproduce``'s
  rigid-body runs (dt = 1 ms), quoted in the doc for comparison.

Metrics: the stop (rule, time, joint or motor) as the safety system logged
it; min beta over the run and its index; the smallest joint-limit margin of
the measured q (rad) and its joint; |e| at the last sample (m); "past the
limit" = the largest overshoot of a limit (rad) and the time spent beyond it;
the peak instantaneous |I| after the start-up transient (t >= 0.1 s) and in
0.45 to 0.8 s (A, per control step the largest magnitude over its physics
steps, as the safety system records them).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from selfmotion.methods.options import ControllerOptions, Kind
from selfmotion.mujoco.plant import VelocityLoop
from selfmotion.robot.wam import FAULT_CURRENT_A, joint_to_motor_current
from selfmotion.studies.experiment import ExperimentSettings, experiment
from selfmotion.studies.reproduction import ReproductionSettings, reproduce
from selfmotion.subtasks.apf import Projection

KINDS: tuple[Kind, ...] = ("conventional", "proposed")
STARTUP_END = 0.1  # s: the start-up current transient is over by then (docs/experiment.md)
STOP_WINDOW = (0.45, 0.8)  # s: around the q1 limit, for the joint-stop stiffness rows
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


@dataclass(frozen=True)
class Case:
    """One flag set of ``selfmotion experiment`` (see the module docstring).

    ``payload`` kg, ``coulomb`` fraction, ``fault_filter`` s, ``dt`` s,
    ``stop_timeconst`` s (None: MuJoCo's default joint-limit solref).
    """

    key: str
    flags: str
    kinds: tuple[Kind, ...] = KINDS
    projection: Projection = "eq45"
    hold: str = "midpoint"
    payload: float = 0.3
    coulomb: float = 0.03
    fault_filter: float = 0.05
    velocity_loop: VelocityLoop = "analog"
    gain_cap: float | None = None
    dt: float = 2e-3
    substeps: int = 4
    current_fault: bool = True
    joint_limit_stop: bool = True
    stop_timeconst: float | None = None
    t_final: float = 10.0


def cases() -> list[Case]:
    """Every configuration the doc's tables and text quote."""
    base = Case("defaults", "defaults (`eq45`, 0.3 kg, 3 % Coulomb)")
    s51 = replace(base, projection="sec51")
    s51p0 = replace(s51, payload=0.0)
    cap = replace(base, velocity_loop="digital", gain_cap=1.0)
    proposed: tuple[Kind, ...] = ("proposed",)
    out = [
        base,
        replace(base, key="payload0", flags="`--payload 0`", payload=0.0),
        replace(s51, key="sec51", flags="`--projection sec51`"),
        replace(s51p0, key="sec51_p0", flags="`sec51 --payload 0`"),
    ]
    out += [
        replace(
            s51, key=f"sec51_m{m:g}", flags=f"`sec51 --payload {m:g}`", kinds=proposed, payload=m
        )
        for m in (0.05, 0.1, 0.2, 0.5)
    ]
    out += [
        replace(
            s51p0,
            key=f"sec51_p0_c{c:g}",
            kinds=proposed,
            coulomb=c,
            flags=f"`sec51 --payload 0 --coulomb-fraction {c:g}`",
        )
        for c in (0.0, 0.06, 0.10)
    ]
    out += [
        replace(s51p0, key="sec51_p0_zoh", flags="`sec51 --payload 0 --hold zoh`", hold="zoh"),
        replace(s51p0, key="sec51_p0_dt1", flags="`sec51 --payload 0 --dt 1e-3`", dt=1e-3),
        replace(base, key="ff0", flags="`--fault-filter 0`", fault_filter=0.0),
        replace(
            s51,
            key="sec51_digital",
            flags="`sec51 --velocity-loop digital`",
            velocity_loop="digital",
        ),
        replace(cap, key="cap", flags="`--velocity-loop digital --gain-cap 1`"),
        replace(cap, key="cap_sec51", flags="same, `--projection sec51`", projection="sec51"),
        replace(
            cap,
            key="cap_sec51_p0",
            flags="same, `--projection sec51 --payload 0`",
            projection="sec51",
            payload=0.0,
        ),
        replace(base, key="nolimit", flags="`--no-joint-limit-stop`", joint_limit_stop=False),
        replace(
            s51, key="sec51_nolimit", flags="`sec51 --no-joint-limit-stop`", joint_limit_stop=False
        ),
    ]
    out += [
        replace(
            s51p0,
            key=f"sec51_p0_ff{f:g}",
            fault_filter=f,
            flags=f"`sec51 --payload 0 --fault-filter {f:g}`",
        )
        for f in (0.0, 0.002, 0.005, 0.01, 0.02)
    ]
    out += [
        replace(base, key="dt1", flags="`--dt 1e-3`", dt=1e-3),
        replace(s51, key="sec51_dt1", flags="`sec51 --dt 1e-3`", dt=1e-3),
        replace(base, key="sub8", flags="`--substeps 8`", substeps=8),
        replace(s51p0, key="sec51_p0_sub8", flags="`sec51 --payload 0 --substeps 8`", substeps=8),
        replace(
            cap,
            key="cap_ff0",
            flags="`--velocity-loop digital --gain-cap 1 --fault-filter 0`",
            fault_filter=0.0,
        ),
        replace(
            s51,
            key="sec51_digital_free",
            flags="`sec51 --velocity-loop digital --no-current-fault --no-joint-limit-stop`",
            velocity_loop="digital",
            current_fault=False,
            joint_limit_stop=False,
        ),
    ]
    out += [
        replace(
            base,
            key=f"nolimit_stop{tc * 1e3:g}ms",
            kinds=("conventional",),
            flags=f"`--no-joint-limit-stop`, joint-stop time constant {tc * 1e3:g} ms",
            joint_limit_stop=False,
            stop_timeconst=tc,
        )
        for tc in (0.005, 0.002, 0.001)
    ]
    return out


def _peak(t: np.ndarray, current: np.ndarray, lo: float, hi: float) -> dict[str, Any] | None:
    """Largest |I| (A) with lo <= t < hi, its motor (1-based) and motor 1's peak."""
    rows = (t >= lo) & (t < hi)
    if not rows.any():
        return None
    window = np.abs(current[rows])
    motor = int(np.argmax(window.max(axis=0)))
    return {"value": float(window.max()), "motor": motor + 1, "motor1": float(window[:, 0].max())}


def settings(case: Case, kind: Kind) -> ExperimentSettings:
    """The experiment study's settings for one controller on one configuration."""
    return ExperimentSettings(
        options=ControllerOptions(projection=case.projection, reference_hold=case.hold),
        dt=case.dt,
        t_final=case.t_final,
        substeps=case.substeps,
        velocity_loop=case.velocity_loop,
        gain_cap=case.gain_cap,
        payload=case.payload,
        coulomb_fraction=case.coulomb,
        fault_filter=case.fault_filter,
        current_fault=case.current_fault,
        joint_limit_stop=case.joint_limit_stop,
        coast=0.0,
        joint_stop_timeconst=case.stop_timeconst,
        kinds=(kind,),
    )


def run_case(case: Case, kind: Kind) -> dict[str, Any]:
    """One controller on one configuration, through the experiment study; its metrics."""
    start = time.perf_counter()
    try:
        study = experiment(settings(case, kind))
    except Exception as exc:  # a run that raises is an outcome to report, not to hide
        return {
            "case": case.key,
            "kind": kind,
            "status": "error",
            "stop": None,
            "error": f"{type(exc).__name__}: {exc}",
            "wall_time": time.perf_counter() - start,
        }
    wall = time.perf_counter() - start
    run = study.runs[kind]
    log, stop = run.result.log, run.result.stop
    robot = study.scenario.robot
    margin = np.minimum(log.q - robot.lower, robot.upper - log.q)  # (rows, n), rad
    worst = int(np.nanargmin(np.nanmin(margin, axis=0)))
    past = np.nanmax(-margin, axis=0)
    past_joint = int(np.nanargmax(past))
    beta_min = np.nanmin(log.beta, axis=0)
    t_i, current = run.current_t, run.current
    over = np.abs(current) > FAULT_CURRENT_A
    rows_over = over.any(axis=1)  # control steps with an instantaneous |I| > 3.91 A
    startup_over = rows_over.size if rows_over.all() else int(np.argmin(rows_over))
    command = joint_to_motor_current(log.tau[0])
    return {
        "case": case.key,
        "kind": kind,
        "engine": log.meta.get("engine"),
        "status": run.result.status,
        "stop": None if stop is None else stop.to_dict(),
        "t_end": float(log.t[-1]),
        "min_beta": float(np.nanmin(beta_min)),
        "min_beta_index": int(np.nanargmin(beta_min)) + 1,
        "min_margin": float(np.nanmin(margin)),
        "min_margin_joint": worst + 1,
        "past_limit": float(max(past[past_joint], 0.0)),
        "past_limit_joint": past_joint + 1,
        "time_past_limit": float(np.count_nonzero(margin[:, past_joint] < 0.0) * case.dt),
        "final_error": float(np.linalg.norm(log.e[-1])),
        "peak_after_startup": _peak(t_i, current, STARTUP_END, np.inf),
        "peak_stop_window": _peak(t_i, current, *STOP_WINDOW),
        "peak_overall": _peak(t_i, current, -np.inf, np.inf),
        "startup_time_above_fault": float(startup_over * case.dt),
        "first_overcurrent": run.first_overcurrent(),
        "tau0": [float(v) for v in log.tau[0]],
        "command_current0": [float(v) for v in command],
        "velocity_gain_K": study.summary["velocity_gain_K"] if case.gain_cap is not None else None,
        "wall_time": wall,
    }


def _job(job: tuple[Case, Kind]) -> dict[str, Any]:
    return run_case(*job)


def ideal_runs() -> dict[str, dict[str, Any]]:
    """``selfmotion reproduce``'s dynamic runs (dt = 1 ms), for the doc's comparison."""
    out: dict[str, dict[str, Any]] = {}
    projections: tuple[Projection, ...] = ("eq45", "sec51")
    for projection in projections:
        study = reproduce(ReproductionSettings(options=ControllerOptions(projection=projection)))
        robot = study.scenario.robot
        for kind in KINDS:
            res = study.runs[kind]
            margin = np.minimum(res.log.q - robot.lower, robot.upper - res.log.q)
            out[f"{projection}/{kind}"] = {
                "status": res.status,
                "stop": None if res.stop is None else res.stop.to_dict(),
                "min_margin": float(np.nanmin(margin)),
                "engine": res.log.meta.get("engine"),
            }
    return out


# ------------------------------------------------------------------ markdown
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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    parser.add_argument("--json", metavar="FILE", help="write every run's metrics here")
    parser.add_argument("--no-ideal", action="store_true", help="skip the rigid-body runs")
    args = parser.parse_args(argv)
    if args.workers < 1:
        parser.error("--workers must be >= 1")
    all_cases = cases()
    jobs = [(c, k) for c in all_cases for k in c.kinds]
    start = time.perf_counter()
    runs: list[dict[str, Any]] = []

    def progress(r: dict[str, Any]) -> None:
        runs.append(r)
        print(
            f"[{len(runs)}/{len(jobs)}] {r['case']} {r['kind']}: {outcome(r)} "
            f"({r['wall_time']:.1f} s)",
            file=sys.stderr,
            flush=True,
        )

    if args.workers == 1:
        for j in jobs:
            progress(_job(j))
    else:
        with ProcessPoolExecutor(max_workers=args.workers) as pool:
            for future in as_completed([pool.submit(_job, j) for j in jobs]):
                progress(future.result())
    results = {(r["case"], r["kind"]): r for r in runs}
    ideal = {} if args.no_ideal else ideal_runs()
    wall = time.perf_counter() - start
    print(tables(results, all_cases))
    if ideal:
        print("\n## Ideal rigid-body simulation (`selfmotion reproduce`, dt = 1 ms)\n")
        for key, r in ideal.items():
            stop = r["stop"]
            text = (
                "completes"
                if stop is None
                else f"{stop['reason']} {stop['time']:.4f} s (q{stop['joint']})"
            )
            print(
                f"- {key}: {text}, min margin {r['min_margin'] * 1e3:.1f} mrad ({r['engine']} loop)"
            )
    engines = sorted({str(r.get("engine")) for r in runs if "engine" in r})
    print(
        f"\n{len(runs)} MuJoCo runs ({', '.join(engines)} loop), {args.workers} workers, "
        f"wall {wall:.1f} s; sum of run times {sum(r['wall_time'] for r in runs):.1f} s"
    )
    if args.json:
        payload = {
            "cases": [dict(vars(c), kinds=list(c.kinds)) for c in all_cases],
            "runs": runs,
            "ideal": ideal,
            "wall_time": wall,
            "workers": args.workers,
        }
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(payload, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
