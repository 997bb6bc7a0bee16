"""Scenes: primitives, poses and the checks on every field."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.geometry import Obstacle, Scene
from selfmotion.geometry.scene import rpy_to_quaternion


def test_primitives_build_coal_shapes_and_poses() -> None:
    scene = Scene(
        [
            Obstacle.sphere((0.3, 0.2, 0.5), 0.1, name="ball"),
            Obstacle.box((0.5, 0.0, 0.2), (0.2, 0.1, 0.3), rpy=(0.1, 0.2, 0.3), name="crate"),
            Obstacle.capsule((0.0, 0.5, 0.4), 0.05, 0.4, quaternion=(0, 1, 0, 0), name="pole"),
            Obstacle.cylinder((0.0, -0.5, 0.4), 0.05, 0.4, name="post"),
        ]
    )
    assert scene.names == ["ball", "crate", "pole", "post"]
    crate = scene.obstacles[1]
    rot = crate.placement().rotation
    assert np.allclose(rot, pin.rpy.rpyToMatrix(0.1, 0.2, 0.3))
    assert np.allclose(crate.geometry().halfSide, (0.1, 0.05, 0.15))
    pole = scene.obstacles[2]
    assert np.allclose(pole.placement().rotation, np.diag([1.0, -1.0, -1.0]))
    assert pole.geometry().halfLength == pytest.approx(0.2)
    w, _, _, z = rpy_to_quaternion((0.0, 0.0, np.pi / 2))
    assert (w, z) == pytest.approx((np.sqrt(0.5), np.sqrt(0.5)))


@pytest.mark.parametrize(
    ("make", "words"),
    [
        (lambda: Obstacle.sphere((0, 0, 0), float("nan"), name="b"), ["'b'", "radius", "nan"]),
        (lambda: Obstacle.sphere((0, 0, 0), -0.1, name="b"), ["radius", "-0.1"]),
        (lambda: Obstacle.box((0, 0, 0), (300.0, 1, 1), name="wall"), ["'wall'", "size[x]", "300"]),
        (lambda: Obstacle.capsule((0, 0, 0), 0.1, 0.0, name="c"), ["length", "0.0"]),
        (lambda: Obstacle.sphere((0, 0, 500.0), 0.1), ["position", "500"]),
        (lambda: Obstacle.sphere((0, float("nan"), 0), 0.1), ["position", "nan"]),
        (lambda: Obstacle.box((0, 0, 0), (1, 1, 1), rpy=(0, 0, 90.0)), ["rpy", "rad"]),
        (lambda: Obstacle.box((0, 0, 0), (1, 1, 1), quaternion=(1, 1, 0, 0)), ["quaternion"]),
        (lambda: Obstacle("cone", "k", (0, 0, 0), radius=0.1), ["kind", "cone"]),
    ],
)
def test_bad_fields_are_named(make: object, words: list[str]) -> None:
    with pytest.raises(SelfmotionError) as err:
        make()  # type: ignore[operator]
    for w in words:
        assert w in str(err.value)


def test_duplicate_names_rejected() -> None:
    with pytest.raises(SelfmotionError, match="unique"):
        Scene([Obstacle.sphere((0, 0, 0), 0.1), Obstacle.sphere((1, 0, 0), 0.1)])
