"""Pure pursuit (control/pure_pursuit.py): expectations worked by hand, and a closed loop.

The straight path runs east from (0, 0) to (10, 0); the robot at (2, -0.1) heading east is
0.1 m right of it. With L = 0.6 m the goal is where (x - 2)^2 + 0.1^2 = 0.6^2: x = 2 +
sqrt(0.35), i.e. (0.5916, 0.1) in the robot frame, and gamma = 2 * 0.1 / 0.6^2 = 0.5556
1/m, omega = 0.3 * 0.5556 = 0.1667 rad/s (left, toward the path).
"""
import math

import pytest

from p2p_nav_core.control import ControlInput
from p2p_nav_core.control import make_controller as _make
from p2p_nav_core.control.path import PathTracker
from p2p_nav_core.control.pure_pursuit import lookahead_m, pursuit_curvature


#: the parameters this file's hand calculations were worked out with: the class defaults
#: before the tuning (docs/benchmark.md), which changed 'lookahead_m': 0.6
HAND = {'lookahead_m': 0.6}


def make_controller(name, **params):
    """The controller, with HAND under the given parameters for pure_pursuit."""
    return _make(name, **({**HAND, **params} if name == 'pure_pursuit' else params))

LINE = [(0.0, 0.0), (10.0, 0.0)]


def _inp(pv=None, x_e=0.5, y_e=0.0, theta_e=0.0, v=0.3):
    return ControlInput(x_e=x_e, y_e=y_e, theta_e=theta_e, v=v, path=pv)


def test_right_of_a_straight_path_turns_left_by_2y_over_l2():
    pp = make_controller('pure_pursuit')
    pv = PathTracker(LINE).preview(2.0, -0.1, 0.0)
    assert pp.goal(_inp(pv)) == pytest.approx((math.sqrt(0.35), 0.1))
    c = pp.compute(_inp(pv))
    assert c.v == pytest.approx(0.3)
    assert c.omega == pytest.approx(0.3 * 2 * 0.1 / 0.36)           # 0.1667 rad/s
    assert c.omega == pytest.approx(0.16667, abs=1e-5)


def test_left_of_the_path_turns_right():
    pv = PathTracker(LINE).preview(2.0, 0.1, 0.0)
    assert make_controller('pure_pursuit').compute(_inp(pv)).omega == pytest.approx(-0.16667,
                                                                                   abs=1e-5)


def test_on_the_path_heading_along_it_drives_straight():
    pv = PathTracker(LINE).preview(2.0, 0.0, 0.0)
    c = make_controller('pure_pursuit', v=0.5).compute(_inp(pv))
    assert (c.v, c.omega) == pytest.approx((0.5, 0.0))


def test_heading_off_the_path_turns_back_to_it():
    # on the path, heading 30 deg left: the goal 0.6 m along the path is at bearing -30 deg,
    # (0.6 cos 30, -0.6 sin 30) = (0.5196, -0.3): gamma = -0.6 / 0.36, omega = -0.5 rad/s
    pv = PathTracker(LINE).preview(2.0, 0.0, math.radians(30))
    assert make_controller('pure_pursuit').compute(_inp(pv)).omega == pytest.approx(-0.5)


def test_the_lookahead_grows_with_the_speed_and_is_clamped():
    assert lookahead_m(0.5, 0.6, 1.0, 0.3, 2.0) == pytest.approx(1.1)
    assert lookahead_m(-0.5, 0.6, 1.0, 0.3, 2.0) == pytest.approx(1.1)   # |v|: backing up
    assert lookahead_m(3.0, 0.6, 1.0, 0.3, 2.0) == pytest.approx(2.0)
    assert lookahead_m(0.0, 0.1, 0.0, 0.3, 2.0) == pytest.approx(0.3)
    pp = make_controller('pure_pursuit', lookahead_gain_s=1.0)
    assert pp.lookahead(0.5) == pytest.approx(1.1)
    # at 0.5 m/s the goal of the robot 0.1 m right is 1.1 m away: gamma = 0.2 / 1.21
    pv = PathTracker(LINE).preview(2.0, -0.1, 0.0)
    assert pp.compute(_inp(pv, v=0.5)).omega == pytest.approx(0.3 * 0.2 / 1.21)


def test_without_a_path_the_goal_is_eq1s_target():
    # (0.5, 0.1): D^2 = 0.26, gamma = 0.2 / 0.26 = 0.7692, omega = 0.2308 rad/s
    c = make_controller('pure_pursuit').compute(_inp(None, x_e=0.5, y_e=0.1))
    assert c.omega == pytest.approx(0.3 * 0.2 / 0.26)
    assert c.omega == pytest.approx(0.23077, abs=1e-5)


def test_a_goal_behind_still_turns_toward_its_side():
    pp = make_controller('pure_pursuit')
    assert pp.compute(_inp(None, x_e=-0.5, y_e=0.1)).omega == pytest.approx(0.3 * 0.2 / 0.26)
    assert pp.compute(_inp(None, x_e=-0.5, y_e=-0.1)).omega == pytest.approx(-0.3 * 0.2 / 0.26)
    assert pp.compute(_inp(None, x_e=-0.5, y_e=0.0)).omega == 0.0       # straight behind


def test_a_near_goal_is_floored_at_the_smallest_lookahead():
    # (0.1, 0.05) is 0.112 m away; D is floored at lookahead_min_m = 0.3: gamma = 0.1 / 0.09
    assert pursuit_curvature(0.1, 0.05, 0.3) == pytest.approx(0.1 / 0.09)
    assert pursuit_curvature(0.0, 0.0) == 0.0
    c = make_controller('pure_pursuit').compute(_inp(None, x_e=0.1, y_e=0.05))
    assert c.omega == pytest.approx(0.3 * 0.1 / 0.09)


def test_at_the_end_of_the_path_the_goal_is_the_end():
    # 0.4 m before the end of the line, 0.1 m right: the end (10, 0) is nearer than 0.6 m
    pv = PathTracker(LINE).preview(9.6, -0.1, 0.0)
    c = make_controller('pure_pursuit').compute(_inp(pv))
    assert c.omega == pytest.approx(0.3 * 2 * 0.1 / (0.4 ** 2 + 0.1 ** 2))


@pytest.mark.parametrize('params, match', [
    ({'lookahead_min_m': 1.0, 'lookahead_max_m': 0.5}, 'lookahead_min_m'),
    ({'v': -0.1}, 'v'),
    ({'lookahead_gain_s': -1.0}, 'lookahead_gain_s'),
    ({'lookahead_m': 0.0}, 'lookahead_m'),
    ({'lookahead': 0.6}, 'unknown'),
])
def test_invalid_parameters_are_refused(params, match):
    with pytest.raises(ValueError, match=match):
        make_controller('pure_pursuit', **params)


def test_a_wheel_mismatch_leaves_about_a_centimetre(line_loop):
    # the 3 % mismatch turns the robot 0.03 * 0.3 / 0.46 = 0.0196 rad/s; pure pursuit
    # left, and balances it where v * 2 d / L^2 = that: d = 0.03 * 0.36 / 0.92 = 11.7 mm
    # left of the line (the robot drifts to the side it is turned to)
    run = line_loop(make_controller('pure_pursuit'), omega_bias_per_v=0.03 / 0.46)
    assert run.cross_track_m[-1] == pytest.approx(0.0117, abs=0.001)
