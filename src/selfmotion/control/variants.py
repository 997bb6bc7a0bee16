"""The stages whose code a spec flag compiles in or out (control.dispatch).

numba compiles both sides of a branch that is decided at run time. Three
features of the compiled step are rare and large, so the spec says whether a
run has them, and these overloads read the flag at compile time:

* ``m``: a manipulability block (63) among the subtasks (its gradient is the
  largest subtask code);
* ``j``: a prismatic joint in the controller's or the plant's chain (the mixed
  revolute/prismatic recursions of robot.chain_joints);
* ``t``: a pose task (the task rows of tasks.compiled in place of the position
  rows).

Every implementation is compiled with the error model of the code it replaces
(jit_options, error_model "numpy", as every njit kernel here): a division by zero
gives inf rather than an exception numba cannot report as a status.

With the flag on, the stage is the general code, the same operations as
before the flag existed; with it off, the code for the feature is absent and
the stage runs what the general code runs on a run without the feature. The
packers set the flags from what they pack (control.pack), so a flag is never
off for a run that has the feature.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba.extending import overload

from selfmotion.control import pack as P
from selfmotion.control.dispatch import literal_spec
from selfmotion.core import status as S
from selfmotion.robot import chain_dynamics as cd
from selfmotion.subtasks.manipulability import manipulability_into
from selfmotion.tasks import compiled as tc

__all__ = [
    "bias_stage",
    "inverse_dynamics_stage",
    "manipulability_stage",
    "mass_from_frames_stage",
    "mass_stage",
    "pose_rows_stage",
    "task_operands_stage",
]


def _compiled_only(*_args: Any) -> Any:
    raise NotImplementedError("compiled code only")


def manipulability_stage(
    spec: str, jac: np.ndarray, axes: np.ndarray, beta: np.ndarray, grad: np.ndarray,
    row: int, ws: np.ndarray,
) -> None:  # fmt: skip
    """subtasks.manipulability.manipulability_into, compiled in only under ``m1``."""
    _compiled_only()


@overload(manipulability_stage, prefer_literal=True, jit_options={"error_model": "numpy"})
def _manipulability_stage(spec, jac, axes, beta, grad, row, ws):  # type: ignore[no-untyped-def]
    s = literal_spec(spec)
    if s is None:
        return None
    if not s.manipulability:

        def none(spec, jac, axes, beta, grad, row, ws):  # type: ignore[no-untyped-def]
            return None

        return none

    def impl(spec, jac, axes, beta, grad, row, ws):  # type: ignore[no-untyped-def]
        manipulability_into(jac, axes, beta, grad, row, ws)

    return impl


def inverse_dynamics_stage(
    spec: str, chain: Any, qd: np.ndarray, qd_r: np.ndarray, qdd_r: np.ndarray,
    out: np.ndarray, ws: np.ndarray,
) -> None:  # fmt: skip
    """robot.chain_dynamics.chain_inverse_dynamics_from_frames; revolute-only under ``j0``."""
    _compiled_only()


@overload(inverse_dynamics_stage, prefer_literal=True, jit_options={"error_model": "numpy"})
def _inverse_dynamics_stage(spec, chain, qd, qd_r, qdd_r, out, ws):  # type: ignore[no-untyped-def]
    s = literal_spec(spec)
    if s is None:
        return None
    if s.prismatic:

        def general(spec, chain, qd, qd_r, qdd_r, out, ws):  # type: ignore[no-untyped-def]
            cd.chain_inverse_dynamics_from_frames(chain, qd, qd_r, qdd_r, out, ws)

        return general

    def revolute(spec, chain, qd, qd_r, qdd_r, out, ws):  # type: ignore[no-untyped-def]
        cd.revolute_inverse_dynamics_from_frames(chain, qd, qd_r, qdd_r, out, ws)

    return revolute


def bias_stage(spec: str, chain: Any, qd: np.ndarray, out: np.ndarray, ws: np.ndarray) -> None:
    """robot.chain_dynamics.chain_bias_from_frames; revolute-only under ``j0``."""
    _compiled_only()


@overload(bias_stage, prefer_literal=True, jit_options={"error_model": "numpy"})
def _bias_stage(spec, chain, qd, out, ws):  # type: ignore[no-untyped-def]
    s = literal_spec(spec)
    if s is None:
        return None
    if s.prismatic:

        def general(spec, chain, qd, out, ws):  # type: ignore[no-untyped-def]
            cd.chain_bias_from_frames(chain, qd, out, ws)

        return general

    def revolute(spec, chain, qd, out, ws):  # type: ignore[no-untyped-def]
        cd.revolute_bias_from_frames(chain, qd, out, ws)

    return revolute


def mass_from_frames_stage(spec: str, chain: Any, mass: np.ndarray, ws: np.ndarray) -> None:
    """robot.chain_dynamics.chain_mass_from_frames; revolute-only under ``j0``."""
    _compiled_only()


@overload(mass_from_frames_stage, prefer_literal=True, jit_options={"error_model": "numpy"})
def _mass_from_frames_stage(spec, chain, mass, ws):  # type: ignore[no-untyped-def]
    s = literal_spec(spec)
    if s is None:
        return None
    if s.prismatic:

        def general(spec, chain, mass, ws):  # type: ignore[no-untyped-def]
            cd.chain_mass_from_frames(chain, mass, ws)

        return general

    def revolute(spec, chain, mass, ws):  # type: ignore[no-untyped-def]
        cd.revolute_mass_from_frames(chain, mass, ws)

    return revolute


def mass_stage(spec: str, chain: Any, q: np.ndarray, mass: np.ndarray, ws: np.ndarray) -> None:
    """robot.chain_dynamics.chain_mass_into; revolute-only under ``j0``."""
    _compiled_only()


@overload(mass_stage, prefer_literal=True, jit_options={"error_model": "numpy"})
def _mass_stage(spec, chain, q, mass, ws):  # type: ignore[no-untyped-def]
    s = literal_spec(spec)
    if s is None:
        return None
    if s.prismatic:

        def general(spec, chain, q, mass, ws):  # type: ignore[no-untyped-def]
            cd.chain_mass_into(chain, q, mass, ws)

        return general

    def revolute(spec, chain, q, mass, ws):  # type: ignore[no-untyped-def]
        cd.revolute_mass_into(chain, q, mass, ws)

    return revolute


def task_operands_stage(
    spec: str, fp: np.ndarray, ip: np.ndarray, rest: np.ndarray, n: int, jac: np.ndarray,
    v: np.ndarray, e: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """(J, v, e, rest) of the step: a pose task's rows (tasks.compiled.task_operands)
    when the packed controller has one (``ip[I_TASK]`` != 0, only under ``t1``), else
    the position rows and scratch given."""
    _compiled_only()
    raise AssertionError  # unreachable; for the type checker


@overload(task_operands_stage, prefer_literal=True, jit_options={"error_model": "numpy"})
def _task_operands_stage(spec, fp, ip, rest, n, jac, v, e):  # type: ignore[no-untyped-def]
    s = literal_spec(spec)
    if s is None:
        return None
    if not s.pose:

        def position(spec, fp, ip, rest, n, jac, v, e):  # type: ignore[no-untyped-def]
            return jac, v, e, rest

        return position

    def impl(spec, fp, ip, rest, n, jac, v, e):  # type: ignore[no-untyped-def]
        if ip[P.I_TASK] != 0:
            return tc.task_operands(fp, ip[P.I_TASK], rest, n)
        return jac, v, e, rest

    return impl


def pose_rows_stage(
    spec: str, fp: np.ndarray, to: int, alpha: np.ndarray, chain: Any, frames: np.ndarray,
    x: np.ndarray, jac: np.ndarray, axes: np.ndarray, x_d: np.ndarray, xd_d: np.ndarray,
    region: np.ndarray,
) -> int:  # fmt: skip
    """tasks.compiled.pose_task_into (a status code), compiled in only under ``t1``;
    under ``t0`` (no pose task packed, so never called) it returns OK."""
    _compiled_only()
    raise AssertionError  # unreachable; for the type checker


@overload(pose_rows_stage, prefer_literal=True, jit_options={"error_model": "numpy"})
def _pose_rows_stage(spec, fp, to, alpha, chain, frames, x, jac, axes, x_d, xd_d, region):  # type: ignore[no-untyped-def]
    s = literal_spec(spec)
    if s is None:
        return None
    if not s.pose:

        def none(spec, fp, to, alpha, chain, frames, x, jac, axes, x_d, xd_d, region):  # type: ignore[no-untyped-def]
            return S.OK

        return none

    def impl(spec, fp, to, alpha, chain, frames, x, jac, axes, x_d, xd_d, region):  # type: ignore[no-untyped-def]
        return tc.pose_task_into(fp, to, alpha, chain, frames, x, jac, axes, x_d, xd_d, region)

    return impl
