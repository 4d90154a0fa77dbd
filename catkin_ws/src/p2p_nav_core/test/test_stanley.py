"""Stanley (control/stanley.py) on a virtual bicycle: hand-worked cases and a closed loop.

Defaults: v 0.3 m/s, k 1/s, k_soft 0.1 m/s, wheelbase L 0.5 m, delta_max 1 rad. The robot at
(2, -0.1) heading east beside the path y = 0 (east): its front axle (2.5, -0.1) is 0.1 m
right of the path, psi_e = 0, so at 0.3 m/s delta = atan(1 * 0.1 / (0.1 + 0.3)) =
atan(0.25) = 0.2450 rad and omega = 0.3 tan(delta) / 0.5 = 0.3 * 0.25 / 0.5 = 0.15 rad/s.
"""
import math

import pytest

from p2p_nav_core.control import ControlInput
from p2p_nav_core.control import make_controller as _make
from p2p_nav_core.control.path import PathTracker
from p2p_nav_core.control.stanley import stanley_steering


#: the parameters this file's hand calculations were worked out with: the class defaults
#: before the tuning (docs/benchmark.md), which changed 'wheelbase_m': 0.5
HAND = {'wheelbase_m': 0.5}


def make_controller(name, **params):
    """The controller, with HAND under the given parameters for stanley."""
    return _make(name, **({**HAND, **params} if name == 'stanley' else params))

LINE = [(0.0, 0.0), (10.0, 0.0)]


def _inp(pv=None, x_e=0.5, y_e=0.0, theta_e=0.0, v=0.3, omega=0.0):
    return ControlInput(x_e=x_e, y_e=y_e, theta_e=theta_e, v=v, omega=omega, path=pv)


def test_the_steering_law():
    assert stanley_steering(0.0, -0.1, 0.3, 1.0, 0.1, 1.0) == pytest.approx(math.atan(0.25))
    assert stanley_steering(0.0, 0.1, 0.3, 1.0, 0.1, 1.0) == pytest.approx(-math.atan(0.25))
    assert stanley_steering(0.2, 0.0, 0.3, 1.0, 0.1, 1.0) == pytest.approx(0.2)
    # psi_e 0.1 and e 0.2 m left at 0.9 m/s: 0.1 - atan(0.2 / 1.0) = -0.0974 rad
    assert stanley_steering(0.1, 0.2, 0.9, 1.0, 0.1, 1.0) == pytest.approx(0.1 - math.atan(0.2))
    assert stanley_steering(0.0, -0.1, -0.3, 1.0, 0.1, 1.0) == pytest.approx(math.atan(0.25))
    assert stanley_steering(0.0, -5.0, 0.0, 1.0, 0.1, 1.0) == 1.0      # clamped
    assert stanley_steering(-2.0, 0.0, 0.3, 1.0, 0.1, 0.7) == -0.7


def test_right_of_the_path_turns_left():
    pv = PathTracker(LINE).preview(2.0, -0.1, 0.0)
    st = make_controller('stanley')
    psi_e, e, curvature = st.errors(_inp(pv))
    assert (psi_e, e, curvature) == pytest.approx((0.0, -0.1, 0.0))
    c = st.compute(_inp(pv))
    assert c.v == pytest.approx(0.3)
    assert c.omega == pytest.approx(0.15)


def test_left_of_the_path_turns_right():
    pv = PathTracker(LINE).preview(2.0, 0.1, 0.0)
    assert make_controller('stanley').compute(_inp(pv)).omega == pytest.approx(-0.15)


def test_the_front_axle_carries_the_heading_error_into_e():
    # on the path heading 10 deg left: the front axle (2 + 0.5 cos 10, 0.5 sin 10) is
    # 0.0868 m left and psi_e = -0.1745 rad: delta = -0.1745 - atan(0.0868 / 0.4) = -0.3883
    th = math.radians(10.0)
    pv = PathTracker(LINE).preview(2.0, 0.0, th)
    psi_e, e, _ = make_controller('stanley').errors(_inp(pv))
    assert psi_e == pytest.approx(-th)
    assert e == pytest.approx(0.5 * math.sin(th))
    delta = -th - math.atan(0.5 * math.sin(th) / 0.4)
    assert delta == pytest.approx(-0.3883, abs=1e-4)
    c = make_controller('stanley').compute(_inp(pv))
    assert c.omega == pytest.approx(0.3 * math.tan(delta) / 0.5)


def test_the_wheelbase_sets_the_front_axle_and_the_turn_rate():
    # L = 1 m, heading 10 deg left on the path: e = sin 10 deg = 0.1736 m
    th = math.radians(10.0)
    pv = PathTracker(LINE).preview(2.0, 0.0, th)
    st = make_controller('stanley', wheelbase_m=1.0)
    assert st.errors(_inp(pv))[1] == pytest.approx(math.sin(th))
    delta = -th - math.atan(math.sin(th) / 0.4)
    assert st.compute(_inp(pv)).omega == pytest.approx(0.3 * math.tan(delta) / 1.0)


def test_at_standstill_far_off_the_path_the_steering_is_clamped():
    # 2 m right at v = 0: atan(1 * 2 / 0.1) = 1.52 rad, clamped to 1 rad: 0.3 tan 1 / 0.5
    pv = PathTracker(LINE).preview(2.0, -2.0, 0.0)
    c = make_controller('stanley').compute(_inp(pv, v=0.0))
    assert c.omega == pytest.approx(0.3 * math.tan(1.0) / 0.5)
    assert c.omega == pytest.approx(0.9344, abs=1e-4)


def test_the_front_axle_past_a_corner_uses_the_next_leg():
    # east to (5, 0) then north; the robot at (5.1, 0.6) heading north (a pivot done), 0.1 m
    # right of the north leg; the front axle (5.1, 1.1) too: delta = atan(0.25), omega 0.15
    pv = PathTracker([(0.0, 0.0), (5.0, 0.0), (5.0, 5.0)]).preview(5.1, 0.6, math.pi / 2)
    st = make_controller('stanley')
    psi_e, e, _ = st.errors(_inp(pv))
    assert (psi_e, e) == pytest.approx((0.0, -0.1))
    assert st.compute(_inp(pv)).omega == pytest.approx(0.15)


def test_yaw_rate_damping_opposes_the_measured_turn():
    # on the path heading along it, turning at 0.2 rad/s: delta = -0.5 * 0.2 = -0.1 rad
    pv = PathTracker(LINE).preview(2.0, 0.0, 0.0)
    c = make_controller('stanley', yaw_damping_s=0.5).compute(_inp(pv, omega=0.2))
    assert c.omega == pytest.approx(0.3 * math.tan(-0.1) / 0.5)
    assert make_controller('stanley').compute(_inp(pv, omega=0.2)).omega == 0.0   # off


def test_without_a_path_it_steers_on_eq1s_errors():
    # psi_e = theta_e = 0.05, e = -y_e = -0.1: delta = 0.05 + atan(0.25) = 0.2950 rad
    c = make_controller('stanley').compute(_inp(None, y_e=0.1, theta_e=0.05))
    delta = 0.05 + math.atan(0.25)
    assert c.omega == pytest.approx(0.3 * math.tan(delta) / 0.5)
    left = make_controller('stanley').compute(_inp(None, y_e=-0.1, theta_e=0.0))
    assert left.omega == pytest.approx(-0.15)               # target to the right: turn right


@pytest.mark.parametrize('params, match', [
    ({'v': -0.1}, 'v'), ({'k': -1.0}, 'k'), ({'k_soft': 0.0}, 'k_soft'),
    ({'wheelbase_m': 0.0}, 'wheelbase_m'), ({'delta_max': 1.6}, 'delta_max'),
    ({'yaw_damping_s': -0.1}, 'yaw_damping_s'), ({'wheelbase': 0.5}, 'unknown'),
])
def test_invalid_parameters_are_refused(params, match):
    with pytest.raises(ValueError, match=match):
        make_controller('stanley', **params)


def test_a_wheel_mismatch_leaves_about_a_centimetre(line_loop):
    # the mismatch turns the robot left at b = 0.03 * 0.3 / 0.46 = 0.0196 rad/s; Stanley
    # balances it where (v / L) k e / (k_soft + v) = b: e = b L (k_soft + v) / (v k)
    # = 0.0196 * 0.5 * 0.4 / 0.3 = 13.0 mm left
    run = line_loop(make_controller('stanley'), omega_bias_per_v=0.03 / 0.46)
    assert run.cross_track_m[-1] == pytest.approx(0.0130, abs=0.0005)


def test_an_unknown_error_is_nan_not_a_full_lock():
    # min/max would clamp a NaN steering angle to -delta_max: a finite hard right turn
    # that the node's non-finite check would not catch
    c = make_controller('stanley').compute(_inp(None, y_e=math.nan))
    assert math.isnan(c.omega)
