"""selfmotion.studies.ceiling: the ceiling as the union of the oracle's feasible
verdicts and every method's successes (issue 21), on a small case counted by hand
and over the committed tables of docs/results."""

from __future__ import annotations

from pathlib import Path

import pytest

from selfmotion.bench.stats import wilson
from selfmotion.core.errors import SelfmotionError
from selfmotion.studies.catalogue import COMMITTED_SET_ORACLES, committed
from selfmotion.studies.ceiling import ceiling, scenario_index, set_ceiling
from selfmotion.studies.folders import read_json
from selfmotion.studies.results_tables import load_set

from .helpers import row

REPO = Path(__file__).resolve().parents[2]

# Six scenarios: 0, 1 feasible by the oracle; 2 unknown; 3 infeasible, proved;
# 4 infeasible, not proved; 5 unknown.
VERDICTS = {0: "feasible", 1: "feasible", 2: "unknown", 3: "infeasible", 4: "infeasible",
            5: "unknown"}  # fmt: skip
WINS = {"a": {0, 2}, "b": {2, 4}}  # a wins 0 and 2, b wins 2 and 4 (refuting 4's verdict)


def _rows(wins: dict[str, set[int]]) -> list[dict[str, object]]:
    return [row(i, m, success=i in won) for m, won in wins.items() for i in range(6)]


def test_the_union_and_where_each_scenario_came_from() -> None:
    c = ceiling(_rows(WINS), VERDICTS, proved=[3])
    assert c.feasible == [0, 1, 2, 4]  # the oracle's 0, 1 and the methods' 0, 2, 4
    assert (c.from_oracle_only, c.from_methods_only, c.from_both) == (1, 2, 1)
    assert c.witnesses == {0: ("a",), 2: ("a", "b"), 4: ("b",)}
    assert c.infeasible == [3] and c.unknown == [5]
    assert len(c.feasible) + len(c.infeasible) + len(c.unknown) == c.scenarios == 6
    assert c.contradictions == () and c.refuted == ((4, "b"),)
    assert c.witnesses_by_method() == {"a": 1, "b": 2}  # beyond the oracle's feasible
    assert c.rate == pytest.approx(4 / 6) and c.ci95 == wilson(4, 6)
    d = c.as_dict()
    assert (d["feasible"], d["infeasible_proved"], d["unknown"]) == (4, 1, 1)


def test_a_success_on_a_proved_scenario_is_a_contradiction() -> None:
    c = ceiling(_rows({"a": {3}}), VERDICTS, proved=[3])
    assert c.contradictions == ((3, "a"),)
    assert c.infeasible == []  # neither proved-and-unwon nor unknown: it is listed
    assert 3 in c.feasible


def test_without_proofs_given_every_infeasible_verdict_is_proved() -> None:
    c = ceiling(_rows({"a": set()}), VERDICTS)  # the limits criterion
    assert c.infeasible == [3, 4] and c.unknown == [2, 5]
    assert c.from_methods_only == 0 and c.from_oracle_only == 2


def test_a_proof_of_a_scenario_not_called_infeasible_is_refused() -> None:
    with pytest.raises(SelfmotionError, match="did not call infeasible"):
        ceiling(_rows(WINS), VERDICTS, proved=[0])


def test_a_set_whose_runs_disagree_with_its_oracle_is_refused() -> None:
    rows = [row(0, "a", feasible="infeasible", success=False)]
    doc = {"rows": [{"index": 0, "status": "feasible", "proved": False}]}
    with pytest.raises(SelfmotionError, match="not the same oracle"):
        set_ceiling("S", rows, doc, "oracle")


def test_a_partial_oracle_run_leaves_the_rest_unknown() -> None:
    rows = [row(i, "a", success=i == 3) for i in range(5)]
    doc = {"oracle": {"criterion": "limits"},
           "rows": [{"index": 0, "status": "feasible"}, {"index": 1, "status": "infeasible",
                                                          "proved": True}]}  # fmt: skip
    sc = set_ceiling("S", rows, doc, "oracle")
    assert sc.oracle_criterion == "limits" and sc.oracle_scenarios == 2
    assert sc.ceiling.feasible == [0, 3] and sc.ceiling.infeasible == [1]
    assert sc.ceiling.unknown == [2, 4]


@pytest.mark.parametrize(("label", "oracle"), COMMITTED_SET_ORACLES)
def test_committed_tables_a_success_is_a_witness(label: str, oracle: str) -> None:
    """Over every committed set with its oracle run: the ceiling holds the oracle's
    feasible verdicts and every scenario some method won (recounted here from the
    raw rows), the counts add up, and no method succeeds on a proved-infeasible one."""
    root = REPO / "docs" / "results"
    found = dict(committed(root).sets)
    if label not in found or not any((root / oracle).glob("feasibility.json*")):
        pytest.skip(f"{label}: its folders or {oracle} are not committed")
    s = load_set(label, found[label])
    doc = read_json(root / oracle / "feasibility.json")
    sc = set_ceiling(label, s.all_rows, doc, oracle)
    c = sc.ceiling
    won = {scenario_index(str(r["scenario"])) for r in s.all_rows if r["success"]}
    feasible = {int(r["index"]) for r in doc["rows"] if r["status"] == "feasible"}
    proved = {int(r["index"]) for r in doc["rows"]
              if r["status"] == "infeasible" and r.get("proved")}  # fmt: skip
    assert set(c.feasible) == won | feasible
    assert c.from_oracle_only == len(feasible - won)
    assert c.from_methods_only == len(won - feasible)
    assert c.from_both == len(won & feasible)
    assert len(c.feasible) + len(c.infeasible) + len(c.unknown) == c.scenarios
    assert not won & proved, f"{label}: a method succeeded on a proved-infeasible scenario"
    assert c.contradictions == ()
    # the success criterion the witnesses were scored on is the oracle's question
    expected = {"kinematic-legacy": ("position",), "limits": ("all",)}[sc.oracle_criterion or ""]
    assert sc.success_criteria == expected
