"""The compiled simulation loop's Python side: pack the run, call sim.compiled_loop.run_loop.

``simulate(engine="auto")`` (sim/loop.py) takes this path when the run has a
packed form:

* controller: a :class:`TaskSpaceController` (exactly that class: a subclass
  may change ``step``) whose resolver has a compiled kernel (every built-in
  method: ``kernel_spec``), whose subtasks and task the packer takes (joint
  limits (62), manipulability (63), distance blocks; a position or a pose
  task), on a serial chain (control.pack);
* plant: :class:`RigidBodyPlant` (any substeps, its own model) or
  :class:`KinematicPlant`;
* monitor: :class:`SafetyMonitor`, :class:`CollisionMonitor` (when its
  geometry has the distance kernels' primitives) or none; any trajectory
  (sampled at the control instants before the run).

Anything else (a user's resolver, weight policy, subtask or plant, MuJoCo)
runs on the Python loop, which calls the same stage kernels. The control step
is the real-time API's (control.realtime_step), on one buffer laid out as
``RealtimeController``'s.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from selfmotion.control.pack import PackedController, PackedPlant, pack_controller, pack_plant
from selfmotion.core import status as S
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.status import MESSAGES
from selfmotion.core.validation import FloatArray
from selfmotion.core.workspace import workspace
from selfmotion.robot.chain import SerialChain
from selfmotion.sim.log import RunLog
from selfmotion.sim.plant import KinematicPlant, RigidBodyPlant
from selfmotion.sim.safety import (
    CollisionMonitor,
    SafetyMonitor,
    StopEvent,
    command_stop,
    input_stop,
)

if TYPE_CHECKING:
    from selfmotion.control.torque import TaskSpaceController
    from selfmotion.scenarios.trajectory import Trajectory
    from selfmotion.sim.plant import Plant

__all__ = [
    "Setup",
    "monitor_vectors",
    "prepare",
    "sample_trajectory",
    "shares_frames",
    "simulate_compiled",
    "stop_from_code",
]


@dataclass(frozen=True)
class Setup:
    """A run's packed controller and plant."""

    controller: PackedController
    plant: PackedPlant
    dynamic: bool
    substeps: int


def prepare(
    controller: TaskSpaceController, plant: Plant, monitor: SafetyMonitor | None
) -> Setup | str:
    """What the compiled run needs, or why this configuration has no compiled form."""
    from selfmotion.control.torque import TaskSpaceController

    if type(controller) is not TaskSpaceController:
        return f"the controller is a {type(controller).__name__}, not a TaskSpaceController"
    packed = pack_controller(controller)
    if isinstance(packed, str):
        return packed
    if type(plant) not in (RigidBodyPlant, KinematicPlant):
        return f"the plant {type(plant).__name__} has no compiled form"
    if monitor is not None and type(monitor) not in (SafetyMonitor, CollisionMonitor):
        return f"the monitor {type(monitor).__name__} has no compiled form"
    if isinstance(monitor, CollisionMonitor) and monitor.distances.k > 0:
        if monitor.distances.backend != "kernel":
            return (
                "the CollisionMonitor's geometry has no compiled form: "
                f"{monitor.distances.kernel_reason}"
            )
        try:
            SerialChain.from_model(monitor.distances.robot)
        except SelfmotionError as exc:
            return str(exc)
    dynamic = isinstance(plant, RigidBodyPlant)
    try:
        packed_plant = pack_plant(
            plant.model if isinstance(plant, RigidBodyPlant) else controller.model
        )
    except SelfmotionError as exc:
        return str(exc)
    substeps = plant.substeps if isinstance(plant, RigidBodyPlant) else 1
    return Setup(packed, packed_plant, dynamic, substeps)


def shares_frames(controller: PackedController, plant: PackedPlant) -> bool:
    """Whether the plant's packed chain is the controller's (run_loop's shared_frames)."""
    from selfmotion.control import pack as P

    start = int(controller.ip[P.I_CHAIN])
    block = controller.fp[start : start + plant.fp.size]
    return bool(block.size == plant.fp.size and np.array_equal(block, plant.fp))


def sample_trajectory(trajectory: Trajectory, times: FloatArray) -> tuple[FloatArray, FloatArray]:
    """x_d and xd_d at every time (rows), through the trajectory's ``sample`` if it has one."""
    sample = getattr(trajectory, "sample", None)
    if sample is not None:
        xs, xds = sample(times)
        return np.ascontiguousarray(xs, dtype=float), np.ascontiguousarray(xds, dtype=float)
    rows = [trajectory(float(t)) for t in times]
    return (
        np.ascontiguousarray([r[0] for r in rows], dtype=float),
        np.ascontiguousarray([r[1] for r in rows], dtype=float),
    )


def simulate_compiled(
    setup: Setup,
    controller: TaskSpaceController,
    plant: Plant,
    trajectory: Trajectory,
    q0: FloatArray,
    qd0: FloatArray,
    t_final: float,
    dt: float,
    monitor: SafetyMonitor | None,
) -> tuple[RunLog, StopEvent | None]:
    """The run of ``simulate`` on the compiled loop with the ``setup`` :func:`prepare` made.

    Returns the truncated log and the stop event (None if the run completed).
    On return the plant holds the final state, and the controller's and the
    resolver's ``memory`` the state the Python loop would leave.
    """
    from selfmotion.control.kernel_pointer import kernel_addresses
    from selfmotion.control.prewarm import wait_for
    from selfmotion.control.realtime_step import (
        BUFFER_FIELDS,
        buffer_layout,
        realtime_step,
    )
    from selfmotion.control.step import output_size
    from selfmotion.core.interrupts import deferred_sigint
    from selfmotion.sim.compiled_loop import loop_for
    from selfmotion.sim.monitor_kernels import M_CONTACT

    pc = setup.controller
    n, nb = pc.n, pc.n_beta
    steps = round(t_final / dt)
    # one instant past t_final, for the terminal row of a stop in the last step
    xs_d, xds_d = sample_trajectory(trajectory, np.arange(steps + 2, dtype=float) * dt)
    log = RunLog.allocate(steps + 2, n, nb)
    e_rot = np.full((steps + 2, 3), np.nan)  # a task with an orientation logs it
    pose = not controller.task.is_position
    controller.reset()
    plant.reset(q0, qd0)
    mon = monitor
    limit = mon.torque_limit if mon is not None and mon.torque_limit is not None else np.zeros(n)
    bounds = np.concatenate(
        [
            mon.lower if mon is not None else np.zeros(n),
            mon.upper if mon is not None else np.zeros(n),
            limit,
        ]
    )
    bounds, flags = monitor_vectors(mon, n, bounds)
    run_loop = loop_for(bool(flags[M_CONTACT]), setup.plant.prismatic)
    # the control step: the real-time step of the controller's flags (control.realtime_step)
    spec = pc.spec()
    step = realtime_step(spec)
    wait_for(pc.kernel)  # a child compiling it on the other core (control.prewarm) finishes first
    # the memory starts at zero, as controller.reset() leaves it (buffer_layout's zeros)
    ws_size = workspace(n, nb, 6 if pose else 3).size
    buf, ip_buf = buffer_layout(pc.fp, pc.ip, pc.memory_size, ws_size, output_size(n, nb), dt,
                                setup.dynamic, kernel_addresses(pc.kernel))  # fmt: skip
    ends = ip_buf[-BUFFER_FIELDS : -BUFFER_FIELDS + 2]
    q = np.array(plant.q, dtype=float)
    qd = np.array(plant.qd, dtype=float)
    pp = setup.plant
    # Ctrl-C is held for the compiled call and delivered after it: a
    # KeyboardInterrupt raised inside numba's dispatcher (loading its cache,
    # boxing the results) surfaced as a SystemError. A second Ctrl-C aborts at
    # once (a cold compile takes over a minute).
    with deferred_sigint(patience=2):
        rows, code, joint, value, t_stop, distance = run_loop(
            step,
            buf,
            ip_buf,
            pp.fp,
            pp.ee_joint,
            np.concatenate([pp.viscous, pp.coulomb]),
            setup.substeps,
            shares_frames(pc, pp),
            q,
            qd,
            xs_d,
            xds_d,
            steps,
            bounds,
            flags,
            log.t,
            log.q,
            log.qd,
            log.qd_ref,
            log.tau,
            log.w,
            log.beta,
            log.x,
            log.x_d,
            log.e,
            log.e_n,
            e_rot,
        )
    mem = buf[ends[0] : ends[1]]
    if controller.task.has_orientation:
        log.e_rot = e_rot
    plant.q = q
    plant.qd = qd
    controller.memory[:] = mem[: n + 1]
    resolver: Any = controller.resolver  # a built-in method: pack_controller checked it
    resolver.memory = mem[n + 1 :].copy()
    log.truncate(int(rows))
    if code != S.OK and log.t[-1] == t_stop:  # the step itself stopped the run, no monitor
        k = int(rows) - 1
        if code == S.INVALID_STATE:
            refused = input_stop(float(t_stop), log.q[k], log.qd[k], xs_d[k], xds_d[k])
            if refused is not None:
                return log, refused
        if code == S.NON_FINITE:
            return log, command_stop(float(t_stop))
    if code == S.COLLISION:
        assert isinstance(mon, CollisionMonitor)
        return log, mon.stop(int(joint), float(value), float(distance), t_stop, t_stop + dt)
    return log, stop_from_code(int(code), int(joint), float(value), float(t_stop), dt, mon, limit)


def monitor_vectors(
    monitor: SafetyMonitor | None, n: int, bounds: FloatArray
) -> tuple[FloatArray, np.ndarray]:
    """(monitor, monitor_flags) of sim.compiled_loop.run_loop: the bounds [lower | upper |
    torque limit], then for a CollisionMonitor the margin, its arm's chain and
    its distance block (one group per monitored geometry pair)."""
    from selfmotion.control.pack import pack_chain
    from selfmotion.sim import monitor_kernels as L

    flags = np.zeros(L.MONITOR_FLAGS, dtype=np.int64)
    if monitor is None:
        return bounds, flags
    flags[L.M_HAS] = 1
    flags[L.M_TORQUE] = monitor.torque_limit is not None
    flags[L.M_JOINT] = monitor.stop_at_joint_limit
    if not isinstance(monitor, CollisionMonitor) or monitor.distances.k == 0:
        return bounds, flags
    dist = monitor.distances
    chain_fp, ee = pack_chain(SerialChain.from_model(dist.robot))
    block = dist.pack_block(np.arange(dist.k + 1), 0.0, 1.0)
    flags[L.M_CONTACT] = 1
    flags[L.M_CHAIN] = 3 * n + 1
    flags[L.M_EE] = ee
    flags[L.M_BLOCK] = 3 * n + 1 + chain_fp.size
    return np.concatenate([bounds, [monitor.margin], chain_fp, block]), flags


def stop_from_code(
    code: int,
    joint: int,
    value: float,
    t_stop: float,
    dt: float,
    monitor: SafetyMonitor | None,
    torque_limit: FloatArray,
) -> StopEvent | None:
    """The StopEvent for a compiled run's end code (None if it completed).

    The safety rules report the same codes (sim.safety.check_step), so a
    safety stop is described by sim.safety.stop_event and any other code by
    its status and message.
    """
    from selfmotion.sim.safety import stop_event

    if code == S.OK:
        return None
    safety = (S.NON_FINITE, S.TORQUE_LIMIT, S.JOINT_LIMIT_LOWER, S.JOINT_LIMIT_UPPER)
    if code in safety and monitor is not None:
        return stop_event(
            code, joint, value, t_stop, t_stop + dt, monitor.lower, monitor.upper, torque_limit
        )
    status = S.Status(code)
    return StopEvent(t_stop, status.reason, None, None, MESSAGES.get(status, status.reason))


