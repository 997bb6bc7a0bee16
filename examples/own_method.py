"""Your own redundancy-resolution method: a Resolver, registered and run.

``JointCentering`` tracks the task with the pseudo-inverse and spends the
null space on pulling every joint towards the middle of its range,

    qd_ref = J^+ (xd_d + alpha e) + (I - J^+ J) k (q_mid - q),

the textbook gradient-projection method with a plain quadratic cost. It is
registered under "joint_centering" with
:func:`selfmotion.methods.registry.register`, so ``selfmotion benchmark
--controllers joint_centering`` (in a script that imports this module) and
:func:`~selfmotion.control.build.build_controller` know it; here it
runs on the paper's scenario next to the conventional APF controller.

    python examples/own_method.py [--t-final S]
"""

from __future__ import annotations

import argparse

import numpy as np

from selfmotion.control.build import build_controller
from selfmotion.methods import registry
from selfmotion.methods.base import Resolution, ResolverInput
from selfmotion.scenarios import Scenario, paper_scenario
from selfmotion.sim.loop import simulate_scenario
from selfmotion.sim.plant import RigidBodyPlant
from selfmotion.sim.safety import SafetyMonitor


class JointCentering:
    """Pseudo-inverse tracking plus a null-space pull towards mid-range."""

    name = "joint_centering"

    def __init__(self, lower: np.ndarray, upper: np.ndarray, alpha: float, k: float) -> None:
        self.mid = 0.5 * (lower + upper)
        self.alpha = alpha  # 1/s, task error gain
        self.k = k  # 1/s, null-space gain

    def reset(self) -> None:
        """No memory between steps."""

    def resolve(self, inp: ResolverInput) -> Resolution:
        jac = inp.kin.jacobian
        pinv = np.linalg.pinv(jac)
        n = jac.shape[1]
        task = pinv @ (inp.xd_d + self.alpha * inp.e)
        null = (np.eye(n) - pinv @ jac) @ (self.k * (self.mid - inp.q))
        return Resolution(qd_ref=task + null, w=np.ones(n), e_n=np.zeros(n))


def factory(scenario: Scenario) -> JointCentering:
    robot = scenario.robot
    return JointCentering(robot.lower, robot.upper, alpha=float(np.min(scenario.alpha)), k=2.0)


def main(t_final: float | None = None) -> None:
    if "joint_centering" not in registry.names():
        registry.register("joint_centering", factory, "pseudo-inverse + joint centering")
    scenario = paper_scenario()
    if t_final is not None:
        scenario = scenario.with_(t_final=t_final)
    robot = scenario.robot
    for method in ("conventional", "joint_centering"):
        controller = build_controller(scenario, method)
        plant = RigidBodyPlant(robot, scenario.plant_substeps)
        result = simulate_scenario(
            scenario, controller, plant, SafetyMonitor(robot.lower, robot.upper)
        )
        stop = result.stop
        outcome = "completed" if stop is None else f"{stop.reason} at {stop.time:.4f} s"
        error = np.linalg.norm(result.log.e[-1]) * 1e3
        print(f"{method:>16}: {outcome}, final |e| = {error:.2f} mm")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--t-final", type=float, help="run length in s (default: the paper's 10)")
    main(parser.parse_args().t_final)
