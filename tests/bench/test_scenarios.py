"""Generated scenarios and TOML scenario files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.scenarios.files import load_scenario
from selfmotion.scenarios.generate import FAMILIES, GeneratorSettings, generate_scenario
from selfmotion.scenarios.line import StraightLine
from selfmotion.scenarios.paper import PAPER_Q0, paper_trajectory
from selfmotion.scenarios.reach import check_reachable
from tests.fd import directional_difference


def test_generation_is_seeded_per_index(wam):
    a = generate_scenario(wam, 7, 3)
    b = generate_scenario(wam, 7, 3)
    c = generate_scenario(wam, 8, 3)
    np.testing.assert_array_equal(a.q0, b.q0)
    np.testing.assert_array_equal(a.trajectory(1.3)[0], b.trajectory(1.3)[0])
    assert not np.allclose(a.q0, c.q0)


def test_a_scenario_that_needs_more_than_fifty_draws_is_drawn(wam):
    """WAM seed 101, scenario 158 (near_singular): its first draw that passes the reach
    check is the 60th; the limit was 50, which stopped a 200-scenario benchmark."""
    sc = generate_scenario(wam, 101, 158, GeneratorSettings(t_final=10.0))
    assert sc.name == "wam7-0158-near_singular"
    check_reachable(wam, sc.trajectory, sc.t_final, margin=0.9)


def test_generated_scenarios_are_valid_and_reachable(wam):
    s = GeneratorSettings(t_final=4.0, start_error_max=0.05)
    for i in range(10):
        sc = generate_scenario(wam, 1, i, s)
        assert sc.name.endswith(FAMILIES[i % len(FAMILIES)])
        assert np.all(sc.q0 > wam.lower) and np.all(sc.q0 < wam.upper)
        check_reachable(wam, sc.trajectory, sc.t_final, margin=0.9)
        start_error = np.linalg.norm(sc.trajectory(0.0)[0] - wam.kinematics(sc.q0).x)
        if sc.name.endswith("large_error"):
            assert s.large_error_range[0] <= start_error <= s.large_error_range[1] + 1e-12
        else:
            assert start_error <= 0.05 + 1e-12


def test_toward_limit_scenarios_start_near_a_limit(wam):
    for i in (2, 7, 12):
        sc = generate_scenario(wam, 5, i)
        assert sc.name.endswith("toward_limit")
        frac = np.minimum(sc.q0 - wam.lower, wam.upper - sc.q0) / (wam.upper - wam.lower)
        assert frac.min() <= 0.10 + 1e-12


def test_straight_line_velocity_is_the_derivative():
    line = StraightLine(start=(0.1, 0.2, 0.3), end=(0.3, 0.2, 0.1), period=4.0)
    for t in (0.3, 1.1, 2.9):
        fd = directional_difference(lambda s: line(float(s))[0], np.array(t), np.array(1.0))
        np.testing.assert_allclose(line(t)[1], fd, atol=1e-8)
    np.testing.assert_allclose(line(2.0)[0], (0.3, 0.2, 0.1))
    np.testing.assert_allclose(line(4.0)[0], (0.1, 0.2, 0.3), atol=1e-15)


PAPER_TOML = """
name = "paper-again"
t_final = 10.0

[robot]
name = "wam"

[start]
q0 = [-2.0, -1.0, -2.0, 2.5, -3.0, 0.0, 0.5]

[trajectory]
type = "lissajous"
centre = [-0.1, 0.3, 0.3]
amplitude = [0.1, 0.0, 0.2]
omega = [0.2, 0.0, 0.1]
phase = [0.0, 0.0, 1.5707963267948966]
"""


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "s.toml"
    p.write_text(text)
    return p


def test_the_paper_scenario_as_a_file(tmp_path):
    sc = load_scenario(_write(tmp_path, PAPER_TOML))
    np.testing.assert_allclose(sc.q0, PAPER_Q0)
    for t in (0.0, 3.0, 7.5):
        np.testing.assert_allclose(sc.trajectory(t)[0], paper_trajectory()(t)[0], atol=1e-15)
    assert sc.t_final == 10.0 and sc.dt == 1e-3 and sc.ks == 5.0


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (("t_final = 10.0", "t_final = 10.0\ncolour = 1"), "unknown key 'colour'"),
        (("omega =", "speed = 1\nomega ="), "unknown key 'speed'"),
        (("q0 = [-2.0, -1.0, -2.0, 2.5, -3.0, 0.0, 0.5]", "q0 = [-2.0, -1.0]"), "7 entries"),
        (("q0 = [-2.0,", "q0 = [-2.9,"), r"start.q0\[1\].*outside"),
        (("q0 = [-2.0, -1.0,", "q0 = [-90.0, -1.0,"), "in rad"),
        (("centre = [-0.1, 0.3, 0.3]", "centre = [-100.0, 300.0, 300.0]"), "not mm"),
        (("centre = [-0.1, 0.3, 0.3]", "centre = [-0.1, 3.0, 0.3]"), "unreachable"),
        (('name = "wam"', 'name = "puma"'), "robot.name"),
        (('type = "lissajous"', 'type = "circle"'), "trajectory.type"),
        (("t_final = 10.0", 't_final = "long"'), "t_final must be a number"),
        (("[robot]", "[robots]"), "unknown key 'robots'"),
    ],
)
def test_bad_files_give_clear_errors(tmp_path, change, message):
    old, new = change
    assert old in PAPER_TOML
    with pytest.raises(SelfmotionError, match=message):
        load_scenario(_write(tmp_path, PAPER_TOML.replace(old, new, 1)))


def test_degrees_and_lines_and_gains(tmp_path):
    text = PAPER_TOML.replace(
        "q0 = [-2.0, -1.0, -2.0, 2.5, -3.0, 0.0, 0.5]", "q0_deg = [0, 30, 0, 90, 0, 0, 0]"
    )
    text = text.split("[trajectory]")[0] + (
        '[trajectory]\ntype = "line"\nstart = [0.3, 0.0, 0.5]\nend = [0.4, 0.1, 0.5]\n'
        "period = 4.0\n\n[gains]\nks = 3.0\nalpha = [1.0, 1.0, 1.0]\n"
    )
    sc = load_scenario(_write(tmp_path, text))
    np.testing.assert_allclose(sc.q0[[1, 3]], np.deg2rad([30, 90]))
    assert isinstance(sc.trajectory, StraightLine)
    assert sc.ks == 3.0 and sc.alpha == (1.0, 1.0, 1.0)


def test_missing_and_invalid_toml(tmp_path):
    with pytest.raises(SelfmotionError, match="cannot read"):
        load_scenario(tmp_path / "nope.toml")
    with pytest.raises(SelfmotionError, match="not valid TOML"):
        load_scenario(_write(tmp_path, "t_final = = 3"))
    with pytest.raises(SelfmotionError, match=r"missing required table \[start\]"):
        load_scenario(_write(tmp_path, PAPER_TOML.split("[start]")[0]))


def test_a_urdf_arm_in_a_scenario_file(tmp_path):
    from tests.bench.arm_urdf import URDF

    (tmp_path / "arm.urdf").write_text(URDF)
    text = (
        't_final = 2.0\n[robot]\nurdf = "arm.urdf"\nee_frame = "tool"\n'
        "[start]\nq0 = [0.1, 0.2, 0.3, 0.4]\n"
        '[trajectory]\ntype = "line"\nstart = [0.1, 0.1, 0.6]\nend = [0.1, 0.2, 0.6]\n'
        "period = 2.0\n"
    )
    sc = load_scenario(_write(tmp_path, text))
    assert sc.robot.n == 4 and sc.robot.ee_frame == "tool"
    with pytest.raises(SelfmotionError, match=r"only used with robot\.urdf"):
        load_scenario(
            _write(tmp_path, PAPER_TOML.replace('name = "wam"', 'name = "wam"\nee_frame = "x"'))
        )
