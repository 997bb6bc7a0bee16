"""A controller packed into flat arrays, for the compiled step.

numba pays for every argument at a call from Python (about 60 ns per array),
and a tuple of arrays costs as much as its items, so the compiled control
step takes a controller as two flat vectors: ``fp`` (float64 parameters) and
``ip`` (int64 header and codes). This module writes them; ``control.step``
reads them back as views (no copy, no allocation).

``ip`` header (indices below), then the subtask block kinds (one per block),
then each block's data offset in fp (-1 if none). ``fp`` holds, at the
offsets the header names: the arm (``unpack_chain``'s layout, 30 n + 15
floats, the joint kinds last),
friction (viscous, Coulomb), alpha (3), K (n), the subtask blocks' bounds
(lower n, upper n per block), the method's parameters, and the distance
blocks (obstacles, self-collision: geometry.block's flat block layout).

Controller memory ``mem`` (float64): [qd_ref of the previous step (n) |
has-previous flag (1) | the method's memory].
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from selfmotion.control.dispatch import make_spec
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.jit import njit
from selfmotion.robot import chain as ch
from selfmotion.robot.chain import SerialChain
from selfmotion.tasks.compiled import pack_task, task_region_size

if TYPE_CHECKING:
    from selfmotion.control.torque import TaskSpaceController
    from selfmotion.robot.model import RobotModel

__all__ = [
    "BLOCK_DISTANCE",
    "BLOCK_JOINT_LIMITS",
    "BLOCK_MANIPULABILITY",
    "HEADER",
    "I_ALPHA",
    "I_BOUNDS",
    "I_CHAIN",
    "I_EE_JOINT",
    "I_FEEDFORWARD",
    "I_FRICTION",
    "I_GAIN",
    "I_MEM_LEN",
    "I_MIDPOINT",
    "I_N",
    "I_NB",
    "I_NBLOCKS",
    "I_P_LEN",
    "I_P_OFF",
    "I_TASK",
    "PackedController",
    "PackedPlant",
    "chain_has_prismatic",
    "chain_size",
    "distance_scratch",
    "memory_size",
    "pack_chain",
    "pack_controller",
    "pack_plant",
    "rest_size",
    "same_kinematics",
    "unpack_chain",
]

# ip header
I_N = 0
I_NB = 1  # number of subtask functions
# ip[2] is unused: the method is chosen at compile time (control.dispatch)
I_P_OFF = 3  # method parameters in fp
I_P_LEN = 4
I_MEM_LEN = 5  # method memory length
I_FEEDFORWARD = 6
I_MIDPOINT = 7
I_NBLOCKS = 8
I_CHAIN = 9  # chain in fp
I_EE_JOINT = 10
I_FRICTION = 11  # viscous (n) then Coulomb (n) in fp
I_ALPHA = 12
I_GAIN = 13
I_BOUNDS = 14  # block bounds in fp
I_TASK = 15  # a pose task's block in fp (tasks.compiled.pack_task); 0: the paper's task
HEADER = 16

BLOCK_JOINT_LIMITS = 0
BLOCK_MANIPULABILITY = 1
BLOCK_DISTANCE = 2  # ObstacleSubtask / SelfCollisionSubtask (geometry.block)


def chain_size(n: int) -> int:
    """Floats of one packed chain."""
    return 30 * n + 15


def pack_chain(chain: SerialChain) -> tuple[np.ndarray, int]:
    """(floats, ee_joint) of a SerialChain, in the order ``unpack_chain`` reads."""
    a = chain.arrays
    parts = [a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[9], a[10], a[11]]
    flat = np.concatenate([np.ascontiguousarray(p, dtype=float).ravel() for p in parts])
    assert flat.size == chain_size(chain.n)
    return flat, int(a[8])


@njit(cache=True, inline="always", error_model="numpy")
def unpack_chain(fp: np.ndarray, off: int, ee_joint: int, n: int) -> ch.ChainArrays:
    """Views of a packed chain (control.pack.pack_chain) as the chain kernels' tuple."""
    o = off
    prot = fp[o : o + 9 * n].reshape((n, 3, 3))
    o += 9 * n
    ppos = fp[o : o + 3 * n].reshape((n, 3))
    o += 3 * n
    axis = fp[o : o + 3 * n].reshape((n, 3))
    o += 3 * n
    mass = fp[o : o + n]
    o += n
    com = fp[o : o + 3 * n].reshape((n, 3))
    o += 3 * n
    inertia = fp[o : o + 9 * n].reshape((n, 3, 3))
    o += 9 * n
    armature = fp[o : o + n]
    o += n
    gravity = fp[o : o + 3]
    o += 3
    ee_rot = fp[o : o + 9].reshape((3, 3))
    o += 9
    ee_trans = fp[o : o + 3]
    kind = fp[o + 3 : o + 3 + n]  # joint kinds (robot.chain.PRISMATIC)
    return (prot, ppos, axis, mass, com, inertia, armature, gravity, ee_joint, ee_rot, ee_trans, kind)  # noqa: E501


def chain_has_prismatic(chain: SerialChain) -> bool:
    """Whether a joint of ``chain`` is prismatic (its kind code, ChainArrays[11])."""
    return bool(np.any(np.asarray(chain.arrays[11]) != 0.0))


def same_kinematics(robot: RobotModel, chain: SerialChain) -> bool:
    """Whether ``robot`` has the joint placements and axes of ``chain`` (what the
    distance blocks read from the controller's frames)."""
    try:
        other = SerialChain.from_model(robot)
    except SelfmotionError:
        return False
    return other.n == chain.n and all(
        np.array_equal(other.arrays[i], chain.arrays[i]) for i in (0, 1, 2, 11)
    )


def rest_size(n: int, n_beta: int) -> int:
    """Scratch left to the subtask stage after the control step's own arrays
    (control.step.control_step_on: jac, axes, grad, qd_ref, qdd_ref, y_phi, v,
    the chain workspace)."""
    from selfmotion.core.workspace import workspace_size
    from selfmotion.robot.chain_kinematics import chain_workspace_size

    used = 6 * n + n_beta * n + 3 * n + 3 + int(chain_workspace_size(n))
    return workspace_size(n, n_beta) - used


def distance_scratch(blk: np.ndarray, n: int) -> int:
    """Scratch a distance block takes in the subtask stage: frames, joint Jacobian
    columns, then geometry.block.block_scratch_size."""
    from selfmotion.geometry import block as gb

    ng, nk, nbg = int(blk[gb.B_G]), int(blk[gb.B_K]), int(blk[gb.B_B])
    return gb.FRAME_STRIDE * (n + 1) + 6 * n + int(gb.block_scratch_size(ng, nk, nbg))


def memory_size(n: int, method_memory: int) -> int:
    """Length of a packed controller's memory."""
    return n + 1 + method_memory


@dataclass(frozen=True)
class PackedController:
    """A controller as the compiled step reads it (see the module docstring)."""

    fp: np.ndarray
    ip: np.ndarray
    n: int
    n_beta: int
    kernel: Any
    distance: bool
    memory_size: int
    manipulability: bool = True
    """A manipulability block (63) among the subtasks (the spec's m flag)."""
    prismatic: bool = True
    """The chain has a prismatic joint (the spec's j flag)."""
    pose: bool = True
    """A pose task (the spec's t flag)."""
    torque_map: bool = False
    """The kernel takes the step's torque map (the spec's r flag, methods.kernel)."""

    def spec(self, contact: bool = False) -> str:
        """The specialisation key of this controller (control.dispatch), with the
        monitor's contact rule on or off."""
        return make_spec(self.kernel, self.distance, contact, self.manipulability,
                         self.prismatic, self.pose, self.torque_map)  # fmt: skip


@dataclass(frozen=True)
class PackedPlant:
    """A rigid-body plant model: its packed chain, end-effector joint and friction."""

    fp: np.ndarray
    ee_joint: int
    viscous: np.ndarray
    coulomb: np.ndarray
    prismatic: bool = True
    """The chain has a prismatic joint (the spec's j flag)."""


def pack_plant(model: RobotModel) -> PackedPlant:
    chain = SerialChain.from_model(model)
    fp, ee = pack_chain(chain)
    return PackedPlant(fp, ee, chain.viscous.copy(), chain.coulomb.copy(),
                       chain_has_prismatic(chain))  # fmt: skip


def pack_controller(controller: TaskSpaceController) -> PackedController | str:
    """The packed form of ``controller``, or why it has none.

    A controller packs when its model is a serial revolute chain, its
    resolver has a compiled form (``kernel_spec``) and every subtask is a
    joint-limit (62), manipulability (63), obstacle or self-collision block
    (the last two when their geometry is made of the kernels' primitives and
    sits on the controller's own model).
    """
    from selfmotion.subtasks.joint_limits import JointLimitSubtask
    from selfmotion.subtasks.manipulability import ManipulabilitySubtask
    from selfmotion.subtasks.obstacles import ObstacleSubtask, SelfCollisionSubtask

    resolver = controller.resolver
    spec_fn = getattr(resolver, "kernel_spec", None)
    if spec_fn is None:
        return f"the resolver {getattr(resolver, 'name', resolver)!r} has no compiled form"
    model = controller.model
    n = model.n
    spec = spec_fn(n)
    if spec is None:
        return f"the resolver {resolver.name!r} has no compiled form in this configuration"
    kinds: list[int] = []
    bounds: list[np.ndarray] = []
    blocks: list[np.ndarray | None] = []
    geometry_robots: list[tuple[str, RobotModel]] = []
    for s in controller.subtasks:
        if type(s) is JointLimitSubtask:
            kinds.append(BLOCK_JOINT_LIMITS)
            bounds += [np.asarray(s.lower, dtype=float), np.asarray(s.upper, dtype=float)]
            blocks.append(None)
        elif type(s) is ManipulabilitySubtask:
            kinds.append(BLOCK_MANIPULABILITY)
            bounds += [np.zeros(n), np.zeros(n)]
            blocks.append(None)
        elif isinstance(s, (ObstacleSubtask, SelfCollisionSubtask)) and type(s) in (
            ObstacleSubtask,
            SelfCollisionSubtask,
        ):
            if s.block is None:
                return f"the subtask {s.name!r} has no compiled form: {s.compiled_reason}"
            geometry_robots.append((s.name, s.distances.robot))
            kinds.append(BLOCK_DISTANCE)
            bounds += [np.zeros(n), np.zeros(n)]
            blocks.append(s.block)
        else:
            return f"the subtask {getattr(s, 'name', s)!r} has no compiled form"
    try:
        chain = SerialChain.from_model(model)
    except SelfmotionError as exc:
        return str(exc)
    chain_fp, ee_joint = pack_chain(chain)
    for name, robot in geometry_robots:
        if robot is not model and not same_kinematics(robot, chain):
            return f"the subtask {name!r} hangs its geometry on another arm than the controller's"
    # the task gain: the resolver's settings', or a wrapper's own (the safety layer's inner)
    alpha_setting = getattr(resolver, "task_alpha", None)
    if alpha_setting is None:
        alpha_setting = getattr(getattr(resolver, "settings", None), "alpha", None)
    if alpha_setting is None:
        return f"the resolver {resolver.name!r} has no task gain alpha in its settings"
    alpha = np.broadcast_to(np.asarray(alpha_setting, dtype=np.float64), (3,))
    task = getattr(controller, "task", None)
    pose = task is not None and not task.is_position
    if task is not None and pose and task.size not in (3, 6) and not np.all(alpha == alpha[0]):
        return "a masked pose task needs one alpha, not one per axis"
    pieces: list[np.ndarray] = []
    offsets: dict[int, int] = {}
    cursor = 0
    for key, arr in (
        (I_CHAIN, chain_fp),
        (I_FRICTION, np.concatenate([chain.viscous, chain.coulomb])),
        (I_ALPHA, alpha),
        (I_GAIN, np.asarray(controller.gain, dtype=float)),
        (I_BOUNDS, np.concatenate(bounds) if bounds else np.zeros(0)),
        (I_P_OFF, np.asarray(spec.params, dtype=float).ravel()),
        (I_TASK, pack_task(task) if task is not None and pose else np.zeros(0)),
    ):
        offsets[key] = cursor
        pieces.append(np.ascontiguousarray(arr, dtype=float).ravel())
        cursor += pieces[-1].size
    n_beta = sum(s.size for s in controller.subtasks)
    for blk in blocks:
        if blk is not None and distance_scratch(blk, n) > rest_size(n, n_beta):
            return "a distance block needs more scratch than the step's workspace holds"
    # the kernel's scratch (a torque-keeping kernel's grows with its rows), after the
    # pose task's region when there is one (tasks.compiled)
    room = rest_size(n, n_beta) - (task_region_size(n) if pose else 0)
    if spec.scratch > room:
        return (
            f"the resolver {resolver.name!r} needs {spec.scratch} entries of scratch, more than "
            f"the step's workspace leaves it ({room})"
        )
    block_off = np.full(len(kinds), -1, dtype=np.int64)
    for b, blk in enumerate(blocks):
        if blk is not None:
            block_off[b] = cursor
            pieces.append(np.ascontiguousarray(blk, dtype=float))
            cursor += blk.size
    fp = np.concatenate(pieces)
    ip = np.zeros(HEADER + 2 * len(kinds), dtype=np.int64)
    ip[I_N] = n
    ip[I_NB] = n_beta
    ip[I_P_OFF] = offsets[I_P_OFF]
    ip[I_P_LEN] = np.asarray(spec.params).size
    ip[I_MEM_LEN] = spec.memory_size
    ip[I_FEEDFORWARD] = int(controller.gains.feedforward_acceleration)
    ip[I_MIDPOINT] = int(controller.gains.reference_hold == "midpoint")
    ip[I_NBLOCKS] = len(kinds)
    for key in (I_CHAIN, I_FRICTION, I_ALPHA, I_GAIN, I_BOUNDS):
        ip[key] = offsets[key]
    ip[I_EE_JOINT] = ee_joint
    ip[I_TASK] = offsets[I_TASK] if pose else 0
    ip[HEADER : HEADER + len(kinds)] = kinds
    ip[HEADER + len(kinds) :] = block_off
    return PackedController(
        fp=fp,
        ip=ip,
        n=n,
        n_beta=n_beta,
        kernel=spec.kernel,
        distance=BLOCK_DISTANCE in kinds,
        memory_size=memory_size(n, spec.memory_size),
        manipulability=BLOCK_MANIPULABILITY in kinds,
        prismatic=chain_has_prismatic(chain),
        pose=pose,
        torque_map=spec.torque_map,
    )
