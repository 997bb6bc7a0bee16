"""Your own arm from a URDF file: the Franka Panda, two registered methods compared.

Loads the Panda's URDF (shipped by the ``example-robot-data`` package:
``pip install 'selfmotion[arms]'``) through the arm catalogue, with the task
point at the ``panda_hand_tcp`` frame; any URDF path works the same way
(``load_arm("my_arm.urdf", ee_frame="tool0")``). It then draws a random but
reachable scenario for that arm (seeded: the same every time), runs the
proposed fuzzy weighted controller and damped least squares on it, and prints
how each run ended, its final tracking error and its closest approach to a
joint limit.

    python examples/own_urdf_arm.py [--t-final S] [--seed N]
"""

from __future__ import annotations

import argparse

import numpy as np

from selfmotion.control.build import build_controller
from selfmotion.robot.catalogue import load_arm, urdf_path
from selfmotion.scenarios.generate import GeneratorSettings, generate_scenario
from selfmotion.sim.loop import simulate_scenario
from selfmotion.sim.plant import RigidBodyPlant
from selfmotion.sim.safety import SafetyMonitor

METHODS = ("proposed", "dls")


def main(t_final: float = 4.0, seed: int = 0) -> None:
    urdf = urdf_path("panda")  # or the path of your own URDF file
    robot = load_arm(urdf, ee_frame="panda_hand_tcp")
    print(f"{robot.name}: {robot.n} joints from {urdf.name}")
    scenario = generate_scenario(robot, seed, 0, GeneratorSettings(t_final=t_final))
    print(f"scenario {scenario.name}, {scenario.t_final:g} s")
    for method in METHODS:
        controller = build_controller(scenario, method)
        plant = RigidBodyPlant(robot, scenario.plant_substeps)
        monitor = SafetyMonitor(robot.lower, robot.upper)
        result = simulate_scenario(scenario, controller, plant, monitor, "dynamic")
        log = result.log
        margin = np.min(np.minimum(log.q - robot.lower, robot.upper - log.q))
        stop = "" if result.stop is None else f" ({result.stop.reason} at {result.stop.time:.3f} s)"
        print(
            f"{method:>10}: {result.status}{stop}, final |e| = "
            f"{np.linalg.norm(log.e[-1]) * 1e3:.2f} mm, min limit margin {margin:.3f} rad"
        )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--t-final", type=float, default=4.0, help="run length in s (default 4)")
    parser.add_argument("--seed", type=int, default=0, help="scenario seed (default 0)")
    args = parser.parse_args()
    main(args.t_final, args.seed)
