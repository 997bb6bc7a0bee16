"""Every frozen documented run (tests/golden/runs.py) gives the same log as when it was frozen.

Tolerance: 1e-12 relative to max(1, |value|) on every stored signal, the same
number of rows and the same stop event (reason, joint, time to 1e-12 s).
"""

from __future__ import annotations

import math

import pytest

from tests.golden import runs

TOL = 1e-12
CASES = runs.cases()
# About 60 closed-loop runs of 0.3 to 1.5 s each (30 s together): the full suite runs them.
pytestmark = pytest.mark.slow


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_matches_golden(case: runs.Case) -> None:
    old = runs.load(case.name)
    new = runs.snapshot(case.run(), case.stride)
    diffs = runs.compare(new, old)
    worst = max(diffs, key=lambda k: diffs[k])
    assert diffs[worst] <= TOL, f"{worst} differs by {diffs[worst]:.3e} (relative)"
    s_new, s_old = runs.stop_of(new), runs.stop_of(old)
    if s_old is None:
        assert s_new is None
    else:
        assert s_new is not None
        assert (s_new["reason"], s_new["joint"]) == (s_old["reason"], s_old["joint"])
        assert math.isclose(s_new["time"], s_old["time"], abs_tol=TOL)
