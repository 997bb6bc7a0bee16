"""selfmotion.studies.peer_gain: the peers' frame-task gain, swept on benchmark runs."""

from __future__ import annotations

import dataclasses
import importlib.util

import pytest

from selfmotion.bench import single_run
from selfmotion.bench.robots import load_robot
from selfmotion.bench.scenarios import benchmark_scenario
from selfmotion.core.criteria import DEFAULT_TOLERANCE
from selfmotion.core.errors import SelfmotionError
from selfmotion.methods import registry
from selfmotion.scenarios.families import POSE_FAMILIES
from selfmotion.scenarios.generate import GeneratorSettings
from selfmotion.studies.peer_gain import peer_gain_sweep


@pytest.mark.slow
@pytest.mark.parametrize("peer", ["pink", "mink"])
def test_gain_1_is_the_benchmarks_own_peer_and_the_gain_changes_the_run(peer: str) -> None:
    if importlib.util.find_spec(peer) is None:
        pytest.skip(f"the peers extra is not installed ({peer} missing)")
    before = registry.names()
    sweep = peer_gain_sweep("wam", peer, gains=(1.0, 0.05), scenarios=2, t_final=0.3)
    rows = sweep.rows
    assert (sweep.robot, sweep.peer, sweep.task, sweep.dt, sweep.limits) == (
        "wam", peer, "pose", 1e-3, "all")
    assert registry.names() == before  # the sweep's variant is unregistered again
    assert [(r.peer, r.gain, r.scenarios) for r in rows] == [(peer, 1.0, 2), (peer, 0.05, 2)]
    gen = GeneratorSettings(t_final=0.3, families=POSE_FAMILIES)
    arm = load_robot("wam")
    own = [
        single_run.run_single(benchmark_scenario(arm, 0, i, gen), peer, "dynamic",
                              DEFAULT_TOLERANCE, limits="all")
        for i in range(2)
    ]  # fmt: skip
    one = rows[0]
    assert one.successes == sum(r.success for r in own)
    assert one.position_successes == sum(r.success_position for r in own)
    ratios = sorted(r.velocity_ratio for r in own)
    assert one.velocity_ratio_median == pytest.approx((ratios[0] + ratios[1]) / 2, abs=0)
    # a twentieth of the gain asks a twentieth of the correction: a slower arm
    assert rows[1].velocity_ratio_median < one.velocity_ratio_median
    for r in rows:
        assert sum(r.faults.values()) == r.scenarios - r.successes
        assert dataclasses.asdict(r)["faults"] == r.faults


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"peer": "drake"}, "peer must be one of pink, mink, got 'drake'"),
        ({"gains": (1.0, 0.0)}, "every gain must be > 0, got 0.0"),
        ({"task": "twist"}, "task must be position or pose, got 'twist'"),
    ],
)
def test_bad_arguments_are_one_line(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(SelfmotionError, match=message):
        peer_gain_sweep(**kwargs)  # type: ignore[arg-type]


def test_the_docs_quote_the_committed_sweeps_as_the_command_wrote_them() -> None:
    """docs/benchmark.md's gain tables are the committed folders' peer-gain.md, and each
    folder's data gives its table again (report.peer_gain on peer-gain.json)."""
    import json
    from pathlib import Path

    from selfmotion.report.peer_gain import peer_gain_table
    from selfmotion.studies.peer_gain import PeerGainRow, PeerGainSweep

    root = Path(__file__).resolve().parents[2]
    doc = (root / "docs" / "benchmark.md").read_text()
    folders = sorted((root / "docs" / "results").glob("*_peer_gain"))
    assert folders
    for folder in folders:
        table = (folder / "peer-gain.md").read_text().strip()
        assert table in doc, folder.name
        data = json.loads((folder / "peer-gain.json").read_text())
        rows = [PeerGainRow(**r) for r in data.pop("rows")]
        assert peer_gain_table(PeerGainSweep(**data, rows=rows)) == table
