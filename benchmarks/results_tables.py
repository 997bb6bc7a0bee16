"""The issue-10 result tables of docs/feasibility.md and docs/benchmark.md, generated.

    python benchmarks/results_tables.py --set LABEL DIR [DIR ...] [--set ...]
        [--times FILE] [--events LABEL FILE] [--write DOC.md ...] [--print]

Each ``--set`` is one benchmark configuration (robot, seed, horizon) made of one
or more ``selfmotion benchmark`` output folders (say the baselines in one and
``lookahead`` in another); their ``runs.csv`` rows are merged (a controller in
two folders: the later folder's rows win) and every figure is recomputed from
the rows with :mod:`selfmotion.bench.summary` (the success rates and Wilson
intervals, the oracle's verdicts in the ``feasible`` column, the peak-torque
and task-cost columns), so a table never mixes hand-copied numbers. The
folders' ``summary.json`` give the settings and wall times. ``--times`` is
the ``walltimes.txt`` the run scripts append to (``name seconds s wall ...``);
``--events`` the lookahead event log summary of one set (its solve times).

With ``--write`` the text between ``<!-- results:KEY begin -->`` and
``<!-- results:KEY end -->`` in each given Markdown file is replaced, KEY one
of ``ceiling``, ``methods``, ``runtimes``, ``lookahead``, ``oracle`` (``--oracle
LABEL DIR``: a ``selfmotion feasibility`` folder); ``--print`` prints
every block.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_lookahead import event_summary
from selfmotion.bench.feasibility_summary import feasibility_summary
from selfmotion.bench.run_table import read_table
from selfmotion.bench.stats import wilson
from selfmotion.bench.summary import aggregate


def _pct(k: int, n: int) -> str:
    return "-" if n == 0 else f"{100.0 * k / n:.1f}% ({k}/{n})"


def _ci(k: int, n: int) -> str:
    if n == 0:
        return "-"
    lo, hi = wilson(k, n)
    return f"{100 * lo:.1f}-{100 * hi:.1f}%"


def _g(v: Any, digits: int = 3) -> str:
    if v is None or not isinstance(v, int | float) or not math.isfinite(v):
        return "-"
    return f"{v:.{digits}g}"


def _plain_csv(d: Path) -> Path:
    """runs.csv of folder d, decompressed to a temporary file when only runs.csv.gz is
    there (the copies kept in docs/results are compressed)."""
    if (d / "runs.csv").exists():
        return d / "runs.csv"
    import gzip
    import tempfile

    out = Path(tempfile.mkdtemp()) / "runs.csv"
    out.write_bytes(gzip.decompress((d / "runs.csv.gz").read_bytes()))
    return out


def load_set(dirs: list[str]) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """(merged rows, the folders' summary.json meta) of one set."""
    by_controller: dict[str, list[dict[str, Any]]] = {}
    metas = []
    for d in dirs:
        rows = read_table(_plain_csv(Path(d)))
        mine: dict[str, list[dict[str, Any]]] = {}
        for r in rows:
            mine.setdefault(str(r["controller"]), []).append(r)
        by_controller.update(mine)
        summary = json.loads((Path(d) / "summary.json").read_text())
        metas.append({**summary["meta"], "dir": d})
    rows = [r for rs in by_controller.values() for r in rs]
    return rows, metas


def set_figures(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Per controller: aggregate + feasibility + the failing feasible scenarios."""
    controllers = list(dict.fromkeys(str(r["controller"]) for r in rows))
    scen = sorted({str(r["scenario"]) for r in rows})
    verdict = {str(r["scenario"]): str(r.get("feasible", "")) for r in rows}
    index = {s: int(s.split("-")[1]) for s in scen}
    verdicts = {index[s]: (verdict[s] or "unknown") for s in scen}
    feas = feasibility_summary(rows, controllers, len(scen), verdicts)
    out: dict[str, Any] = {"feasibility": feas, "controllers": {}}
    for c in controllers:
        mine = [r for r in rows if r["controller"] == c]
        a = aggregate(mine)
        fails = sorted(
            index[str(r["scenario"])]
            for r in mine
            if r.get("feasible") == "feasible" and not r["success"]
        )
        stops_feasible = sum(
            bool(r["limit_violation"]) for r in mine if r.get("feasible") == "feasible"
        )
        out["controllers"][c] = {
            **a,
            **feas["controllers"][c],
            "feasible_failures": fails,
            "limit_stops_feasible": stops_feasible,
            "wins": sum(bool(r["success"]) for r in mine),
        }
    return out


def ceiling_block(sets: dict[str, dict[str, Any]]) -> str:
    lines = [
        "| set | scenarios | feasible | infeasible | unknown | ceiling (95 % CI) | "
        "infeasible scenarios |",
        "|---|---|---|---|---|---|---|",
    ]
    for label, fig in sets.items():
        f = fig["feasibility"]
        n = f["scenarios"]
        lines.append(
            f"| {label} | {n} | {f['feasible']} | {f['infeasible']} | {f['unknown']} "
            f"| {_pct(f['feasible'], n)} ({_ci(f['feasible'], n)}) "
            f"| {', '.join(str(i) for i in f['infeasible_scenarios']) or '-'} |"
        )
    return "\n".join(lines)


def oracle_block(oracles: dict[str, str]) -> str:
    """The oracle's own runs (``selfmotion feasibility`` folders with feasibility.json)."""
    lines = [
        "| oracle run | robot | seed | horizon (s) | scenarios | feasible | infeasible "
        "(proved) | unknown | ceiling (95 % CI) | infeasible / unknown scenarios | "
        "solved / from cache | wall time |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for label, d in oracles.items():
        f = _read_json(Path(d) / "feasibility.json")
        c, n = f["counts"], f["scenarios"]
        proved = sum(bool(r.get("proved")) for r in f["rows"] if r["status"] == "infeasible")
        bad = [str(i) for i in f["infeasible"]] + [f"{i}?" for i in f["unknown"]]
        lines.append(
            f"| {label} | {f['robot']} | {f['seed']} | {f['t_final']} | {n} | {c['feasible']} "
            f"| {c['infeasible']} ({proved}) | {c['unknown']} "
            f"| {_pct(c['feasible'], n)} ({_ci(c['feasible'], n)}) "
            f"| {', '.join(bad) or '-'} | {n - f['cached']} / {f['cached']} "
            f"| {f['wall_time_s']:.0f} s |"
        )
    lines.append("")
    lines.append("(`?`: unknown, neither a trajectory nor a certificate was found.)")
    return "\n".join(lines)


def methods_block(sets: dict[str, dict[str, Any]]) -> str:
    out: list[str] = []
    for label, fig in sets.items():
        f = fig["feasibility"]
        out += [
            f"**{label}** ({f['feasible']} feasible, {f['infeasible']} infeasible, "
            f"{f['unknown']} unknown):",
            "",
            "| controller | success (all) | 95 % CI | success on feasible | 95 % CI | "
            "limit stops (all / on feasible) | infeasible: clean end | "
            "peak tau N m (med / p95 / max) | peak tau / limit (med / max) | "
            "RMS err m (med) | int abs(e) dt m s (med) | final err m (med) | "
            "failed feasible scenarios |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for c, a in fig["controllers"].items():
            n, k = a["runs"], a["wins"]
            kf, nf = a["successes_feasible"], a["feasible_runs"]
            fails = a["feasible_failures"]
            fail_cell = (
                "-"
                if not fails
                else (
                    ", ".join(str(i) for i in fails)
                    if len(fails) <= 12
                    else f"{len(fails)} scenarios"
                )
            )
            out.append(
                f"| {c} | {_pct(k, n)} | {_ci(k, n)} | {_pct(kf, nf)} | {_ci(kf, nf)} "
                f"| {a['limit_violations']} / {a['limit_stops_feasible']} "
                f"| {a['infeasible_clean']}/{a['infeasible_runs']} "
                f"| {_g(a['median_peak_torque'])} / {_g(a['p95_peak_torque'])} / "
                f"{_g(a['max_peak_torque'])} "
                f"| {_g(a['median_peak_torque_ratio'])} / {_g(a['max_peak_torque_ratio'])} "
                f"| {_g(a['median_rms_error'])} | {_g(a['median_task_error_integral'])} "
                f"| {_g(a['median_final_error'])} "
                f"| {fail_cell} |"
            )
        out.append("")
    return "\n".join(out).rstrip()


def runtimes_block(
    sets_meta: dict[str, list[dict[str, Any]]],
    times: dict[str, str],
    oracles: dict[str, str] | None = None,
) -> str:
    """The wall times; ``oracles`` (label -> ``selfmotion feasibility`` folder) give
    the oracle rows their horizon and worker count."""
    oracle_meta: dict[str, dict[str, Any]] = {}
    for d in (oracles or {}).values():
        f = _read_json(Path(d) / "feasibility.json")
        oracle_meta[Path(d).name] = f
    lines = [
        "| run | folder | controllers | runs | horizon (s) | workers | loop | "
        "wall time (command's timer) | wall time (script) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for label, metas in sets_meta.items():
        for m in metas:
            name = Path(m["dir"]).name
            cs = m.get("controllers", [])
            lines.append(
                f"| {label} | {name} | {len(cs) if len(cs) > 2 else ', '.join(cs)} "
                f"| {m.get('runs')} | {m.get('t_final')} | {m.get('workers')} "
                f"| {m.get('loop')} | {m.get('wall_time_s', float('nan')):.0f} s "
                f"| {times.get(name, '-')} |"
            )
    extra = [k for k in times if k.startswith("feas_")]
    for k in extra:
        f = oracle_meta.get(k, {})
        lines.append(
            f"| oracle | {k} | - | {f.get('scenarios', 200)} | {f.get('t_final', '-')} "
            f"| {f.get('workers', '-')} | - | {f.get('wall_time_s', float('nan')):.0f} s "
            f"| {times[k]} |"
        )
    return "\n".join(lines)


def lookahead_block(events: dict[str, dict[str, Any]]) -> str:
    lines = [
        "| set | budget clock | runs | global plan s (med / p95 / max) | global plan wall s "
        "(med / max) | initial window ms (med / p95 / max) | replans | replan ms "
        "(med / p95 / max) | replan wall ms (med / p95 / max) | fallbacks (late / failed) | "
        "runs with a fallback |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for label, e in events.items():
        g, i, r = e["global"], e["initial"], e["replans"]
        gw, rw = e["global_wall"], e["replans_wall"]
        late = e["fallback_reasons"].get("over_budget", 0)
        lines.append(
            f"| {label} | {e['clock']} | {e['runs']} "
            f"| {g['median_ms'] / 1e3:.2f} / {g['p95_ms'] / 1e3:.2f} / {g['max_ms'] / 1e3:.2f} "
            f"| {gw['median_ms'] / 1e3:.2f} / {gw['max_ms'] / 1e3:.2f} "
            f"| {i['median_ms']:.0f} / {i['p95_ms']:.0f} / {i['max_ms']:.0f} "
            f"| {r['count']} | {r['median_ms']:.1f} / {r['p95_ms']:.1f} / {r['max_ms']:.0f} "
            f"| {rw['median_ms']:.1f} / {rw['p95_ms']:.1f} / {rw['max_ms']:.0f} "
            f"| {e['fallbacks']} ({late} / {e['fallbacks'] - late}) "
            f"| {len(e['runs_with_fallback'])} |"
        )
    return "\n".join(lines)


def _events(path: str) -> dict[str, Any]:
    """An event log's summary: from the log itself (.jsonl) or from the summary
    ``bench_lookahead.py --events LOG --json OUT`` wrote (.json)."""
    if path.endswith(".jsonl"):
        return event_summary(path)
    out: dict[str, Any] = json.loads(Path(path).read_text())
    return out


def _read_json(path: Path) -> Any:
    """JSON from ``path``, or from ``path``.gz."""
    if path.exists():
        return json.loads(path.read_text())
    import gzip

    return json.loads(gzip.decompress(Path(str(path) + ".gz").read_bytes()))


def read_times(path: str | None) -> dict[str, str]:
    out: dict[str, str] = {}
    if not path or not Path(path).exists():
        return out
    for line in Path(path).read_text().splitlines():
        m = re.match(r"(\S+) (\d+) s wall", line)
        if m:
            s = int(m.group(2))
            out[m.group(1)] = f"{s} s ({s // 60} min {s % 60:02d} s)"
    return out


def write_blocks(doc: Path, blocks: dict[str, str]) -> None:
    text = doc.read_text()
    for key, body in blocks.items():
        pat = re.compile(
            rf"(<!-- results:{key} begin -->\n)(?:.*?)(<!-- results:{key} end -->)", re.S
        )
        parts = pat.split(text)
        if len(parts) == 4:  # before, begin marker, end marker, after
            text = parts[0] + parts[1] + body + "\n" + parts[2] + parts[3]
    doc.write_text(text)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--set", nargs="+", action="append", default=[], metavar="LABEL DIR")
    parser.add_argument("--times")
    parser.add_argument("--oracle", nargs=2, action="append", default=[], metavar="LABEL DIR")
    parser.add_argument("--events", nargs=2, action="append", default=[], metavar="LABEL FILE")
    parser.add_argument("--write", nargs="*", default=[])
    parser.add_argument("--print", action="store_true")
    args = parser.parse_args()
    sets: dict[str, dict[str, Any]] = {}
    metas: dict[str, list[dict[str, Any]]] = {}
    for label, *dirs in args.set:
        rows, meta = load_set(dirs)
        sets[label] = set_figures(rows)
        metas[label] = meta
    blocks = {
        "ceiling": ceiling_block(sets),
        "methods": methods_block(sets),
        "runtimes": runtimes_block(metas, read_times(args.times), dict(args.oracle)),
    }
    if args.oracle:
        blocks["oracle"] = oracle_block(dict(args.oracle))
    if args.events:
        blocks["lookahead"] = lookahead_block({lab: _events(f) for lab, f in args.events})
    for doc in args.write:
        write_blocks(Path(doc), blocks)
    if args.print or not args.write:
        for key, body in blocks.items():
            print(f"<!-- {key} -->\n{body}\n")


if __name__ == "__main__":
    main()
