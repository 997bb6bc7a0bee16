"""The tuning cost: C (33) for feasible runs, an ordered penalty otherwise."""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.fuzzy.membership import PAPER_Z, Z_LOWER, Z_UPPER
from selfmotion.methods.options import ControllerOptions
from selfmotion.tune.cost import (
    ControllerCost,
    CostSpec,
    ScenarioSource,
    average_results,
    check_box,
    evaluate,
    file_source,
    penalised_value,
)

B, TOL, TF = 1e4, 1e-3, 10.0


def value(c: float, completed: bool, t_end: float, err: float) -> float:
    return penalised_value(c, completed, t_end, TF, err, TOL, B)[0]


def test_feasible_is_c_and_beats_every_failure() -> None:
    feasible = [value(c, True, TF, 1e-5) for c in (0.0, 1.0, B * 0.999)]
    lost = [value(1.0, True, TF, e) for e in (1.0001e-3, 1e-2, 1.0, 1e3)]
    stopped = [value(1.0, False, t, 1e-6) for t in (9.999, 5.0, 0.5, 0.0)]
    assert feasible[1] == 1.0
    assert max(feasible) < min(lost) and max(lost) < min(stopped)
    assert lost == sorted(lost) and len(set(lost)) == len(lost)  # worse error, higher cost
    assert stopped == sorted(stopped) and len(set(stopped)) == len(stopped)  # earlier, higher
    assert min(lost) >= B and max(lost) < 2 * B and min(stopped) > 2 * B
    assert max(stopped) <= 3 * B


def test_nonfinite_error_counts_as_a_stop() -> None:
    v, outcome = penalised_value(1.0, True, TF, TF, float("nan"), TOL, B)
    assert outcome == "stopped" and v == 2 * B


def test_real_runs_are_classified() -> None:
    # Default choices: q1 reaches its limit at about 0.51 s (docs/reproduction.md).
    short = ScenarioSource(t_final=0.7)
    stop = evaluate(CostSpec(source=short), PAPER_Z)
    assert stop.outcome == "stopped" and stop.stop_reason == "joint_limit"
    assert stop.stop_time is not None and 0.0 < stop.stop_time < 0.7
    assert stop.value == pytest.approx(B * (3.0 - stop.stop_time / 0.7))
    # Sec. 5.1 projection: the run completes; after 0.3 s the error is still
    # large (lost task at 1 mm) but small enough for a loose tolerance.
    sec51 = ControllerOptions(projection="sec51")
    src = ScenarioSource(t_final=0.3)
    lost = evaluate(CostSpec(source=src, options=sec51), PAPER_Z)
    assert lost.outcome == "lost_task" and B <= lost.value < 2 * B
    ok = evaluate(CostSpec(source=src, options=sec51, error_tolerance=1.0), PAPER_Z)
    assert ok.feasible and ok.value == ok.cost_c > 0.0
    assert ok.final_error == pytest.approx(lost.final_error)


def test_scaling_all_output_levels_down_lowers_c() -> None:
    # design.md §1.8: C is not invariant to a common scale of W.
    spec = CostSpec(source=ScenarioSource(t_final=0.3), options=ControllerOptions(
        projection="sec51"), error_tolerance=1.0)
    hi = PAPER_Z.copy()
    hi[3:] = Z_UPPER[3:]
    lo = PAPER_Z.copy()
    lo[3:] = Z_LOWER[3:]
    assert evaluate(spec, lo).cost_c < evaluate(spec, hi).cost_c


def test_callable_is_picklable_and_equal_specs_hash_equal() -> None:
    import pickle

    f = ControllerCost(CostSpec(options=ControllerOptions(projection="sec51")))
    g = pickle.loads(pickle.dumps(f))
    assert g == f and hash(g.spec) == hash(f.spec)


def test_bad_input() -> None:
    with pytest.raises(SelfmotionError, match="outside the ranges"):
        check_box(Z_UPPER + 0.1)
    with pytest.raises(SelfmotionError, match="6 finite"):
        check_box(np.ones(5))
    with pytest.raises(SelfmotionError, match="error tolerance"):
        CostSpec(error_tolerance=0.0).validated()
    with pytest.raises(SelfmotionError, match="cannot read scenario file"):
        file_source("/nonexistent/scenario.toml")


def test_averaging_over_starts_is_the_mean_of_the_single_runs() -> None:
    z = np.asarray(PAPER_Z)
    one = CostSpec(source=ScenarioSource(t_final=0.2), error_tolerance=1.0)
    avg = CostSpec(
        source=ScenarioSource(t_final=0.2), error_tolerance=1.0, start_samples=3, start_sigma=1e-3
    )
    offsets = avg.start_offsets(7)
    assert np.all(offsets[0] == 0.0) and np.abs(offsets[1]).max() > 1e-5
    singles = [evaluate(one, z, d) for d in offsets]
    mean = evaluate(avg, z)
    assert mean.value == pytest.approx(np.mean([r.value for r in singles]), rel=1e-12)
    assert mean.cost_c == pytest.approx(np.mean([r.cost_c for r in singles]), rel=1e-12)
    assert singles[0].value == evaluate(one, z).value  # sample 0 is the scenario's own start
    assert len({r.value for r in singles}) == 3  # the starts really differ
    # one infeasible run makes the mean infeasible, and its value a penalty
    bad = singles[0].__class__(**{**singles[0].__dict__, "value": 2e4, "outcome": "stopped"})
    worst = average_results([singles[1], bad])
    assert worst.outcome == "stopped" and worst.value > 1e4 / 2


def test_averaging_settings_are_checked() -> None:
    with pytest.raises(SelfmotionError, match="start samples"):
        CostSpec(start_samples=0).validated()
    with pytest.raises(SelfmotionError, match="start perturbation"):
        CostSpec(start_sigma=-1.0).validated()
