"""What the two peer methods (pink, mink) share: their settings and the missing-extra error.

Both are run as their documentation recommends for end-effector tracking
(docs/baselines.md, "pink and mink"): at every control step the library's
configuration is updated with the measured q, a frame task on the
end-effector frame gets the target x_d(t) (position only: orientation cost
0; a pose task gives the target pose and the costs of :func:`frame_costs`), a
posture task pulls toward the start configuration q0, the
configuration limit and the velocity limit are hard constraints, and
``solve_ik(configuration, tasks, dt, solver="daqp", limits=...)`` returns the
joint velocity (rad/s, m/s for a prismatic joint), used as qd_ref like every
velocity-level method's (kinematic mode: integrated; dynamic mode: the
reference of the torque law (41)). Their task law is their own: the frame
task asks J v dt = gain * (x_d - x), a dead-beat step at gain 1 with no
feed-forward of xd_d; selfmotion's alpha does not enter.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from importlib import util

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray, check_positive
from selfmotion.methods.base import Resolution, ResolverInput, StepStatus
from selfmotion.methods.common import no_reference
from selfmotion.tasks.pose import PoseTask
from selfmotion.tasks.so3 import quaternion_to_matrix

__all__ = ["PeerSettings", "frame_costs", "peer_resolution", "require_peer", "target_rotation"]


@dataclass(frozen=True)
class PeerSettings:
    """The tasks and solver of a peer method.

    position_cost: the frame task's position weight (1/m); orientation_cost
    0 (position only, the m = 3 task); lm_damping: the frame task's
    Levenberg-Marquardt damping (1.0, as in mink's arm examples);
    posture_cost: the posture task's weight (1/rad), toward q0; gain: the
    frame task's gain (1.0, both libraries' default); solver: the QP solver
    both documentations use in their arm examples (daqp);
    task_orientation_cost: the orientation weight (1/rad) of a task that has
    an orientation (1.0, as the libraries' arm examples weigh position and
    orientation alike).
    """

    position_cost: float = 1.0
    orientation_cost: float = 0.0
    lm_damping: float = 1.0
    posture_cost: float = 1e-3
    gain: float = 1.0
    solver: str = "daqp"
    task_orientation_cost: float = 1.0

    def __post_init__(self) -> None:
        check_positive(self.position_cost, "position_cost")
        check_positive(self.gain, "gain")
        for name in ("orientation_cost", "lm_damping", "posture_cost", "task_orientation_cost"):
            value = getattr(self, name)
            if not value >= 0.0:
                raise SelfmotionError(f"{name} must be >= 0, got {value!r}")


def require_peer(module: str, method: str) -> None:
    """Raise the one-line error when the library behind ``method`` is not installed."""
    if util.find_spec(module) is None:
        raise SelfmotionError(
            f"method {method!r} needs the {module!r} package, which is not installed "
            "(pip install 'selfmotion[peers]')"
        )


def peer_resolution(inp: ResolverInput, peer: str, solve: Callable[[], object]) -> Resolution:
    """One peer IK step as a Resolution: ``solve()`` updates the peer's state and returns
    its joint velocity; an error it raises (the peer's NoSolutionFound,
    NotWithinConfigurationLimits, ...) or a velocity that is not finite or not of
    length n gives SOLVER_FAILED with no reference."""
    n = inp.q.size
    try:
        v = solve()
    except Exception as exc:
        return no_reference(
            inp, f"{peer}: {type(exc).__name__}: {exc}".splitlines()[0],
            status=StepStatus.SOLVER_FAILED,
        )  # fmt: skip
    qd_ref = np.asarray(v, dtype=float)
    if qd_ref.shape != (n,) or not np.all(np.isfinite(qd_ref)):
        return no_reference(
            inp, f"{peer} returned no finite velocity", status=StepStatus.SOLVER_FAILED
        )
    return Resolution(qd_ref=qd_ref, w=np.ones(n), e_n=np.zeros(n))


def frame_costs(task: PoseTask | None, settings: PeerSettings) -> tuple[FloatArray, FloatArray]:
    """(position cost (3,) 1/m, orientation cost (3,) 1/rad) of the peers' frame task.

    The paper's position task (or none): the settings' costs. A task with an
    orientation, or weights: the task's row weights times position_cost and
    task_orientation_cost, 0 for the rows it leaves out. Both libraries weigh
    the frame task in the frame's own axes, so weights that are not all equal
    need the task in the tool's axes (frame "ee"); a "world" task with unequal
    weights is refused, not silently re-read in other axes.
    """
    s = settings
    if task is None or task.is_position:
        return np.full(3, s.position_cost), np.full(3, s.orientation_cost)
    rows = list(task.rows)
    given = np.ones(len(rows)) if task.weights is None else np.asarray(task.weights)
    if task.frame == "world" and np.unique(given).size > 1:
        raise SelfmotionError(
            "pink and mink weigh the frame task in the tool's axes: give the pose task "
            "frame 'ee' or equal weights"
        )
    weights = np.zeros(6)
    weights[rows] = given
    return s.position_cost * weights[:3], s.task_orientation_cost * weights[3:]


def target_rotation(task: PoseTask | None, x_d: FloatArray) -> FloatArray | None:
    """The frame task's target rotation, the quaternion (w, x, y, z) of x_d = (p, quat),
    for a task with an orientation; None otherwise (the peer keeps the start's, unused
    at orientation cost 0)."""
    if task is None or not task.has_orientation:
        return None
    return quaternion_to_matrix(np.asarray(x_d, dtype=float)[3:7], "x_d quaternion")
