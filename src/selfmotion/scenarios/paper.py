"""The paper's Section 5 scenario on the 7-DOF WAM."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from selfmotion.errors import SelfmotionError
from selfmotion.fuzzy.membership import PAPER_Z
from selfmotion.geometry.scene import Scene
from selfmotion.robot.model import RobotModel
from selfmotion.robot.wam import wam7
from selfmotion.scenarios.trajectory import Lissajous, Trajectory
from selfmotion.validation import FloatArray, as_vector, check_positive

# (64): initial configuration, rad.
PAPER_Q0 = (-2.0, -1.0, -2.0, 2.5, -3.0, 0.0, 0.5)


@dataclass
class Scenario:
    """Everything a run needs besides the controller's own options.

    alpha (1/s), ks, K (N m s/rad) and z as in Section 5.1; dt is the control
    period (s); plant_substeps splits it for the rigid-body plant. scene: the
    fixed obstacles around the arm (docs/obstacles.md), none by default; the
    paper's controllers do not look at it (an ObstacleSubtask and a
    CollisionMonitor do).
    """

    name: str
    robot: RobotModel
    trajectory: Trajectory
    q0: FloatArray
    qd0: FloatArray
    t_final: float = 10.0
    dt: float = 1e-3
    alpha: tuple[float, float, float] = (2.0, 2.0, 2.0)
    ks: float = 5.0
    k_gain: float = 40.0
    z: FloatArray = field(default_factory=lambda: PAPER_Z.copy())
    plant_substeps: int = 1
    scene: Scene | None = None

    def validated(self) -> Scenario:
        """Check every field; return self or raise SelfmotionError with the reason."""
        n = self.robot.n
        self.q0 = self.robot.check_configuration(self.q0, "q0")
        self.qd0 = as_vector(self.qd0, n, "qd0")
        check_positive(self.t_final, "t_final")
        check_positive(self.dt, "dt")
        if self.dt > self.t_final:
            raise SelfmotionError("dt must not exceed t_final")
        check_positive(self.ks, "k_s")
        check_positive(self.k_gain, "K")
        for a in self.alpha:
            check_positive(a, "alpha")
        if self.plant_substeps < 1:
            raise SelfmotionError("plant_substeps must be >= 1")
        if self.scene is not None and not isinstance(self.scene, Scene):
            raise SelfmotionError(f"scene must be a selfmotion.geometry.Scene, got {self.scene!r}")
        x_d, xd_d = self.trajectory(0.0)
        as_vector(x_d, 3, "x_d(0)")
        as_vector(xd_d, 3, "xd_d(0)")
        return self

    def with_(self, **changes: object) -> Scenario:
        """A copy with some fields changed (validated)."""
        return replace(self, **changes).validated()  # type: ignore[arg-type]


def paper_trajectory() -> Lissajous:
    """x_d = (-0.1 + 0.1 sin(0.2 t), 0.3, 0.3 + 0.2 cos(0.1 t)) m (Section 5)."""
    return Lissajous(
        centre=(-0.1, 0.3, 0.3),
        amplitude=(0.1, 0.0, 0.2),
        omega=(0.2, 0.0, 0.1),
        phase=(0.0, 0.0, np.pi / 2.0),
    )


def paper_scenario(dt: float = 1e-3) -> Scenario:
    """Section 5: WAM, figure-eight, q(t0) of (64) at rest, alpha = 2 I, k_s = 5,
    K = 40 I, t in [0, 10] s, z = the published optimum."""
    return Scenario(
        name="paper",
        robot=wam7(),
        trajectory=paper_trajectory(),
        q0=np.array(PAPER_Q0),
        qd0=np.zeros(7),
        dt=dt,
    ).validated()
