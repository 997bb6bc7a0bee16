"""What the two peer methods (pink, mink) share: their settings and the missing-extra error.

Both are run as their documentation recommends for end-effector tracking
(docs/baselines.md, "pink and mink"): at every control step the library's
configuration is updated with the measured q, a frame task on the
end-effector frame gets the target x_d(t) (position only: orientation cost
0), a posture task pulls toward the start configuration q0, the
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
from selfmotion.core.validation import check_positive
from selfmotion.methods.base import Resolution, ResolverInput, StepStatus
from selfmotion.methods.common import no_reference

__all__ = ["PeerSettings", "peer_resolution", "require_peer"]


@dataclass(frozen=True)
class PeerSettings:
    """The tasks and solver of a peer method.

    position_cost: the frame task's position weight (1/m); orientation_cost
    0 (position only, the m = 3 task); lm_damping: the frame task's
    Levenberg-Marquardt damping (1.0, as in mink's arm examples);
    posture_cost: the posture task's weight (1/rad), toward q0; gain: the
    frame task's gain (1.0, both libraries' default); solver: the QP solver
    both documentations use in their arm examples (daqp).
    """

    position_cost: float = 1.0
    orientation_cost: float = 0.0
    lm_damping: float = 1.0
    posture_cost: float = 1e-3
    gain: float = 1.0
    solver: str = "daqp"

    def __post_init__(self) -> None:
        check_positive(self.position_cost, "position_cost")
        check_positive(self.gain, "gain")
        for name in ("orientation_cost", "lm_damping", "posture_cost"):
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
