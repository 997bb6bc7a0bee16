"""The registry: built-in names, user methods, and every method in the closed loop."""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.bench.single_run import run_single
from selfmotion.core.errors import SelfmotionError
from selfmotion.methods import registry
from selfmotion.methods.dls import DlsResolver
from selfmotion.scenarios import paper_scenario
from selfmotion.scenarios.line import StraightLine

BUILTINS = {
    "conventional",
    "proposed",
    "proposed_sec51",
    "gradient_projection",
    "wln",
    "wln_nullspace",
    "dls",
    "task_priority",
    "qp",
    "safe_qp",
    "sns",
    "safe_wln",
    "safe_proposed",
    "fuzzy_limits",
}


def test_builtins_are_registered():
    assert BUILTINS <= set(registry.names())


def test_unknown_and_duplicate_names_are_refused():
    with pytest.raises(SelfmotionError, match="unknown controller"):
        registry.entry("nope")
    with pytest.raises(SelfmotionError, match="already registered"):
        registry.register("dls", lambda s: DlsResolver())
    with pytest.raises(SelfmotionError, match="invalid method name"):
        registry.register("bad name", lambda s: DlsResolver())


def test_a_user_method_runs_in_the_benchmark_loop():
    registry.register("user_dls", lambda s: DlsResolver(), "test entry")
    try:
        scenario = paper_scenario().with_(t_final=0.05)
        m = run_single(scenario, "user_dls", "kinematic", 0.01)
        assert m.controller == "user_dls" and m.t_end == pytest.approx(0.05)
    finally:
        registry.unregister("user_dls")
    assert "user_dls" not in registry.names()


@pytest.mark.parametrize("name", sorted(BUILTINS))
@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_every_method_tracks_in_both_modes(name, mode):
    """From a start on the trajectory, every method keeps the error small over 0.3 s."""
    base = paper_scenario()
    robot = base.robot
    q0 = np.array([0.2, 0.5, 0.1, 1.5, 0.2, 0.3, 0.1])
    x0 = robot.kinematics(q0).x
    traj = StraightLine(start=tuple(x0), end=tuple(x0 + np.array([0.05, 0.0, 0.0])), period=2.0)
    scenario = base.with_(trajectory=traj, q0=q0, t_final=0.3)
    m = run_single(scenario, name, mode, 0.01)
    assert m.completed, m.stop_reason
    assert m.final_error < 5e-3
    assert m.resolve_us_median > 0.0


def test_the_light_list_of_built_in_names_is_the_registry_s() -> None:
    # The command line's --help reads methods.names instead of importing the registry.
    from selfmotion.methods.names import BUILTIN_METHODS

    assert tuple(registry.names()[: len(BUILTIN_METHODS)]) == BUILTIN_METHODS
