"""The SO(3) functions against Pinocchio (log3, Jlog3, exp3, quaternions) and identities."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.tasks import so3

# angles from the Taylor branch through the generic one to the near-pi branch
ANGLES = [0.0, 1e-7, 1e-5, 3e-4, 0.1, 1.0, 2.0, 3.0, 3.14, np.pi - 1e-5]


def _axes(rng: np.random.Generator, count: int) -> np.ndarray:
    a = rng.normal(size=(count, 3))
    return a / np.linalg.norm(a, axis=1)[:, None]


@pytest.mark.parametrize("angle", ANGLES)
def test_log3_and_exp3_match_pinocchio(angle: float, rng: np.random.Generator) -> None:
    for axis in _axes(rng, 5):
        rot = pin.exp3(angle * axis)
        np.testing.assert_allclose(so3.exp3(angle * axis), rot, atol=1e-14)
        # near pi the axis is recovered from the symmetric part: digits go as sqrt(eps)/delta
        tol = 1e-12 if angle < 3.0 else 1e-7
        np.testing.assert_allclose(so3.log3(rot), pin.log3(rot), atol=tol)


@pytest.mark.parametrize("angle", [a for a in ANGLES if a < 3.1])
def test_jlog3_matches_pinocchio_and_finite_differences(
    angle: float, rng: np.random.Generator
) -> None:
    for axis in _axes(rng, 5):
        rot = pin.exp3(angle * axis)
        jac = so3.jlog3(rot)
        np.testing.assert_allclose(jac, pin.Jlog3(rot), atol=1e-9)
        if angle > 1e-3:  # a central difference of the right perturbation R exp([w]x)
            h = 1e-6
            fd = np.column_stack([
                (so3.log3(rot @ so3.exp3(h * d)) - so3.log3(rot @ so3.exp3(-h * d))) / (2 * h)
                for d in np.eye(3)
            ])  # fmt: skip
            np.testing.assert_allclose(jac, fd, atol=1e-7)


def test_quaternion_round_trip_and_pinocchio_order(rng: np.random.Generator) -> None:
    for _ in range(20):
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        rot = so3.quaternion_to_matrix(quat)
        w, x, y, z = quat  # Pinocchio's constructor takes (w, x, y, z)
        np.testing.assert_allclose(rot, pin.Quaternion(w, x, y, z).toRotationMatrix(), atol=1e-14)
        back = so3.matrix_to_quaternion(rot)
        np.testing.assert_allclose(back, quat if quat[0] >= 0 else -quat, atol=1e-13)


def test_a_non_unit_quaternion_is_refused_in_one_line() -> None:
    with pytest.raises(SelfmotionError, match="norm 2, not 1") as info:
        so3.quaternion_to_matrix(np.array([2.0, 0.0, 0.0, 0.0]))
    assert "\n" not in str(info.value)
    with pytest.raises(SelfmotionError, match="4 finite numbers"):
        so3.quaternion_to_matrix(np.array([np.nan, 0.0, 0.0, 1.0]))


def test_slerp_ends_and_angular_velocity(rng: np.random.Generator) -> None:
    r0 = pin.exp3(rng.normal(size=3))
    r1 = pin.exp3(rng.normal(size=3))
    np.testing.assert_allclose(so3.slerp(r0, r1, 0.0)[0], r0, atol=1e-14)
    np.testing.assert_allclose(so3.slerp(r0, r1, 1.0)[0], r1, atol=1e-12)
    # d R / ds = [omega]x R, the world angular velocity per unit s, by a difference
    s, h = 0.3, 1e-6
    rot, omega = so3.slerp(r0, r1, s)
    drot = (so3.slerp(r0, r1, s + h)[0] - so3.slerp(r0, r1, s - h)[0]) / (2 * h)
    np.testing.assert_allclose(drot @ rot.T, so3.hat(omega), atol=1e-7)
