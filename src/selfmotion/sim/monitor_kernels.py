"""The compiled loop's safety monitor in numbers: its vectors' layout and its distances.

The collision rule (sim.safety.CollisionMonitor) rides in the monitor
vectors of the compiled loop (sim.compiled_loop): monitor = [lower (n) |
upper (n) | torque limit (n) | margin (1) | the monitor's chain | its distance
block (geometry.block, one group per geometry pair)], monitor_flags = [has
monitor, check torque, stop at joint limit, check contact, chain offset, chain
end-effector joint, block offset] (sim.compiled.monitor_vectors packs them).
"""

from __future__ import annotations

import numpy as np
from numba.extending import overload

from selfmotion.control.dispatch import literal_spec
from selfmotion.control.step import unpack_chain
from selfmotion.core.jit import njit
from selfmotion.geometry import block as gb
from selfmotion.geometry import pairs as gp
from selfmotion.robot import chain_kinematics as ck

__all__ = [
    "MONITOR_FLAGS",
    "M_BLOCK",
    "M_CHAIN",
    "M_CONTACT",
    "M_EE",
    "M_HAS",
    "M_JOINT",
    "M_TORQUE",
    "contact_distances",
    "monitor_distances",
]

# monitor_flags entries
M_HAS = 0
M_TORQUE = 1
M_JOINT = 2
M_CONTACT = 3
M_CHAIN = 4
M_EE = 5
M_BLOCK = 6
MONITOR_FLAGS = 7


@njit(cache=True, error_model="numpy")
def monitor_distances(
    monitor: np.ndarray, flags: np.ndarray, q: np.ndarray, mws: np.ndarray, d: np.ndarray
) -> None:
    """d = the distance of every monitored geometry pair at q (m), through the
    monitor's chain frames and geometry.block.pair_distances_into; mws scratch
    (chain workspace, frames, Jacobian columns, geometry.block.block_scratch_size)."""
    n = q.size
    chain = unpack_chain(monitor, flags[M_CHAIN], flags[M_EE], n)
    cs = ck.chain_workspace_size(n)
    ck.chain_frames_into(chain, q, mws)
    jo = cs + gb.FRAME_STRIDE * (n + 1)
    gb.chain_frames_to_block(mws, n, mws, cs, mws, jo)
    bo = flags[M_BLOCK]
    wo = jo + 6 * n
    gb.pair_distances_into(monitor, bo, mws, cs, mws, wo)
    ro = wo + gp.WORLD_STRIDE * int(monitor[bo + gb.B_G])
    for k in range(d.size):
        d[k] = mws[ro + gp.PAIR_STRIDE * k]


def contact_distances(
    spec: str, monitor: np.ndarray, flags: np.ndarray, q: np.ndarray, mws: np.ndarray,
    d: np.ndarray,
) -> None:  # fmt: skip
    """:func:`monitor_distances`, compiled in only when ``spec`` says the monitor checks
    contacts (control.dispatch); a run without contacts never calls it."""
    raise NotImplementedError("compiled code only")


@overload(contact_distances, prefer_literal=True, jit_options={"error_model": "numpy"})
def _contact_distances(spec, monitor, flags, q, mws, d):  # type: ignore[no-untyped-def]
    s = literal_spec(spec)
    if s is None:
        return None
    if not s.contact:

        def none(spec, monitor, flags, q, mws, d):  # type: ignore[no-untyped-def]
            return None

        return none

    def impl(spec, monitor, flags, q, mws, d):  # type: ignore[no-untyped-def]
        monitor_distances(monitor, flags, q, mws, d)

    return impl
