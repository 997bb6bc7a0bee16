"""The compiled loop (sim/compiled.py) gives the Python loop's run, to round-off."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

from selfmotion.control.build import build_controller
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray
from selfmotion.methods.options import ControllerOptions
from selfmotion.robot.urdf import panda
from selfmotion.robot.wam import wam7
from selfmotion.scenarios.paper import Scenario, paper_scenario
from selfmotion.sim.log import _ARRAYS
from selfmotion.sim.loop import RunResult, simulate, simulate_scenario
from selfmotion.sim.plant import KinematicPlant, Plant, RigidBodyPlant
from selfmotion.sim.safety import SafetyMonitor


def _both(
    sc: Scenario,
    kind: str,
    options: ControllerOptions,
    make_plant: object,
    mode: str = "dynamic",
    torque_limit: FloatArray | None = None,
) -> tuple[RunResult, RunResult, Plant, Plant]:
    runs, plants = [], []
    for engine in ("python", "compiled"):
        controller = build_controller(sc, kind, options)  # type: ignore[arg-type]
        plant = make_plant()  # type: ignore[operator]
        monitor = SafetyMonitor(sc.robot.lower, sc.robot.upper, torque_limit)
        runs.append(simulate_scenario(sc, controller, plant, monitor, mode, engine=engine))
        plants.append(plant)
    return runs[0], runs[1], plants[0], plants[1]


def _assert_same(a: RunResult, b: RunResult, atol: float = 1e-9, rtol: float = 0.0) -> None:
    assert a.log.meta["engine"] == "python" and b.log.meta["engine"] == "compiled"
    assert a.status == b.status
    assert a.log.t.size == b.log.t.size
    for name in _ARRAYS:
        np.testing.assert_allclose(
            getattr(b.log, name), getattr(a.log, name), atol=atol, rtol=rtol, err_msg=name
        )
    if a.stop is None:
        assert b.stop is None
    else:
        assert b.stop is not None
        assert (b.stop.reason, b.stop.joint, b.stop.detail) == (
            a.stop.reason,
            a.stop.joint,
            a.stop.detail,
        )
        assert b.stop.time == pytest.approx(a.stop.time, abs=2e-9)


CASES = {
    "conventional_stops_at_q1": ("conventional", ControllerOptions(), 0.7),
    "proposed_eq45_stops_at_q1": ("proposed", ControllerOptions(), 0.7),
    "proposed_sec51_completes": ("proposed", ControllerOptions(projection="sec51"), 1.5),
    "every_other_choice": (
        "proposed",
        ControllerOptions(
            projection="sec51",
            w_iterations=2,
            membership="gaussian",
            grid_points=201,
            feedforward_acceleration=False,
            reference_hold="zoh",
        ),
        0.8,
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_compiled_equals_python(case: str, mode: str) -> None:
    kind, options, t_final = CASES[case]
    sc = paper_scenario().with_(t_final=t_final)
    make = (lambda: RigidBodyPlant(sc.robot)) if mode == "dynamic" else (lambda: KinematicPlant(7))
    a, b, pa, pb = _both(sc, kind, options, make, mode)
    _assert_same(a, b)
    np.testing.assert_allclose(pb.q, pa.q, atol=1e-9)
    np.testing.assert_allclose(pb.qd, pa.qd, atol=1e-9)


def test_fuzzy_inputs_in_degrees_per_second() -> None:
    # With deg/s inputs the discrete loop is chaotic (the weights chatter): a
    # 1e-15 change of q0 reaches 1e-7 in W within 20 steps on the Python loop
    # alone (docs/benchmark.md), so the engines are compared over 8 steps.
    sc = paper_scenario().with_(t_final=0.008)
    options = ControllerOptions(projection="sec51", fuzzy_input_scale=180.0 / np.pi)
    a, b, _, _ = _both(sc, "proposed", options, lambda: RigidBodyPlant(sc.robot))
    _assert_same(a, b)
    degrees = a.log.w
    radians = _both(
        sc, "proposed", ControllerOptions(projection="sec51"), lambda: RigidBodyPlant(sc.robot)
    )[0].log.w
    assert np.abs(degrees[1:] - radians[1:]).max() > 1e-3  # the scale reached the kernel


def test_substeps_and_a_plant_model_other_than_the_controllers() -> None:
    sc = paper_scenario().with_(t_final=0.4)
    other = wam7(rotor_inertia=False)  # the plant lacks the rotor inertia the controller models
    a, b, _, _ = _both(sc, "proposed", ControllerOptions(), lambda: RigidBodyPlant(other, 3))
    _assert_same(a, b)
    # the mismatch is real: the run differs from one on the controller's own model
    own = _both(sc, "proposed", ControllerOptions(), lambda: RigidBodyPlant(sc.robot, 3))[1]
    assert np.abs(own.log.q - b.log.q).max() > 1e-4


def test_torque_limit_stop() -> None:
    sc = paper_scenario().with_(t_final=0.3)
    limit = np.full(7, 30.0)
    a, b, _, _ = _both(
        sc,
        "conventional",
        ControllerOptions(),
        lambda: RigidBodyPlant(sc.robot),
        torque_limit=limit,
    )
    assert a.stop is not None and a.stop.reason == "torque_limit"
    _assert_same(a, b)


def test_singular_start() -> None:
    sc = paper_scenario().with_(q0=np.zeros(7), t_final=0.1)
    a, b, _, _ = _both(sc, "proposed", ControllerOptions(), lambda: RigidBodyPlant(sc.robot))
    assert a.stop is not None and a.stop.reason == "singular"
    _assert_same(a, b)


@dataclass(frozen=True)
class _Circle:
    """A trajectory with no ``sample`` method: the compiled loop calls it per step."""

    centre: tuple[float, float, float]
    radius: float

    def __call__(self, t: float) -> tuple[FloatArray, FloatArray]:
        c = np.asarray(self.centre)
        return (
            c + self.radius * np.array([np.cos(t), np.sin(t), 0.0]),
            self.radius * np.array([-np.sin(t), np.cos(t), 0.0]),
        )


def test_another_arm_and_a_plain_trajectory() -> None:
    robot = panda()
    q0 = 0.5 * (robot.lower + robot.upper)
    x0 = robot.kinematics(q0).x
    sc = paper_scenario().with_(
        robot=robot,
        q0=q0,
        trajectory=_Circle((x0[0] - 0.05, x0[1], x0[2]), 0.05),
        t_final=0.5,
    )
    a, b, _, _ = _both(sc, "proposed", ControllerOptions(), lambda: RigidBodyPlant(robot))
    assert a.status == "completed"
    _assert_same(a, b)


def test_configurations_without_a_compiled_form() -> None:
    sc = paper_scenario().with_(t_final=0.05)
    controller = build_controller(sc, "dls")
    inner = controller.resolver

    class UserResolver:  # a user's method: a Python object without a compiled kernel
        name = "mine"

        def reset(self) -> None:
            inner.reset()

        def resolve(self, inp: Any) -> Any:
            return inner.resolve(inp)

    controller.resolver = UserResolver()
    plant = RigidBodyPlant(sc.robot)
    auto = simulate_scenario(sc, controller, plant)
    assert auto.log.meta["engine"] == "python"
    with pytest.raises(SelfmotionError, match="no compiled loop for this run: the resolver 'mine'"):
        simulate_scenario(sc, controller, plant, engine="compiled")
    with pytest.raises(SelfmotionError, match="unknown engine 'fast'"):
        simulate(
            controller,
            plant,
            sc.trajectory,
            sc.q0,
            sc.qd0,
            0.01,
            sc.dt,
            engine="fast",  # type: ignore[arg-type]
        )


def test_the_loop_choice_reaches_the_run() -> None:
    from selfmotion.cli import build_parser
    from selfmotion.commands.common import controller_options
    from selfmotion.sim.run import run_scenario

    sc = paper_scenario().with_(t_final=0.02)
    assert run_scenario(sc, "proposed").log.meta["engine"] == "compiled"
    forced = run_scenario(sc, "proposed", options=ControllerOptions(loop="python"))
    assert forced.log.meta["engine"] == "python"
    args = build_parser().parse_args(["reproduce", "--loop", "python"])
    assert controller_options(args).loop == "python"


@dataclass(frozen=True)
class _BreaksAt:
    """The paper's figure-eight until ``t_break``, then NaN."""

    inner: object
    t_break: float

    def __call__(self, t: float) -> tuple[FloatArray, FloatArray]:
        x, xd = self.inner(t)  # type: ignore[operator]
        if t >= self.t_break:
            return np.full(3, np.nan), np.full(3, np.nan)
        return x, xd


def test_a_non_finite_target_is_refused_by_both_loops_with_a_status() -> None:
    """A trajectory that turns NaN stops the run at that step, before any command is formed
    from it (the real-time step's input check), on both loops alike."""
    base = paper_scenario()
    sc = base.with_(trajectory=_BreaksAt(base.trajectory, 0.005), t_final=0.05)
    a, b, _, _ = _both(sc, "proposed", ControllerOptions(), lambda: RigidBodyPlant(sc.robot))
    assert a.stop is not None and a.stop.reason == "invalid_state"
    assert a.stop.time == pytest.approx(0.005)
    assert "desired trajectory" in a.stop.detail and "0.0050 s" in a.stop.detail
    assert np.isfinite(a.log.q).all() and np.isfinite(a.log.tau[:-1]).all()
    assert (a.log.tau[-1] == 0.0).all() and np.isnan(a.log.beta[-1]).all()
    _assert_same(a, b)


@dataclass
class _Absurd:
    """The paper's figure-eight with a finite but absurd desired velocity from ``t_from``."""

    inner: object
    t_from: float

    def __call__(self, t: float) -> tuple[FloatArray, FloatArray]:
        x, xd = self.inner(t)  # type: ignore[operator]
        return x, (np.full(3, 1.7e308) if t >= self.t_from else xd)


def test_a_non_finite_command_stops_both_loops_with_a_zero_command() -> None:
    """A finite but absurd input (xd_d = 1.7e308 m/s: the command overflows) gives a
    non-finite torque: both loops stop at that step with NON_FINITE, log a zero command
    and x, e, beta as sensed, and leave the controller's memory cleared."""
    base = paper_scenario()
    sc = base.with_(trajectory=_Absurd(base.trajectory, 0.005), t_final=0.05)
    a, b, _, _ = _both(sc, "proposed", ControllerOptions(), lambda: RigidBodyPlant(sc.robot))
    assert a.stop is not None and a.stop.reason == "non_finite"
    assert a.stop.time == pytest.approx(0.005) and "command came out non-finite" in a.stop.detail
    assert (a.log.tau[-1] == 0.0).all() and (a.log.qd_ref[-1] == 0.0).all()
    assert np.isfinite(a.log.x[-1]).all() and np.isfinite(a.log.beta[-1]).all()
    assert np.isfinite(a.log.tau[:-1]).all()
    _assert_same(a, b)


@pytest.mark.slow
@pytest.mark.parametrize(
    "method",
    [
        "conventional",
        "proposed",
        "proposed_sec51",
        "gradient_projection",
        "wln",
        "wln_nullspace",
        "dls",
        "task_priority",
        "qp",
    ],
)
def test_every_builtin_method_gives_the_same_run_on_both_loops(method: str) -> None:
    """Two benchmark scenarios (one ends at a joint limit for several methods), 1.5 s."""
    from selfmotion.scenarios.generate import GeneratorSettings, generate_scenario

    robot = wam7()
    for index in (2, 4):
        sc = generate_scenario(robot, 0, index, GeneratorSettings(t_final=1.5))
        runs = []
        for engine in ("python", "compiled"):
            controller = build_controller(sc, method)
            monitor = SafetyMonitor(robot.lower, robot.upper)
            plant = RigidBodyPlant(robot, sc.plant_substeps)
            runs.append(simulate_scenario(sc, controller, plant, monitor, engine=engine))
        # The two loops differ by round-off (Pinocchio's and the chain's kinematics
        # and dynamics). Two methods amplify it, measured and explained:
        # * qp: its Hessian J^T J + 1e-6 I has condition ~1e6, so round-off in J
        #   moves the solution ~1e-10, and the M qdd_ref feed-forward multiplies
        #   that by 1/dt;
        # * wln, wln_nullspace: in the last steps before scenario 2's q4 stop the
        #   Chan-Dubey weight passes 1e4 (up to 3e5) and J_w+ becomes that
        #   ill-conditioned while the arm runs into the limit at up to 200 rad/s.
        #   Before that the loops agree to 1e-8 (tau, through 1/dt); there, q differs by up to 2e-6
        #   rad, and the stop (reason, joint) is the same, its time within 2e-9 s.
        a, b = runs
        if method.startswith("wln") and a.stop is not None:
            well = int(np.argmax(np.max(a.log.w, axis=1) > 1e4))
            assert 0 < well < a.log.t.size - 1
            for name in _ARRAYS:
                np.testing.assert_allclose(
                    getattr(b.log, name)[:well], getattr(a.log, name)[:well], atol=1e-8, rtol=1e-8
                )
            assert b.stop is not None and (b.stop.reason, b.stop.joint) == (
                a.stop.reason,
                a.stop.joint,
            )
            assert b.stop.time == pytest.approx(a.stop.time, abs=2e-9)
        else:
            _assert_same(a, b, atol=1e-6 if method == "qp" else 1e-9)
