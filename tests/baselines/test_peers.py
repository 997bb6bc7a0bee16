"""pink and mink as registered methods: they track a short scenario in both modes,
through the benchmark's run, and say in one line when the peers extra is missing."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.methods import registry
from selfmotion.methods.peer_common import PeerSettings, frame_costs, require_peer
from selfmotion.scenarios.paper import paper_scenario
from selfmotion.sim.run import run_scenario
from selfmotion.tasks.pose import PoseTask

PEERS = {"pink": "pink", "mink": "mink"}


def _needs(module: str) -> None:
    if importlib.util.find_spec(module) is None:
        pytest.skip(f"the peers extra is not installed ({module} missing): pip install "
                    "'selfmotion[peers]'")  # fmt: skip


def _scenario():  # type: ignore[no-untyped-def]
    """The paper's WAM, a start on the path (no large initial error), 0.8 s of the figure 8."""
    s = paper_scenario()
    x0, _ = s.trajectory(0.0)
    # start configuration whose x is x_d(0): a few steps of damped least squares
    q = np.array(s.q0, dtype=float)
    for _ in range(200):
        kin = s.robot.kinematics(q)
        e = x0 - kin.x
        j = kin.jacobian
        q = q + j.T @ np.linalg.solve(j @ j.T + 1e-4 * np.eye(3), e)
    return s.with_(q0=q, t_final=0.8)


@pytest.mark.parametrize("method", list(PEERS))
@pytest.mark.parametrize("mode", ["kinematic", "dynamic"])
def test_peer_tracks_a_short_scenario(method: str, mode: str) -> None:
    _needs(PEERS[method])
    scenario = _scenario()
    run = run_scenario(scenario, method, mode)
    log = run.log
    assert run.status == "completed", run.stop
    err = np.linalg.norm(log.e, axis=1)
    assert err[-1] < 2e-3  # tracking a 0.8 s figure 8 to 2 mm
    assert np.all(log.q >= scenario.robot.lower) and np.all(log.q <= scenario.robot.upper)


@pytest.mark.parametrize("method", list(PEERS))
def test_peer_runs_through_the_benchmark(method: str) -> None:
    _needs(PEERS[method])
    from selfmotion.bench.config import BenchmarkConfig
    from selfmotion.bench.runner import run_benchmark
    from selfmotion.scenarios.generate import GeneratorSettings

    cfg = BenchmarkConfig(
        robot="wam", scenarios=2, controllers=(method,), workers=1,
        generator=GeneratorSettings(t_final=0.5),
    )  # fmt: skip
    result = run_benchmark(cfg, progress=False)
    assert len(result.rows) == 2 and {r["controller"] for r in result.rows} == {method}


def test_a_missing_extra_is_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(importlib.util, "find_spec", lambda name: None)
    with pytest.raises(SelfmotionError, match=r"method 'pink' needs the 'pink' package") as info:
        require_peer("pink", "pink")
    assert "\n" not in str(info.value) and "selfmotion[peers]" in str(info.value)
    with pytest.raises(SelfmotionError, match="needs the 'mink' package"):
        registry.build_resolver("mink", paper_scenario())


def test_peer_settings_are_checked() -> None:
    with pytest.raises(SelfmotionError, match="posture_cost"):
        PeerSettings(posture_cost=-1.0)


def test_the_frame_task_costs_follow_the_task() -> None:
    s = PeerSettings(position_cost=2.0, task_orientation_cost=0.5)
    pos, rot = frame_costs(None, s)
    assert pos.tolist() == [2.0] * 3 and rot.tolist() == [0.0] * 3  # the paper's task
    pos, rot = frame_costs(PoseTask("pose"), s)
    assert pos.tolist() == [2.0] * 3 and rot.tolist() == [0.5] * 3
    pos, rot = frame_costs(PoseTask("orientation"), s)
    assert pos.tolist() == [0.0] * 3 and rot.tolist() == [0.5] * 3
    pos, rot = frame_costs(PoseTask("pose", frame="ee", weights=(1, 1, 1, 1, 1, 0)), s)
    assert pos.tolist() == [2.0] * 3 and rot.tolist() == [0.5, 0.5, 0.0]  # tool z free
    pos, rot = frame_costs(PoseTask("position", frame="ee", weights=(1, 0, 1)), s)
    assert pos.tolist() == [2.0, 0.0, 2.0] and rot.tolist() == [0.0] * 3
    # the peers weigh the task in the tool's axes: unequal world weights are refused
    with pytest.raises(SelfmotionError, match="tool's axes") as info:
        frame_costs(PoseTask("pose", weights=(1, 1, 1, 1, 1, 0)), s)
    assert "\n" not in str(info.value)
