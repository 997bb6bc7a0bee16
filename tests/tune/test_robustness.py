"""The robustness check: C of one z re-run from minutely moved starts."""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.fuzzy.membership import PAPER_Z
from selfmotion.methods.options import ControllerOptions
from selfmotion.tune.cost import CostSpec, ScenarioSource, evaluate
from selfmotion.tune.robustness import robustness

# The corner uDEAS finds on the paper's scenario (docs/tuning.md §5).
TUNED = np.array([0.2251358, 0.1, 10.263688, 0.1000244, 0.3001221, 0.6000244])
SPEC = CostSpec(
    source=ScenarioSource(t_final=0.3),
    options=ControllerOptions(projection="sec51"),
    error_tolerance=1.0,
)


def test_tuned_corner_is_round_off_sensitive_and_z_star_is_not() -> None:
    tuned = robustness(SPEC, TUNED, runs=6)
    paper = robustness(SPEC, np.asarray(PAPER_Z), runs=6)
    assert tuned.feasible == paper.feasible == 6
    # 1e-12 rad moves C by ~6e-4 (relative) at the tuned z, by ~1e-12 at z*
    assert tuned.relative_std > 1e-5
    assert paper.relative_std < 1e-9
    assert min(tuned.values) < evaluate(SPEC, TUNED).value * (1 + 1e-3)


def test_it_is_deterministic_for_a_seed_and_reports_its_statistics() -> None:
    a = robustness(SPEC, TUNED, runs=3, seed=4)
    b = robustness(SPEC, TUNED, runs=3, seed=4)
    assert a.values == b.values
    d = a.to_dict()
    assert d["runs"] == 3 and d["min"] <= d["mean"] <= d["max"]
    assert d["std"] == pytest.approx(float(np.std(a.values)))


@pytest.mark.parametrize(
    ("runs", "sigma", "word"), [(1, 1e-12, "at least 2"), (3, 0.0, "positive")]
)
def test_bad_settings_are_refused(runs: int, sigma: float, word: str) -> None:
    with pytest.raises(SelfmotionError, match=word):
        robustness(SPEC, TUNED, runs=runs, perturbation=sigma)
