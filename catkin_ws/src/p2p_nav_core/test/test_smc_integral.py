"""smc_i (control/smc_integral.py): eq. 5 plus a bounded integral of the cross-track error.

Hand-worked one cycle: x_e = 0.5, y_e = 0.05, theta_e = 0.1, omega = 0 with the field gains
(k1 0.2, k2 0.12, k3 0, vr 0.3): eq. 5 gives v = 0.3 cos 0.1 + 0.2 * 0.5 = 0.39850 m/s and
omega = 0.09 sin 0.1 / (1 + 0.015^2) + 0.12 (0.1 + atan 0.015) = 0.008983 + 0.013800
= 0.022783 rad/s; the robot 0.05 m right of the path (e = +0.05 m) over dt = 0.05 s adds
I = 0.0025 m s, times ki.
"""
import math

import pytest

from p2p_nav_core.control import ControlInput
from p2p_nav_core.control import make_controller as _make
from p2p_nav_core.control.path import PathTracker


#: the parameters this file's hand calculations were worked out with: the class defaults
#: before the tuning (docs/benchmark.md), which changed 'k2': 0.12, 'k3': 0.0, 'ki': 0.015
HAND = {'k2': 0.12, 'k3': 0.0, 'ki': 0.015}


def make_controller(name, **params):
    """The controller, with HAND under the given parameters for smc_i."""
    return _make(name, **({**HAND, **params} if name == 'smc_i' else params))

LINE = [(0.0, 0.0), (10.0, 0.0)]
MISMATCH = 0.03 / 0.46          # 3 % of the wheel speeds: omega + 0.065 v


def _inp(pv=None, cross=float('nan'), y_e=0.05, dt=0.05):
    return ControlInput(x_e=0.5, y_e=y_e, theta_e=0.1, omega=0.0, v=0.3, dt=dt,
                        cross_track_m=cross, path=pv)


def test_one_cycle_is_eq5_plus_ki_times_the_integral():
    pv = PathTracker(LINE).preview(2.0, -0.05, 0.0)            # 0.05 m right of the path
    c = make_controller('smc_i', ki=1.0).compute(_inp(pv))
    assert c.v == pytest.approx(0.3 * math.cos(0.1) + 0.1)
    assert c.v == pytest.approx(0.39850, abs=1e-5)
    assert c.omega == pytest.approx(0.022783 + 0.0025, abs=1e-6)
    ref = make_controller('smc').compute(_inp(pv))
    assert c.omega - ref.omega == pytest.approx(0.0025)


def test_with_ki_zero_it_is_smc():
    a, b = make_controller('smc_i', ki=0.0), make_controller('smc')
    for k in range(50):
        inp = _inp(cross=-0.05 + 0.001 * k)
        assert a.compute(inp) == b.compute(inp)
    assert a.integral == 0.0


def test_the_integral_accumulates_and_pushes_toward_the_path():
    ctrl = make_controller('smc_i', ki=1.0)
    for _ in range(10):
        ctrl.compute(_inp(cross=-0.05))                         # right of the path
    assert ctrl.integral == pytest.approx(10 * 0.05 * 0.05)     # 0.025 m s
    assert ctrl.integral_term() == pytest.approx(0.025)         # turn left, rad/s
    left = make_controller('smc_i', ki=1.0)
    for _ in range(10):
        left.compute(_inp(cross=0.05))
    assert left.integral_term() == pytest.approx(-0.025)        # left of it: turn right


def test_the_error_source_path_then_cross_track_then_y_e():
    pv = PathTracker(LINE).preview(2.0, 0.02, 0.0)              # 0.02 m left
    assert make_controller('smc_i').lateral_error(_inp(pv, cross=0.3)) == pytest.approx(-0.02)
    assert make_controller('smc_i').lateral_error(_inp(None, cross=0.3)) == pytest.approx(-0.3)
    assert make_controller('smc_i').lateral_error(_inp(None, y_e=0.07)) == pytest.approx(0.07)


def test_outside_the_band_it_does_not_integrate():
    ctrl = make_controller('smc_i', ki=1.0, i_band_m=0.3)
    ctrl.compute(_inp(cross=-0.31))
    assert ctrl.integral == 0.0
    ctrl.compute(_inp(cross=-0.29))
    assert ctrl.integral == pytest.approx(0.29 * 0.05)


def test_held_off_the_path_the_integral_stays_bounded_and_unwinds_at_once():
    # the robot held 0.2 m right of the path for 1000 s: without the clamp I = 200 m s and
    # ki I = 3 rad/s; with it, ki I stops at i_limit = 0.1 rad/s (I = 0.1 / 0.015 = 6.67)
    ctrl = make_controller('smc_i')
    base = make_controller('smc').compute(_inp(cross=-0.2)).omega
    for _ in range(20000):
        c = ctrl.compute(_inp(cross=-0.2))
    assert ctrl.integral == pytest.approx(0.1 / 0.015)
    assert ctrl.integral_term() == pytest.approx(0.1)
    assert c.omega - base == pytest.approx(0.1)
    ctrl.compute(_inp(cross=0.2))                               # the error changes sign
    assert ctrl.integral == pytest.approx(0.1 / 0.015 - 0.2 * 0.05)


def test_a_bad_dt_does_not_integrate():
    ctrl = make_controller('smc_i', ki=1.0)
    for dt in (0.0, -0.05, float('nan'), float('inf')):
        ctrl.compute(_inp(cross=-0.05, dt=dt))
    assert ctrl.integral == 0.0


def test_reset_clears_the_integral():
    ctrl = make_controller('smc_i', ki=1.0)
    for _ in range(100):
        ctrl.compute(_inp(cross=-0.05))
    assert ctrl.integral > 0.0
    ctrl.reset()
    assert ctrl.integral == 0.0
    assert ctrl.compute(_inp(cross=-0.05)) == make_controller('smc_i', ki=1.0).compute(
        _inp(cross=-0.05))


def test_defaults_are_the_tunings_and_the_ros_names_are_prefixed():
    ctrl, smc = _make('smc_i'), _make('smc')
    for k in ('k1', 'vr'):                                  # eq. 5's speed, as smc's
        assert ctrl.params[k] == smc.params[k]
    # the tuning's (docs/benchmark.md): k2 0.6, k3 0.1, ki 0.03; the curvature reference
    assert (ctrl.params['k2'], ctrl.params['k3'], ctrl.params['ki']) == (0.6, 0.1, 0.03)
    assert (ctrl.params['i_limit'], ctrl.params['i_band_m'], ctrl.params['kff']) == (
        0.1, 0.3, 1.0)
    assert type(ctrl).ROS_PREFIX == 'smci_'


@pytest.mark.parametrize('params, match', [
    ({'ki': -0.1}, 'ki'), ({'i_limit': -0.1}, 'i_limit'), ({'i_band_m': -0.1}, 'i_band_m'),
    ({'k2': -0.1}, 'smc_i: k2'), ({'vr': 0.0}, 'smc_i: reference speed vr'),
    ({'ki': 2.0}, 'ki'), ({'kI': 0.1}, 'unknown'),
])
def test_invalid_parameters_are_refused(params, match):
    with pytest.raises(ValueError, match=match):
        make_controller('smc_i', **params)


def test_closed_loop_converges_on_a_straight_line(line_loop):
    # 0.3 m right of the line heading 10 deg further right, 16 m: measured 1.6 cm at the end
    # (smc: 0.4 cm); eq. 5's loop is slow and the integral slows the first approach
    run = line_loop(make_controller('smc_i'))
    assert run.station_m[-1] > 15.0
    assert abs(run.cross_track_m[-1]) < 0.02


@pytest.mark.parametrize('sign', [1.0, -1.0])
def test_a_wheel_mismatch_smc_keeps_an_offset_smc_i_removes_it(line_loop, sign):
    # 30 m, started on the line: measured smc 11.1 cm at the end, smc_i 0.05 cm
    smc = line_loop(make_controller('smc'), length_m=30.0, start=(0.0, 0.0, 0.0),
                    omega_bias_per_v=sign * MISMATCH)
    smci = line_loop(make_controller('smc_i'), length_m=30.0, start=(0.0, 0.0, 0.0),
                     omega_bias_per_v=sign * MISMATCH)
    assert sign * smc.cross_track_m[-1] > 0.08
    assert smc.final_offset_m() > 0.08
    assert smci.final_offset_m() < 0.01
    # the integral carries the mismatch: 0.065 v at eq. 5's ~0.4 m/s
    assert -smci.ctrl.integral_term() == pytest.approx(sign * MISMATCH * smci.v[-1], rel=0.1)


def test_on_the_16_m_line_the_mismatch_offset_shrinks(line_loop):
    # the 16 m convergence start with the mismatch: measured smc 11.5 cm at the end, smc_i
    # 2.7 cm (still converging: a 13 s time constant, module doc)
    smc = line_loop(make_controller('smc'), omega_bias_per_v=MISMATCH)
    smci = line_loop(make_controller('smc_i'), omega_bias_per_v=MISMATCH)
    assert smc.cross_track_m[-1] > 0.10
    assert abs(smci.cross_track_m[-1]) < 0.04


@pytest.mark.parametrize('bias_deg', [1.0, -1.0])
def test_an_imu_heading_bias_smc_keeps_an_offset_smc_i_removes_it(line_loop, bias_deg):
    # a 1 deg heading bias, 30 m from on the line: measured smc 1.7 cm, smc_i 0.07 mm
    kw = dict(length_m=30.0, start=(0.0, 0.0, 0.0), heading_bias_rad=math.radians(bias_deg))
    smc = line_loop(make_controller('smc'), **kw)
    smci = line_loop(make_controller('smc_i'), **kw)
    assert smc.final_offset_m() > 0.012
    assert smci.final_offset_m() < 0.002
