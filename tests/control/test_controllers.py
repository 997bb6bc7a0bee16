"""The APF resolver (16) and the torque law (37)-(41)."""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.control.build import build_controller, paper_subtasks
from selfmotion.control.torque import TaskSpaceController, TorqueGains
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.pinv import weighted_pinv
from selfmotion.fuzzy import FuzzyWeights
from selfmotion.methods.apf import ApfResolver, ApfSettings
from selfmotion.methods.base import StepStatus
from selfmotion.scenarios import paper_scenario

DT = 1e-3


def test_reference_tracks_the_task_and_moves_in_the_null_space() -> None:
    """J q_r = xd_d + alpha e: the null-space part does not disturb the task (16)."""
    sc = paper_scenario()
    c = build_controller(sc, "proposed")
    x_d, xd_d = sc.trajectory(0.0)
    ref = c.reference(0.0, sc.q0, np.zeros(7), x_d, xd_d, DT)
    np.testing.assert_allclose(
        ref.kin.jacobian @ ref.res.qd_ref, xd_d + 2.0 * ref.inp.e, atol=1e-10
    )


def test_conventional_resolver_uses_identity_weights() -> None:
    sc = paper_scenario()
    c = build_controller(sc, "conventional")
    x_d, xd_d = sc.trajectory(0.0)
    ref = c.reference(0.0, sc.q0, np.zeros(7), x_d, xd_d, DT)
    np.testing.assert_allclose(ref.res.w, 1.0)


def test_fuzzy_weights_follow_the_previous_step_e_n() -> None:
    """One pass: W_k = fuzzy(e_N computed with W_{k-1} at the current state)."""
    sc = paper_scenario()
    c = build_controller(sc, "proposed")
    x_d, xd_d = sc.trajectory(0.0)
    qd = np.array([0.5, -0.3, 0.2, 0.0, 0.1, 0.0, 0.0])
    ref = c.reference(0.0, sc.q0, qd, x_d, xd_d, DT)
    kin, inp, res = ref.kin, ref.inp, ref.res
    # First step: W_{-1} = I.
    n_ = weighted_pinv(kin.jacobian, np.ones(7)).projector
    from selfmotion.subtasks.apf import apf_jacobians, auxiliary_signals, subtask_input

    y = auxiliary_signals(inp.subtasks.beta, sc.ks)
    g = subtask_input(y, apf_jacobians(y, inp.subtasks.gradient, sc.ks), n_, sc.ks)
    expected_w = FuzzyWeights(sc.z)(n_ @ (g - qd))
    np.testing.assert_allclose(res.w, expected_w, atol=1e-12)


def test_torque_law_41_from_its_terms() -> None:
    sc = paper_scenario()
    robot = sc.robot
    c = build_controller(sc, "conventional")
    x_d, xd_d = sc.trajectory(0.0)
    qd = np.full(7, 0.1)
    c.step(0.0, sc.q0, qd, x_d, xd_d, DT)  # first step: sets the previous reference
    q1 = sc.q0 + DT * qd
    x_d1, xd_d1 = sc.trajectory(DT)
    c2 = build_controller(sc, "conventional")
    c2.step(0.0, sc.q0, qd, x_d, xd_d, DT)
    out = c.step(DT, q1, qd, x_d1, xd_d1, DT)
    ref = c2.reference(DT, q1, qd, x_d1, xd_d1, DT)
    kin, inp, res, qd_cmd, qdd_ref = ref.kin, ref.inp, ref.res, ref.qd_cmd, ref.qdd_ref
    expected = (
        robot.mass_matrix(q1) @ qdd_ref
        + robot.coriolis_matrix(q1, qd) @ qd_cmd
        + robot.gravity(q1)
        + robot.friction(qd)
        + 40.0 * (qd_cmd - qd)
        + kin.jacobian.T @ inp.e
    )
    np.testing.assert_allclose(out.tau, expected, atol=1e-10)
    np.testing.assert_allclose(qd_cmd, res.qd_ref + 0.5 * DT * qdd_ref)


def test_singular_jacobian_gives_a_status_not_an_exception() -> None:
    sc = paper_scenario()
    c = build_controller(sc, "proposed")
    q = np.zeros(7)  # straight up: position Jacobian of rank 2
    x_d, xd_d = sc.trajectory(0.0)
    out = c.step(0.0, q, np.zeros(7), x_d, xd_d, DT)
    assert out.status is StepStatus.SINGULAR
    assert "singular" in out.message


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"ks": -1.0}, "k_s"),
        ({"alpha": (2.0, 0.0, 2.0)}, "alpha"),
        ({"w_iterations": 0}, "w_iterations"),
        ({"projection": "other"}, "projection"),
    ],
)
def test_bad_settings_are_rejected(kwargs: dict, message: str) -> None:
    with pytest.raises(SelfmotionError, match=message):
        ApfSettings(**kwargs)


def test_bad_gains_are_rejected() -> None:
    sc = paper_scenario()
    with pytest.raises(SelfmotionError, match="K must be"):
        TaskSpaceController(
            sc.robot, ApfResolver(ApfSettings()), paper_subtasks(sc), TorqueGains(k=0.0)
        )
    with pytest.raises(SelfmotionError, match="reference_hold"):
        TorqueGains(reference_hold="foh")


class _OpaqueFuzzy:
    """The paper's fuzzy weights behind a plain policy, so the resolver takes its
    generic (public-function) path instead of the fused compiled kernel."""

    adaptive = True

    def __init__(self, inner: FuzzyWeights) -> None:
        self._inner = inner

    def __call__(self, e_n: np.ndarray) -> np.ndarray:
        return self._inner(e_n)


@pytest.mark.parametrize("projection", ["eq45", "sec51"])
def test_fused_kernel_matches_the_generic_path(projection: str) -> None:
    from selfmotion.sim import RigidBodyPlant, simulate

    sc = paper_scenario().with_(t_final=0.3)
    runs = []
    for opaque in (False, True):
        c = build_controller(sc, "proposed")
        weights = c.resolver.weights
        settings = ApfSettings(ks=sc.ks, projection=projection, w_iterations=2)
        c.resolver = ApfResolver(settings, _OpaqueFuzzy(weights) if opaque else weights)
        runs.append(simulate(c, RigidBodyPlant(sc.robot), sc.trajectory, sc.q0, sc.qd0, 0.3, DT))
    fused, generic = runs
    np.testing.assert_allclose(fused.log.q, generic.log.q, atol=1e-10)
    np.testing.assert_allclose(fused.log.w, generic.log.w, atol=1e-10)
    np.testing.assert_allclose(fused.log.e_n, generic.log.e_n, atol=1e-10)
