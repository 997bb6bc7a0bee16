"""Shared fixtures: the WAM model and random configurations inside its limits;
the ``slow`` mark for tests in files this conftest marks (see SLOW)."""

from __future__ import annotations

import os
import signal

# A suite started in the background by a shell without job control (nohup
# pytest &, some CI runners) inherits SIGINT ignored; Python then keeps it
# ignored, and so do the commands the interrupt tests start. Those tests are
# about Ctrl-C, so give this process, and through it its children, the
# interpreter's usual SIGINT handling.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

# MuJoCo picks its GL backend when first imported; some tests import mujoco
# directly before selfmotion.mujoco (which selects EGL), so choose it here.
os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

from selfmotion.robot.model import RobotModel
from selfmotion.robot.wam import wam7

# Tests over ~1 s (pytest --durations) in files other changes are editing
# (the control step, the fuzzy rules, the baselines, the benchmark); every
# other slow test carries @pytest.mark.slow itself.
# `pytest -m "not slow"` leaves them out (README, "Developing").
SLOW = {
    "tests/control/test_controllers.py": ("test_fused_kernel_matches_the_generic_path",),
    "tests/fuzzy/test_fuzzy.py": ("test_exact_centroid_against_scikit_fuzzy_on_a_fine_grid",),
    "tests/baselines/test_registry.py": (
        "test_every_method_tracks_in_both_modes",
        "test_a_user_method_runs_in_the_benchmark_loop",
    ),
    "tests/bench/test_benchmark.py": ("test_the_command_writes_table_summary_and_plots",),
}


if os.environ.get("PYTEST_XDIST_WORKER"):
    from tests import compile_lock

    compile_lock.install()

if os.environ.get("SELFMOTION_COMPILE_LOG"):
    from tests import compile_log

    compile_log.install(os.environ["SELFMOTION_COMPILE_LOG"])

    @pytest.hookimpl(tryfirst=True)
    def pytest_runtest_setup(item: pytest.Item) -> None:
        compile_log.set_test(item.nodeid)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        path = item.nodeid.split("::", 1)[0]
        name = getattr(item, "originalname", item.name)
        if name in SLOW.get(path, ()):
            item.add_marker(pytest.mark.slow)


@pytest.fixture(autouse=True)
def _feasibility_cache_in_tmp(tmp_path: object, monkeypatch: pytest.MonkeyPatch) -> None:
    """The feasibility oracle's cache ($SELFMOTION_CACHE, which `selfmotion benchmark`
    uses by default) in the test's own folder, never the user's home."""
    monkeypatch.setenv("SELFMOTION_CACHE", str(tmp_path) + "/feasibility-cache")


@pytest.fixture(scope="session")
def wam() -> RobotModel:
    return wam7()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20140228)


def random_configurations(robot: RobotModel, rng: np.random.Generator, count: int) -> np.ndarray:
    """Configurations drawn uniformly from the inner 90 % of the joint ranges."""
    mid = 0.5 * (robot.lower + robot.upper)
    half = 0.45 * (robot.upper - robot.lower)
    return mid + half * rng.uniform(-1.0, 1.0, size=(count, robot.n))
