"""The compile-only-what-is-used rule (issue 19) with the safety layer's kernels in the
package: a run of ``proposed`` (the compiled loop and the real-time step) neither
compiles nor loads the layer kernels, SNS's, safe_qp's or torque_qp's
(docs/architecture.md)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

_PROBE = """
import json
from selfmotion.control.realtime import RealtimeController
from selfmotion.methods import safe_qp_kernel, safety_layer_kernel, sns_kernel, torque_qp_kernel
from selfmotion.scenarios.paper import paper_scenario
from selfmotion.sim.run import run_scenario
import dataclasses
sc = paper_scenario()
run_scenario(dataclasses.replace(sc, t_final=0.05), "proposed", "dynamic")
rc = RealtimeController(sc, "proposed")
rc.reset(sc.q0)
x, xd = sc.trajectory(0.0)
rc.step(0.0, sc.q0, sc.q0 * 0.0, x, xd)
kernels = {
    "resolve_safe_wln": safety_layer_kernel.resolve_safe_wln,
    "resolve_safe_apf": safety_layer_kernel.resolve_safe_apf,
    "safety_project": safety_layer_kernel.safety_project,
    "resolve_safe_qp": safe_qp_kernel.resolve_safe_qp,
    "resolve_sns": sns_kernel.resolve_sns,
    "resolve_torque_qp": torque_qp_kernel.resolve_torque_qp,
}
print(json.dumps({k: len(f.signatures) for k, f in kernels.items()}))
"""


@pytest.mark.slow
def test_a_proposed_run_compiles_no_safety_kernel() -> None:
    src = Path(__file__).resolve().parents[2] / "src"
    env = {**os.environ, "PYTHONPATH": str(src)}
    out = subprocess.run(
        [sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, check=True,
        timeout=1800,
    )  # fmt: skip
    counts = json.loads(out.stdout.strip().splitlines()[-1])
    assert counts == dict.fromkeys(counts, 0), counts
