"""The paper's Section 5.1: the conventional and the proposed controller on the WAM.

Builds the paper's scenario (the 7-DOF WAM, the Lissajous figure of (64), the
start q0 of (64)), runs the conventional APF controller (W = I) and the
proposed fuzzy weighted one in dynamic (torque-level) mode, and prints how
each run ended and its cost C (33). In the paper the conventional controller
stops at t = 0.4816 s when q1 reaches its limit; the proposed one completes.
The null-space term is taken as Section 5.1 writes it (``projection="sec51"``):
with (45) as printed, the default, the proposed run also reaches the q1
limit (docs/reproduction.md).

    python examples/paper_scenario.py [--t-final S]
"""

from __future__ import annotations

import argparse

from selfmotion.methods.options import ControllerOptions
from selfmotion.scenarios import paper_scenario
from selfmotion.sim.run import run_scenario


def main(t_final: float | None = None) -> None:
    scenario = paper_scenario()
    if t_final is not None:
        scenario = scenario.with_(t_final=t_final)
    options = ControllerOptions(projection="sec51")
    for kind in ("conventional", "proposed"):
        result = run_scenario(scenario, kind, "dynamic", options)
        stop = result.stop
        outcome = (
            "completed"
            if stop is None
            else f"stopped at t = {stop.time:.4f} s: {stop.reason} (joint {stop.joint})"
        )
        print(f"{kind:>12}: {outcome}, cost C = {result.log.cost():.6g}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--t-final", type=float, help="run length in s (default: the paper's 10)")
    main(parser.parse_args().t_final)
