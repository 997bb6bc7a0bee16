"""ObstacleSubtask and SelfCollisionSubtask: sizes, values, gradients (finite
differences away from witness switches), and the Panda's URDF geometry."""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.geometry import Obstacle, Scene, panda_collision_model, wam_collision_model
from selfmotion.robot.urdf import panda
from selfmotion.robot.wam import wam7
from selfmotion.subtasks import ObstacleSubtask, SelfCollisionSubtask
from selfmotion.subtasks.base import Subtask

SCENE = Scene(
    [
        Obstacle.sphere((0.3, 0.2, 0.5), 0.1, name="ball"),
        Obstacle.box((0.45, -0.3, 0.25), (0.2, 0.1, 0.3), rpy=(0.1, 0.2, 0.3), name="crate"),
        Obstacle.cylinder((-0.3, 0.3, 0.4), 0.05, 0.6, name="post"),
    ]
)


def _fd_check(sub: Subtask, robot, seed: int, samples: int = 6) -> int:  # type: ignore[no-untyped-def]
    """Compare the gradient with central differences where the minimising
    geometry pair and its witness points stay the same over +-h; return the
    number of entries compared."""
    rng = np.random.default_rng(seed)
    h = 1e-4
    checked = 0
    for _ in range(samples):
        q = rng.uniform(robot.lower + 0.01, robot.upper - 0.01)
        vals = sub.evaluate(q, robot.kinematics(q))
        pair0 = sub.last_pair.copy()  # type: ignore[attr-defined]
        for k in range(robot.n):
            e = np.zeros(robot.n)
            e[k] = h
            bp = sub.evaluate(q + e, robot.kinematics(q + e))
            lp = sub.last  # type: ignore[attr-defined]
            pair_p = sub.last_pair.copy()  # type: ignore[attr-defined]
            bm = sub.evaluate(q - e, robot.kinematics(q - e))
            lm = sub.last  # type: ignore[attr-defined]
            pair_m = sub.last_pair  # type: ignore[attr-defined]
            jump = np.maximum(
                np.linalg.norm(lp.p1 - lm.p1, axis=1), np.linalg.norm(lp.p2 - lm.p2, axis=1)
            )
            ok = (pair_p == pair0) & (pair_m == pair0) & (jump < 1e-2)
            fd = (bp.beta - bm.beta) / (2 * h)
            assert np.allclose(vals.gradient[ok, k], fd[ok], rtol=1e-3, atol=1e-5)
            checked += int(ok.sum())
    return checked


def test_obstacle_subtask_is_one_beta_per_link_and_obstacle() -> None:
    robot = wam7()
    cm = wam_collision_model(robot)
    sub = ObstacleSubtask(cm, SCENE, d_safe=0.05)
    assert sub.size == 7 * 3  # link1..link7 (the base does not move) x 3 obstacles
    assert sub.labels()[:3] == ["d(link1,ball)", "d(link1,crate)", "d(link1,post)"]
    q = np.array([0.3, 0.5, -0.2, 1.2, 0.3, 0.4, 0.1])
    vals = sub.evaluate(q, robot.kinematics(q))
    assert vals.beta.shape == (21,) and vals.gradient.shape == (21, 7)
    # beta = min over the link's geometries of d - d_safe
    res = sub.last
    assert res is not None
    for k, (link, obs) in enumerate(sub.groups):
        rows = [i for i in range(sub.distances.k) if sub.distances.pair_label(i) == (link, obs)]
        assert vals.beta[k] == pytest.approx(res.distance[rows].min() - 0.05)
        assert res.rows[k] in rows
    # link1 moves only about z through the base origin: its spheres never move
    assert np.allclose(vals.gradient[:3], 0.0)


def test_obstacle_subtask_gradient_matches_finite_differences() -> None:
    robot = wam7()
    sub = ObstacleSubtask(wam_collision_model(robot), SCENE, d_safe=0.05, length_scale=0.5)
    assert _fd_check(sub, robot, seed=5) > 500


def test_self_collision_subtask_gradient_and_pairs() -> None:
    robot = wam7()
    sub = SelfCollisionSubtask(wam_collision_model(robot), d_safe=0.02)
    labels = sub.labels()
    assert "d(link3,link7)" in labels and "d(base,link7)" in labels
    assert "d(link1,link2)" not in labels  # adjacent
    # folding the elbow to its limit brings the wrist to the upper arm
    q = np.array([0.0, 0.0, 0.0, 3.1, 0.0, 0.0, 0.0])
    vals = sub.evaluate(q, robot.kinematics(q))
    k = labels.index("d(link3,link7)")
    assert vals.beta[k] < 0.1
    assert _fd_check(sub, robot, seed=7) > 300


def test_panda_collision_geometry_and_gradient() -> None:
    robot = panda()
    cm = panda_collision_model(robot)
    assert "panda_hand" in cm.links and "panda_leftfinger" in cm.links
    names = set(cm.link_names())
    assert {"panda_link0", "panda_link7"} <= names
    # the SRDF's disabled pairs (e.g. link0-link2) are not checked
    pairs = {(cm.links[a], cm.links[b]) for a, b in cm.self_pairs}
    assert ("panda_link0", "panda_link2") not in pairs
    scene = Scene([Obstacle.sphere((0.4, 0.0, 0.6), 0.08, name="ball")])
    sub = ObstacleSubtask(cm, scene, d_safe=0.03)
    assert sub.size == len(names) - 1  # every body but the fixed link0
    assert _fd_check(sub, robot, seed=2, samples=3) > 40


def test_bad_arguments() -> None:
    cm = wam_collision_model(wam7())
    with pytest.raises(SelfmotionError, match="d_safe"):
        ObstacleSubtask(cm, SCENE, d_safe=-0.1)
    with pytest.raises(SelfmotionError, match="at least one obstacle"):
        ObstacleSubtask(cm, Scene())
    with pytest.raises(SelfmotionError, match="unknown link"):
        ObstacleSubtask(cm, SCENE, links=["elbow"])


def test_kernel_and_coal_backends_agree() -> None:
    """The subtask on the distance kernels (default for the WAM) against the same
    subtask on coal: betas and gradients, at random configurations."""
    robot = wam7()
    cm = wam_collision_model(robot)
    rng = np.random.default_rng(4)
    for make in (
        lambda b: ObstacleSubtask(cm, SCENE, d_safe=0.05, backend=b),
        lambda b: SelfCollisionSubtask(cm, backend=b),
    ):
        fast, ref = make("auto"), make("coal")
        assert fast.block is not None and ref.block is None
        for _ in range(5):
            q = rng.uniform(robot.lower, robot.upper)
            kin = robot.kinematics(q)
            a, b = fast.evaluate(q, kin), ref.evaluate(q, kin)
            apart = b.beta + ref.d_safe > 0  # coal's EPA is no reference in penetration
            np.testing.assert_allclose(a.beta[apart], b.beta[apart], atol=1e-9)
            # the same minimising pairs (ties aside), then gradients at GJK's precision
            same = apart & (fast.last_pair == ref.last_pair)
            assert same.sum() >= 0.8 * apart.sum()
            np.testing.assert_allclose(a.gradient[same], b.gradient[same], atol=1e-5)
