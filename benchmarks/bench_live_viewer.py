"""What the live viewer costs a 1 kHz loop, with a browser drawing it on the same machine.

Runs ``examples/realtime_mujoco.py`` in pairs, alternately without and with
``--view`` (a headless Chromium opening the printed URL as soon as it appears and
drawing the stream until the run ends), and prints each run's loop-body median,
p99 and steps over the 1 ms period, as the example reports them:

    python benchmarks/bench_live_viewer.py [--pairs 2] [--t-final 12] [--pin]

``--pin`` gives the example ``--cpu 0`` (the loop alone on core 0, the viewer on
the others) and starts the browser on the other cores too, as a controller PC
would keep its loop's core to itself; without it every process may run anywhere.
Needs the ``view`` extra, playwright and Debian's ``chromium``. Other work on the
machine lands on the loop's core as well: run it on a quiet machine (or a
cpuset) and quote the load beside the figures. ``--fifo`` runs the example under
``chrt --fifo 50`` (the real-time scheduling class; needs the privilege).
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "realtime_mujoco.py"
CHROMIUM = os.environ.get("SELFMOTION_CHROMIUM", "/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run"]
LINE = re.compile(r"median ([\d.]+) us, p99 ([\d.]+) us, (\d+) over")


def _browse(url: str, until: threading.Event, cores: set[int] | None, seen: list[str]) -> None:
    """Open ``url`` in headless Chromium (on ``cores``) and keep it drawing until set;
    ``seen`` gets the wall time the page had loaded, or what went wrong."""
    from playwright.sync_api import sync_playwright

    if cores is not None:  # the browser's processes inherit this thread's mask
        os.sched_setaffinity(0, cores)
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            page = browser.new_page(viewport={"width": 1200, "height": 800})
            page.goto(url)
            loaded = time.perf_counter()
            while not until.is_set():
                page.wait_for_timeout(200)
            seen.append(f"open {time.perf_counter() - loaded:.1f} s")
            browser.close()
    except Exception as exc:  # the run ended first: say so in the table
        seen.append(f"failed: {type(exc).__name__}")


def run(
    view: bool, t_final: float, pin: bool, fifo: bool = False
) -> tuple[float, float, int, float, str]:
    """One run of the example: (median us, p99 us, steps over 1 ms, 1-min load, how
    long the page was open)."""
    cmd = [sys.executable, str(EXAMPLE), "--t-final", str(t_final)]
    if fifo:  # the real-time class a controller PC gives its loop (needs the privilege)
        cmd = ["chrt", "--fifo", "50", *cmd]
    if pin:
        cmd += ["--cpu", "0"]
    if view:
        cmd += ["--view", "--port", "0"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    assert proc.stdout is not None
    stop = threading.Event()
    browser: threading.Thread | None = None
    others = set(os.sched_getaffinity(0)) - {0} if pin else None
    out = []
    seen: list[str] = []
    for line in proc.stdout:
        out.append(line)
        if view and browser is None and "live viewer: open" in line:
            url = line.split("open", 1)[1].strip()
            browser = threading.Thread(target=_browse, args=(url, stop, others, seen), daemon=True)
            browser.start()
    proc.wait()
    stop.set()
    if browser is not None:
        browser.join(timeout=30)
    text = "".join(out)
    m = LINE.search(text)
    if proc.returncode != 0 or m is None:
        raise SystemExit(f"bench_live_viewer: the example failed:\n{text}")
    page = seen[0] if seen else ("-" if not view else "never opened")
    return float(m.group(1)), float(m.group(2)), int(m.group(3)), os.getloadavg()[0], page


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=2)
    parser.add_argument("--t-final", type=float, default=12.0)
    parser.add_argument("--pin", action="store_true", help="loop on core 0, the rest elsewhere")
    parser.add_argument(
        "--fifo", action="store_true", help="run the example under SCHED_FIFO 50 (chrt; root)"
    )
    args = parser.parse_args()
    if args.pin and len(os.sched_getaffinity(0)) < 2:
        raise SystemExit("bench_live_viewer: --pin needs two cores")
    run(False, 0.05, args.pin, args.fifo)  # warm the numba cache so no run pays for a compile
    when = time.strftime("%Y-%m-%d %H:%M:%S")
    print(f"# {when}  pin={args.pin}  fifo={args.fifo}  t_final={args.t_final}")
    print("| run | viewer + browser | median (us) | p99 (us) | steps over 1 ms | load | page |")
    print("|---|---|---|---|---|---|---|")
    for i in range(args.pairs):
        for view in (False, True):
            med, p99, over, load, page = run(view, args.t_final, args.pin, args.fifo)
            print(f"| {i + 1} | {'yes' if view else 'no'} | {med:.1f} | {p99:.1f} | {over} | "
                  f"{load:.1f} | {page} |", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
