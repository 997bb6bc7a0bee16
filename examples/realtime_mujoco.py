"""The proposed controller in a 1 kHz real-time loop, driving the MuJoCo WAM.

This is how the controller sits in a robot's control loop: every millisecond
read the joint encoders (q, qd), ask :class:`selfmotion.control.realtime.RealtimeController`
for the joint torques, send them to the motors. Here the "robot" is the
MuJoCo model of the WAM (``selfmotion.mujoco``: encoders of 4096 counts per
motor turn, a filtered velocity, Coulomb friction), stepped with the torque
held for the millisecond (``velocity_loop="digital"``: the whole torque comes
from the controller, nothing is closed faster than 1 kHz), and watched by the
WAM's safety system (the 3.91 A motor-current fault, the joint-limit stop).

The loop body is what you would write against a real arm's driver::

    tau = rc.step(t, q, qd, x_d, xd_d)    # float64 array, N m per joint

``rc.status`` tells whether the controller could form a command (a
singular Jacobian, for instance, is a status, not an exception).

What to expect: with a torque-only interface the whole of (41), K r
included, is held for the millisecond, and the paper's K = 40 N m s/rad is
far too stiff for the WAM's wrist (M_77 ~ 4e-4 kg m^2: a held K is stable
only for dt K / M_77 < 2, here ~100; docs/experiment.md, "digital loop"), so
the example caps K per joint at 0.5 M_ii / dt (``capped_gains``, the rule of
``selfmotion experiment --gain-cap``). With that, Chan-Dubey's WLN tracks the
paper's figure-eight for the 10 s inside the limits (final error ~8 mm on
this plant, with its friction and encoders); the paper's proposed controller
runs into the q1 limit at ~0.53 s on it, as in docs/experiment.md.
``selfmotion experiment`` closes K r in a fast inner servo instead
(``--velocity-loop analog``, its default).

    python examples/realtime_mujoco.py [--t-final S] [--view] [--port P] [--cpu N]

``--view`` streams the loop into the browser viewer (selfmotion.viewer.LiveViewer,
``pip install 'selfmotion[view]'``): a separate process shows the latest state at
30 Hz; the loop only hands it a copy of the state 30 times a second
(docs/viewer.md has the measured cost on the step time).

``--cpu N`` runs the loop on core N only and the viewer on the other cores, as a
controller PC keeps its loop's core to itself (Linux). A browser on the same
machine should stay off core N too (``taskset -c`` the others when starting it);
docs/viewer.md has the step times with and without that.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import numpy as np

from selfmotion.control.realtime import RealtimeController
from selfmotion.core.errors import SelfmotionError
from selfmotion.mujoco.mjcf import build_wam7_model
from selfmotion.mujoco.plant import MujocoPlant
from selfmotion.mujoco.run import capped_gains
from selfmotion.mujoco.safety import WamSafetySystem
from selfmotion.scenarios import paper_scenario

RATE_HZ = 1000.0
METHOD = "wln"  # any registered method with a compiled step
GAIN_CAP = 0.5  # K_i <= 0.5 M_ii / dt, the bound `selfmotion experiment --gain-cap` uses


@dataclass
class TorqueCommand:
    """What the MuJoCo plant reads from a command in its digital velocity loop."""

    tau: np.ndarray


def main(
    t_final: float = 2.0, view: bool = False, port: int = 8080, cpu: int | None = None
) -> None:
    # check the core first, so a bad one is refused before anything is built; pin
    # after the viewer has started (it may run only where this process may)
    others = None
    if cpu is not None:
        from selfmotion.viewer.live import allowed_cpus, check_cpus

        others = allowed_cpus() - check_cpus({cpu}, "--cpu")
        if view and not others:
            raise SystemExit(f"--cpu {cpu}: no other core is left for the viewer")

    dt = 1.0 / RATE_HZ
    scenario = paper_scenario(dt=dt).with_(t_final=t_final)
    robot = scenario.robot
    # A torque held for 1 ms is stable for dt K_i / M_ii < 2: cap K at the wrist.
    rc = RealtimeController(scenario, METHOD, gain=capped_gains(scenario, GAIN_CAP))

    substeps = 2  # MuJoCo steps per control period (0.5 ms each)
    plant = MujocoPlant(build_wam7_model(timestep=dt / substeps), substeps, velocity_loop="digital")
    safety = WamSafetySystem(plant, robot.lower, robot.upper, fault_filter=0.05)
    plant.reset(scenario.q0, scenario.qd0)
    rc.reset(scenario.q0)

    viewer = None
    if view:
        from selfmotion.viewer import LiveViewer

        path = np.array([scenario.trajectory(t)[0] for t in np.linspace(0.0, t_final, 400)])
        viewer = LiveViewer(
            "wam", n=robot.n, n_beta=rc.n_beta, port=port, desired=path, cpus=others
        )
        print(f"live viewer: open {viewer.url}", flush=True)
    if cpu is not None:
        from selfmotion.viewer.live import pin_this_process

        pin_this_process({cpu})
        print(f"loop pinned to core {cpu}" + (f", viewer to {sorted(others)}" if view else ""))

    steps = round(t_final / dt)
    compute = np.zeros(steps)
    loop = np.zeros(steps)  # the whole period's work: read, step, push, apply, check
    stop = None
    t = 0.0
    for k in range(steps):
        t = k * dt
        begin = time.perf_counter()
        q, qd = plant.q, plant.qd  # what the encoders report
        x_d, xd_d = scenario.trajectory(t)
        start = time.perf_counter()
        tau = rc.step(t, q, qd, x_d, xd_d)
        compute[k] = time.perf_counter() - start
        if viewer is not None:  # never blocks; copies 30 times a second
            viewer.push(t, q, x=rc.x, x_d=x_d, tau=tau, w=rc.w, e=rc.e, beta=rc.beta)
        plant.apply(TorqueCommand(tau), dt)  # type: ignore[arg-type]
        stop = safety.check(t, q, t + dt, plant.q, tau)
        loop[k] = time.perf_counter() - begin
        if stop is not None:
            break
    if viewer is not None:
        viewer.close()
    x = robot.kinematics(plant.true_q).x
    error = np.linalg.norm(scenario.trajectory(t + dt)[0] - x)
    used = compute[1 : k + 1] * 1e6 if k >= 1 else compute[:1] * 1e6  # after the first call
    print(f"controller status: {rc.status.name}")
    print("safety: " + ("no stop" if stop is None else f"{stop.reason} at {stop.time:.3f} s"))
    print(f"ran {t + dt:.3f} s at {RATE_HZ:g} Hz; |e| at the end {error * 1e3:.2f} mm")
    print(
        f"controller step (after the first): median {np.median(used):.0f} us, "
        f"max {used.max():.0f} us of the {dt * 1e6:.0f} us period"
    )
    whole = loop[1 : k + 1] * 1e6 if k >= 1 else loop[:1] * 1e6
    misses = int((whole > dt * 1e6).sum())
    print(
        f"loop body (step, push, plant, safety): median {np.median(whole):.1f} us, "
        f"p99 {np.percentile(whole, 99):.1f} us, {misses} over the {dt * 1e6:.0f} us period"
        + (" (viewer attached)" if view else "")
    )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--t-final", type=float, default=2.0, help="run length in s (default 2)")
    parser.add_argument("--view", action="store_true", help="stream the loop into the viewer")
    parser.add_argument("--port", type=int, default=8080, help="viewer port (default 8080)")
    parser.add_argument(
        "--cpu",
        type=int,
        default=None,
        help="run the loop on this core only, the viewer on the others",
    )
    args = parser.parse_args()
    try:
        main(args.t_final, args.view, args.port, args.cpu)
    except SelfmotionError as exc:
        raise SystemExit(f"realtime_mujoco: {exc}") from None
