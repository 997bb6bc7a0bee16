"""Every frozen documented run (tests/golden/runs.py) gives the same log as when it was frozen.

The logs were frozen before the control step was rewritten as stage kernels
(issue 9). The new code runs the same equations in a different order of
floating-point operations (the O(n) inverse dynamics, loops instead of BLAS
in places), so it reproduces the old logs to round-off, not bit for bit.
Tolerances, relative to max(1, |value|), each one measured and explained:

* state and subtask signals (q, qd, x, e, w, beta, e_n): 1e-12;
* tau and qd_ref: 1e-10. tau contains M qdd_ref with qdd_ref the backward
  difference (qd_ref_k - qd_ref_k-1) / dt, so one unit in the last place of
  qd_ref becomes ~1e-12 in tau (dt = 1 ms); measured at most 9e-12;
* the QP (``*_qp``): its solver changed from daqp (through qpsolvers) to the
  compiled exact active-set solver (core.box_qp.box_qp). Its Hessian
  J^T J + 1e-6 I has condition ~1e6 and both solvers are ~1e-11 from the
  exact solution, so q agrees to 1e-11 (measured 5.5e-13), qd to 1e-9
  (9.6e-11), tau to 1e-7 (1.8e-8);
* ``bench_wam_002_wln_nullspace``: in the last steps before its q4 stop the
  Chan-Dubey weight passes 1e4 (up to 3e5) and J_w+ is that ill-conditioned
  while the arm runs into the limit; up to that row every signal agrees as
  above, after it only the stop is compared (measured: q within 4.9e-6 rad).

Every case must also end the same way: the same number of rows, the same stop
reason and joint, and the stop time to 1e-8 s.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.golden import runs

pytestmark = pytest.mark.slow

STATE = ("q", "qd", "x", "e", "w", "beta", "e_n")
DEFAULT = {**dict.fromkeys(STATE, 1e-12), "tau": 1e-10, "qd_ref": 1e-10, "t": 0.0}
QP = {**DEFAULT, "q": 1e-11, "qd": 1e-9, "x": 1e-11, "e": 1e-11, "beta": 1e-11}
QP.update(tau=1e-7, qd_ref=1e-9)
ILL_CONDITIONED_TAIL = {"bench_wam_002_wln_nullspace"}
CASES = runs.cases()


def tolerances(name: str) -> dict[str, float]:
    return QP if name.endswith("_qp") else DEFAULT


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_matches_golden(case: runs.Case) -> None:
    old = runs.load(case.name)
    new = runs.snapshot(case.run(), case.stride)
    if case.name in ILL_CONDITIONED_TAIL:
        well = int(np.argmax(np.max(old["w"], axis=1) > 1e4))
        assert 0 < well < old["t"].size - 1
        keep = {k: v for k, v in old.items()}
        for name in runs.SIGNALS:
            keep[name] = old[name][:well]
            new[name] = new[name][:well]
        old = keep
    diffs = runs.compare(new, old)
    tol = tolerances(case.name)
    bad = {k: v for k, v in diffs.items() if v > tol[k]}
    assert not bad, f"differences above tolerance: {bad}"
    s_new, s_old = runs.stop_of(new), runs.stop_of(old)
    if s_old is None:
        assert s_new is None
    else:
        assert s_new is not None
        assert (s_new["reason"], s_new["joint"]) == (s_old["reason"], s_old["joint"])
        assert math.isclose(s_new["time"], s_old["time"], abs_tol=1e-8)
