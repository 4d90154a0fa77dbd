"""Unit tests of p2p_nav_core.sim.plant: the simulated robot and its sensor models.

Expected values are worked out by hand from the authors' fit DAC = 421.3 v - 71.43
(so v = (DAC + 71.43) / 421.3) and a wheel track of 0.46 m.
"""
import math

import numpy as np
import pytest

from p2p_nav_core.geo.angles import yaw_to_quaternion
from p2p_nav_core.nmea.write import QUALITY_INVALID, QUALITY_RTK_FIXED, QUALITY_RTK_FLOAT
from p2p_nav_core.sim.plant import (DiffDrivePlant, GpsEvent, GpsModel, GpsParams, ImuFault,
                                    ImuModel, ImuParams, PlantParams, PlantState, SimRandom,
                                    StateHistory, start_pose, track_heading_at,
                                    track_start_heading)

V100 = (100 + 71.43) / 421.3      # 0.406907 m/s: wheel speed at DAC 100
V300 = (300 + 71.43) / 421.3      # 0.881628 m/s: the cap (DAC 300)


def run(plant, seconds):
    for _ in range(int(round(seconds / plant.p.step_s))):
        s = plant.step()
    return s


# ---------------------------------------------------------------- plant


def test_straight_drive_at_equal_dac_goes_straight_at_the_fit_speed():
    p = DiffDrivePlant(PlantParams(motor_time_constant_s=0.15))
    p.set_dac(100, 100)
    s = run(p, 20.0)
    assert s.v_mps == pytest.approx(V100, abs=1e-6)
    assert s.omega_radps == 0.0
    assert s.y_m == 0.0 and s.theta_rad == 0.0
    # A first-order lag loses tau seconds of travel: x = v (T - tau) = 0.406907 * 19.85
    # = 8.0771 m; the exact discrete sum adds v*dt/2 = 2 mm.
    assert s.x_m == pytest.approx(V100 * (20.0 - 0.15), abs=0.005)
    assert s.t_s == pytest.approx(20.0)


def test_straight_drive_along_any_heading():
    # Heading 30 deg, no lag: 10 s at 0.406907 m/s = 4.06907 m along (cos 30, sin 30).
    p = DiffDrivePlant(PlantParams(motor_time_constant_s=0.0), theta_rad=math.radians(30))
    p.set_dac(100, 100)
    s = run(p, 10.0)
    assert s.x_m == pytest.approx(4.06907 * math.cos(math.radians(30)), abs=1e-4)
    assert s.y_m == pytest.approx(4.06907 * math.sin(math.radians(30)), abs=1e-4)


def test_dac_deadband_cap_and_reverse():
    p = DiffDrivePlant(PlantParams())
    assert p.dac_to_speed(0, 0) == 0.0
    assert p.dac_to_speed(-0.0, 0) == 0.0
    assert p.dac_to_speed(1, 0) == pytest.approx(72.43 / 421.3)  # 0.1719 m/s: smallest speed
    assert p.dac_to_speed(400, 0) == pytest.approx(V300)  # capped at DAC 300
    assert p.dac_to_speed(-100, 0) == pytest.approx(-V100)  # reverse
    assert p.dac_to_speed(float('nan'), 0) == 0.0
    q = DiffDrivePlant(PlantParams(dac_deadband=20))
    assert q.dac_to_speed(20, 0) == 0.0                              # static friction
    assert q.dac_to_speed(21, 0) == pytest.approx(92.43 / 421.3)


def test_the_offset_mismatch_splits_the_fit_between_the_wheels():
    # offset -71.43 +/- 2 counts (left +, right -): left (80 + 69.43) / 421.3, right
    # (80 + 73.43) / 421.3
    p = DiffDrivePlant(PlantParams(dac_offset_mismatch=4.0, motor_time_constant_s=0.0,
                                   slip_frac=0.0, turn_slip_frac=0.0))
    assert p.dac_to_speed(80, 0) == pytest.approx(149.43 / 421.3)
    assert p.dac_to_speed(80, 1) == pytest.approx(153.43 / 421.3)
    assert p.dac_to_speed(-80, 1) == pytest.approx(-153.43 / 421.3)
    # the same DAC value on both: the right wheel 4 / 421.3 = 0.0095 m/s faster, so the
    # robot turns left at 0.0095 / 0.46 = 0.0206 rad/s, whatever the speed
    for dac in (40, 150):
        q = DiffDrivePlant(PlantParams(dac_offset_mismatch=4.0, motor_time_constant_s=0.0))
        q.set_dac(dac, dac)
        s = q.step()
        assert s.omega_radps == pytest.approx(4.0 / 421.3 / 0.46, rel=1e-6)


def test_zero_dac_stops_the_robot():
    p = DiffDrivePlant(PlantParams(motor_time_constant_s=0.1))
    p.set_dac(150, 150)
    run(p, 2.0)
    p.set_dac(0, 0)
    s = run(p, 2.0)   # 20 time constants: e^-20 of the speed is left
    assert abs(s.v_mps) < 1e-6


def test_equal_and_opposite_wheels_turn_in_place():
    # omega = (v_r - v_l) / track = 2 * 0.406907 / 0.46 = 1.769161 rad/s; v = 0.
    p = DiffDrivePlant(PlantParams(motor_time_constant_s=0.0), x_m=3.0, y_m=-2.0)
    p.set_dac(-100, 100)
    s = run(p, 1.0)
    assert s.omega_radps == pytest.approx(2 * V100 / 0.46, rel=1e-9)
    assert s.omega_radps == pytest.approx(1.769161, abs=1e-5)
    assert s.theta_rad == pytest.approx(1.769161, abs=1e-4)
    assert s.v_mps == pytest.approx(0.0, abs=1e-12)
    assert (s.x_m, s.y_m) == (pytest.approx(3.0, abs=1e-9), pytest.approx(-2.0, abs=1e-9))


def steady(prm, left, right, t_s=0.1):
    """The state of a fresh plant with ``prm`` after ``t_s`` at DAC values (left, right)."""
    p = DiffDrivePlant(prm)
    p.set_dac(left, right)
    return run(p, t_s)


def test_slip_reduces_speed_and_turn_rate():
    # slip 0.1, turn slip 0.2: omega = 0.9 * 0.8 * 1.769161 = 1.273796 rad/s;
    # straight speed 0.9 * 0.406907 = 0.366216 m/s.
    prm = PlantParams(motor_time_constant_s=0.0, slip_frac=0.1, turn_slip_frac=0.2)
    assert steady(prm, -100, 100).omega_radps == pytest.approx(1.273796, abs=1e-5)
    assert steady(prm, 100, 100).v_mps == pytest.approx(0.366216, abs=1e-6)


def test_turn_deadband_takes_a_constant_off_the_turn_rate():
    # dead band 0.1 rad/s after turn slip 0.2: one wheel still (0, 100) turns at
    # 0.8 * 0.406907 / 0.46 - 0.1 = 0.607665 rad/s, the mirror image at -0.607665; DAC
    # (100, 102) asks 0.8 * (2 / 421.3) / 0.46 = 0.008256 rad/s: below the band, no turn,
    # and the speed is that of the wheels; a pivot (-100, +100) with pivot slip 0.25 loses
    # the band first: (0.8 * 1.769161 - 0.1) * 0.75 = 0.986497 rad/s.
    prm = PlantParams(motor_time_constant_s=0.0, turn_slip_frac=0.2, turn_deadband_radps=0.1)
    assert steady(prm, 0, 100).omega_radps == pytest.approx(0.607665, abs=1e-5)
    assert steady(prm, 100, 0).omega_radps == pytest.approx(-0.607665, abs=1e-5)
    nearly = steady(prm, 100, 102)
    assert nearly.omega_radps == 0.0
    assert nearly.theta_rad == 0.0
    assert nearly.v_mps == pytest.approx(0.5 * (0.406907 + 102 / 421.3 + 71.43 / 421.3),
                                         abs=1e-5)
    pivot = PlantParams(motor_time_constant_s=0.0, turn_slip_frac=0.2, pivot_slip_frac=0.25,
                        turn_deadband_radps=0.1)
    assert steady(pivot, -100, 100).omega_radps == pytest.approx(0.986497, abs=1e-5)
    with pytest.raises(ValueError, match='turn_deadband_radps'):
        PlantParams(turn_deadband_radps=-0.01)


def test_pivot_slip_only_when_the_wheels_turn_in_opposite_directions():
    # pivot_slip 0.25 on top of turn slip 0.2: a pure pivot (-100, +100) turns at
    # 0.75 * 0.8 * 1.769161 = 1.061497 rad/s; one wheel still (0, 100): no pivot loss,
    # 0.8 * 0.406907 / 0.46 = 0.707665; both forward (50 %, 100): none either.
    prm = PlantParams(motor_time_constant_s=0.0, turn_slip_frac=0.2, pivot_slip_frac=0.25)
    assert steady(prm, -100, 100).omega_radps == pytest.approx(1.061497, abs=1e-5)
    assert steady(prm, 0, 100).omega_radps == pytest.approx(0.707665, abs=1e-5)
    no_pivot = PlantParams(motor_time_constant_s=0.0, turn_slip_frac=0.2)
    assert steady(prm, 50, 100).omega_radps == pytest.approx(
        steady(no_pivot, 50, 100).omega_radps, rel=1e-12)
    assert steady(no_pivot, 50, 100).omega_radps > 0.1
    # half opposite: wheels -w/2, +w: loss 0.25 * (w^2 / 2) / w^2 = 0.125 of omega
    r = DiffDrivePlant(prm)
    wl, wr = -0.5 * V100, V100
    r._set_wheels(wl, wr)
    expected = 0.8 * (wr - wl) / 0.46 * (1 - 0.125)
    assert run(r, 0.1).omega_radps == pytest.approx(expected, rel=1e-9)


def test_pivot_slip_bounds():
    with pytest.raises(ValueError, match='pivot_slip_frac'):
        PlantParams(pivot_slip_frac=1.0)


def test_lag_step_response_reaches_63_percent_at_one_time_constant():
    p = DiffDrivePlant(PlantParams(motor_time_constant_s=0.5, step_s=0.01))
    p.set_dac(100, 100)
    s = run(p, 0.5)
    # 1 - e^-1 = 0.632121 (the exact discretisation has no step error)
    assert s.wheel_left_mps / V100 == pytest.approx(1 - math.exp(-1), abs=1e-9)
    assert s.wheel_right_mps / V100 == pytest.approx(0.632121, abs=1e-6)
    s = run(p, 1.0)   # three time constants: 1 - e^-3 = 0.950213
    assert s.v_mps / V100 == pytest.approx(0.950213, abs=1e-6)


def test_gain_mismatch_curves_towards_the_slower_side():
    # +5 %: left 0.975, right 1.025 of 0.406907 m/s. omega = 0.05 * 0.406907 / 0.46
    # = 0.044229 rad/s, v = 0.406907: a left (CCW) circle of radius 0.46 / 0.05 = 9.2 m.
    p = DiffDrivePlant(PlantParams(motor_time_constant_s=0.0, motor_gain_mismatch_frac=0.05))
    p.set_dac(100, 100)
    s = run(p, 10.0)
    assert s.omega_radps == pytest.approx(0.044229, abs=1e-6)
    assert s.v_mps == pytest.approx(V100, abs=1e-9)
    assert s.theta_rad == pytest.approx(0.44229, abs=1e-4)
    # On the circle: x = R sin(theta), y = R (1 - cos(theta)) with R = 9.2 m.
    assert s.x_m == pytest.approx(9.2 * math.sin(0.442291), abs=1e-3)
    assert s.y_m == pytest.approx(9.2 * (1 - math.cos(0.442291)), abs=1e-3)
    assert s.y_m > 0.8
    m = DiffDrivePlant(PlantParams(motor_time_constant_s=0.0, motor_gain_mismatch_frac=-0.05))
    m.set_dac(100, 100)
    assert run(m, 10.0).y_m == pytest.approx(-s.y_m, abs=1e-9)   # the other way


def test_arc_integration_closes_a_circle():
    # Left wheel 0.406907, right at the cap 0.881628: omega = 0.474721 / 0.46 = 1.032003
    # rad/s; one turn takes 2 pi / 1.032003 = 6.0884 s and ends where it started.
    p = DiffDrivePlant(PlantParams(motor_time_constant_s=0.0, step_s=0.001))
    p.set_dac(100, 300)
    period = 2 * math.pi / ((V300 - V100) / 0.46)
    steps = int(round(period / 0.001))
    for _ in range(steps):
        s = p.step()
    assert math.hypot(s.x_m, s.y_m) < 2e-3


def test_twist_input():
    # v 0.3, omega 0.5: wheels 0.3 -/+ 0.23 * 0.5 = 0.185 / 0.415 m/s.
    p = DiffDrivePlant(PlantParams(motor_time_constant_s=0.0))
    p.set_twist(0.3, 0.5)
    s = run(p, 0.5)
    assert (s.wheel_left_mps, s.wheel_right_mps) == (pytest.approx(0.185), pytest.approx(0.415))
    assert s.v_mps == pytest.approx(0.3) and s.omega_radps == pytest.approx(0.5)
    p.set_twist(5.0, 0.0)         # capped at the fit's top speed
    assert run(p, 0.1).v_mps == pytest.approx(V300)
    p.set_twist(float('nan'), 0.0)
    assert run(p, 0.1).v_mps == 0.0


def test_params_are_validated_by_name():
    with pytest.raises(ValueError, match='motor_time_constant_s'):
        PlantParams(motor_time_constant_s=-1)
    with pytest.raises(ValueError, match='slip_frac'):
        PlantParams(slip_frac=1.0)
    with pytest.raises(ValueError, match='step_s'):
        PlantParams(step_s=0)
    with pytest.raises(ValueError, match='fix_noise_m'):
        GpsParams(fix_noise_m=float('nan'))
    with pytest.raises(ValueError, match='heading_noise_rad'):
        ImuParams(heading_noise_rad=-0.1)
    with pytest.raises(ValueError, match='seed'):
        SimRandom(-1)


# ---------------------------------------------------------------- start pose


def test_start_pose_relative_to_the_first_segment():
    east = [[0.0, 0.0], [10.0, 0.0]]
    assert start_pose(east) == (0.0, 0.0, 0.0)
    x, y, th = start_pose(east, start_offset_m=1.0, start_yaw_rad=math.pi / 2)
    assert (x, y, th) == (pytest.approx(0.0), pytest.approx(1.0), pytest.approx(math.pi / 2))
    north = [[5.0, 5.0], [5.0, 6.0], [5.0, 9.0]]
    x, y, th = start_pose(north, start_offset_m=-0.5)   # 0.5 m right of a north line: east
    assert (x, y, th) == (pytest.approx(5.5), pytest.approx(5.0), pytest.approx(math.pi / 2))


def test_start_pose_mid_track():
    # an L: 4 m east, then 4 m north. 2 m along: (2, 0) heading east; 0.5 m left of it is
    # (2, 0.5). 6 m along: (4, 2) heading north (the chord 6 -> 7 m lies on the north leg);
    # 0.5 m left of a north heading is west: (3.5, 2); turned 0.1 rad: pi/2 + 0.1.
    ell = [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0]]
    assert start_pose(ell, start_offset_m=0.5, start_station_m=2.0) == (
        pytest.approx(2.0), pytest.approx(0.5), pytest.approx(0.0))
    assert start_pose(ell, -0.0, 0.1, start_station_m=6.0) == (
        pytest.approx(4.0), pytest.approx(2.0), pytest.approx(math.pi / 2 + 0.1))
    x, y, th = start_pose(ell, start_offset_m=0.5, start_station_m=6.0)
    assert (x, y) == (pytest.approx(3.5), pytest.approx(2.0))
    # at the very end: the heading of the last 1 m (north); past it: refused by name
    assert start_pose(ell, start_station_m=8.0) == (
        pytest.approx(4.0), pytest.approx(4.0), pytest.approx(math.pi / 2))
    assert track_heading_at(ell, 3.5) == pytest.approx(math.atan2(0.5, 0.5))  # (3.5,0)->(4,.5)
    for bad in (8.5, -0.1, float('nan')):
        with pytest.raises(ValueError, match='start_station_m'):
            start_pose(ell, start_station_m=bad)


def test_start_heading_uses_a_chord_not_the_first_tiny_segment():
    # A 1 cm wiggle in the first 2 cm must not tilt the start: the 1 m chord is at
    # atan2(0, 1) = 0 even though the first segment points 26.6 deg up.
    pts = [[0.0, 0.0], [0.02, 0.01], [0.04, 0.0]] + [[0.04 + 0.02 * i, 0.0] for i in range(1, 100)]
    assert track_start_heading(pts) == pytest.approx(0.0, abs=1e-9)


# ---------------------------------------------------------------- random numbers and GPS


def _gps(seed=1, **kw):
    return GpsModel(GpsParams(**kw), SimRandom(seed).gps)


def _series(model, n=200):
    return [model.measure(PlantState(0.1 * i, 1.0, 2.0, 0.0)) for i in range(n)]


def test_same_seed_same_noise_and_different_seed_different_noise():
    a = [(s.x_m, s.vx_mps) for s in _series(_gps(7))]
    b = [(s.x_m, s.vx_mps) for s in _series(_gps(7))]
    c = [(s.x_m, s.vx_mps) for s in _series(_gps(8))]
    assert a == b
    assert a != c
    ia = ImuModel(ImuParams(heading_noise_rad=0.01), SimRandom(7).imu)
    ib = ImuModel(ImuParams(heading_noise_rad=0.01), SimRandom(7).imu)
    ya = [ia.measure(PlantState(0.02 * i, 0, 0, 0.5)) for i in range(50)]
    yb = [ib.measure(PlantState(0.02 * i, 0, 0, 0.5)) for i in range(50)]
    assert ya == yb


def test_gps_noise_has_the_configured_sigma():
    g = _gps(3, fix_noise_m=0.015, velocity_noise_mps=0.03)
    s = _series(g, 4000)
    ex = np.array([q.x_m - 1.0 for q in s])
    ey = np.array([q.y_m - 2.0 for q in s])
    ev = np.array([q.vx_mps for q in s])
    # 4000 samples: the sample std is within ~2.2 % (1/sqrt(2n)) of sigma; allow 6 %.
    assert np.std(ex) == pytest.approx(0.015, rel=0.06)
    assert np.std(ey) == pytest.approx(0.015, rel=0.06)
    assert np.std(ev) == pytest.approx(0.03, rel=0.06)
    assert abs(np.mean(ex)) < 4 * 0.015 / math.sqrt(4000)
    assert all(q.quality == QUALITY_RTK_FIXED and q.status == 'fix' for q in s)


def test_gps_correlated_noise():
    # Gauss-Markov with T = 2 s sampled every 0.1 s: lag-1 autocorrelation e^-0.05 = 0.951.
    g = _gps(4, fix_noise_m=0.02, noise_correlation_time_s=2.0)
    ex = np.array([q.x_m - 1.0 for q in _series(g, 20000)])
    r1 = np.corrcoef(ex[:-1], ex[1:])[0, 1]
    assert r1 == pytest.approx(math.exp(-0.05), abs=0.01)
    assert np.std(ex) == pytest.approx(0.02, rel=0.15)


def test_gps_antenna_offset():
    g = _gps(fix_noise_m=0.0, velocity_noise_mps=0.0, antenna_offset_m=0.3,
             antenna_offset_left_m=0.1)
    # Facing north (theta = pi/2): forward is +y, left is -x. Turning in place at 1 rad/s
    # the antenna at r = (-0.1, 0.3) moves at omega x r = (-0.3, -0.1) m/s.
    s = g.measure(PlantState(0.0, 10.0, 20.0, math.pi / 2, 0.0, 1.0))
    assert (s.x_m, s.y_m) == (pytest.approx(9.9), pytest.approx(20.3))
    assert (s.vx_mps, s.vy_mps) == (pytest.approx(-0.3), pytest.approx(-0.1))


def test_gps_speed_and_course():
    g = _gps(fix_noise_m=0.0, velocity_noise_mps=0.0)
    north = g.measure(PlantState(0.0, 0, 0, math.pi / 2, 0.5, 0.0))
    east = g.measure(PlantState(0.0, 0, 0, 0.0, 0.5, 0.0))
    west = g.measure(PlantState(0.0, 0, 0, math.pi, 0.5, 0.0))
    assert (north.course_deg == pytest.approx(0.0, abs=1e-9)
            or north.course_deg == pytest.approx(360.0))
    assert east.course_deg == pytest.approx(90.0)
    assert west.course_deg == pytest.approx(270.0)
    assert east.speed_mps == pytest.approx(0.5)


def test_gps_events():
    ev = (GpsEvent('float', 10.0, 5.0), GpsEvent('no_fix', 12.0, 2.0),
          GpsEvent.from_dict({'type': 'outage', 'start_s': 20.0, 'end_s': 21.0}))
    g = _gps(fix_noise_m=0.0, float_noise_m=0.3, events=ev)
    st = PlantState(0.0, 1.0, 2.0, 0.0)
    assert g.status(None) == 'fix'
    assert [g.status(t) for t in (9.9, 10.0, 11.9, 12.0, 13.99, 14.0, 15.0, 20.5, 21.0)] == \
        ['fix', 'float', 'float', 'no_fix', 'no_fix', 'float', 'fix', 'outage', 'fix']
    assert g.measure(st, 5.0).quality == QUALITY_RTK_FIXED
    assert g.measure(st, 5.0).x_m == 1.0                       # no fix noise configured
    fl = [g.measure(st, 10.5) for _ in range(2000)]
    assert all(q.quality == QUALITY_RTK_FLOAT for q in fl)
    assert np.std([q.x_m for q in fl]) == pytest.approx(0.3, rel=0.08)
    nf = g.measure(st, 12.5)
    assert nf.quality == QUALITY_INVALID and math.isnan(nf.x_m)
    assert g.measure(st, 20.5) is None
    with pytest.raises(ValueError, match='kind'):
        GpsEvent('lost', 0.0, 1.0)
    with pytest.raises(ValueError, match='duration_s'):
        GpsEvent.from_dict({'type': 'no_fix', 'start_s': 3.0})
    with pytest.raises(ValueError, match='unknown key'):
        GpsEvent.from_dict({'type': 'no_fix', 'start_s': 3.0, 'duration_s': 1, 'when': 2})


def test_gps_fault_events():
    # jump: the fix displaced by (dx, dy), RTK fixed quality; two jumps add up
    ev = (GpsEvent('jump', 1.0, 2.0, dx_m=1.0, dy_m=-0.5), GpsEvent('jump', 2.0, 0.5, 0.25),
          GpsEvent('empty', 4.0, 1.0), GpsEvent('disconnect', 6.0, 1.0),
          GpsEvent('no_fix', 6.5, 2.0))
    g = _gps(fix_noise_m=0.0, events=ev)
    st = PlantState(0.0, 1.0, 2.0, 0.0)
    s = g.measure(st, 1.5)
    assert (s.status, s.quality, s.x_m, s.y_m) == ('fix', QUALITY_RTK_FIXED, 2.0, 1.5)
    s = g.measure(st, 2.2)
    assert (s.x_m, s.y_m) == (2.25, 1.5)
    assert g.measure(st, 3.5).x_m == 1.0                    # over
    assert g.status(4.5) == 'empty' and g.measure(st, 4.5).quality == QUALITY_INVALID
    # disconnect is the worst: nothing to send, whatever else is active
    assert g.status(6.7) == 'disconnect' and g.measure(st, 6.7) is None
    assert g.status(7.2) == 'no_fix'
    # added at run time
    g.add_event(GpsEvent('outage', 10.0, 1.0))
    assert g.status(10.5) == 'outage' and g.measure(st, 10.5) is None
    with pytest.raises(ValueError):
        g.add_event({'type': 'outage'})
    with pytest.raises(ValueError, match='dx_m'):
        GpsEvent('jump', 0.0, 1.0, dx_m=math.nan)


def test_imu_fault_windows():
    f = ImuFault.from_dict({'type': 'zero_quaternion', 'start_s': 2.0, 'end_s': 2.5})
    assert (f.kind, f.start_s, f.duration_s, f.scale) == ('zero_quaternion', 2.0, 0.5, 1.5)
    assert [f.active(t) for t in (None, 1.99, 2.0, 2.49, 2.5)] == \
        [False, False, True, True, False]
    for bad, what in (({'type': 'melt', 'start_s': 0, 'duration_s': 1}, 'kind'),
                      ({'type': 'silence', 'duration_s': 1}, 'start_s'),
                      ({'type': 'silence', 'start_s': 0}, 'duration_s'),
                      ({'type': 'silence', 'start_s': 0, 'duration_s': 0}, 'duration_s'),
                      ({'type': 'silence', 'start_s': 0, 'duration_s': 1, 'x': 1}, 'unknown')):
        with pytest.raises(ValueError, match=what):
            ImuFault.from_dict(bad)


def test_state_history_gives_the_delayed_state():
    h = StateHistory(max_age_s=1.0)
    for i in range(500):
        h.append(PlantState(0.01 * i, 0.01 * i, 0.0, 0.0))
    assert h.at(4.99 - 0.05).x_m == pytest.approx(4.94)
    assert h.at(4.945).x_m == pytest.approx(4.94)      # zero-order hold
    # States older than max_age_s are dropped (in batches of 64 steps, so at most 0.64 s
    # more is kept): the oldest left is between 4.99 - 1.0 - 0.65 and 4.99 - 1.0.
    assert 3.34 <= h.at(0.0).t_s <= 3.99
    with pytest.raises(ValueError):
        h.append(PlantState(1.0, 0, 0, 0))


# ---------------------------------------------------------------- IMU


def test_imu_bias_and_noise():
    m = ImuModel(ImuParams(heading_noise_rad=0.01, heading_bias_rad=0.035,
                           gyro_noise_radps=0.02), SimRandom(5).imu)
    out = [m.measure(PlantState(0.02 * i, 0, 0, 1.0, 0.0, 0.3)) for i in range(5000)]
    yaw = np.array([o[0] for o in out])
    gyro = np.array([o[1] for o in out])
    assert np.mean(yaw) == pytest.approx(1.035, abs=4 * 0.01 / math.sqrt(5000))
    assert np.std(yaw) == pytest.approx(0.01, rel=0.06)
    assert np.mean(gyro) == pytest.approx(0.3, abs=4 * 0.02 / math.sqrt(5000))
    assert np.std(gyro) == pytest.approx(0.02, rel=0.06)


def test_imu_yaw_is_wrapped():
    m = ImuModel(ImuParams(heading_noise_rad=0.0, heading_bias_rad=0.2), SimRandom(1).imu)
    yaw, _ = m.measure(PlantState(0.0, 0, 0, 3.1))
    assert yaw == pytest.approx(3.3 - 2 * math.pi)


def test_imu_drift_is_a_random_walk():
    # Random walk: after T = 100 s the drift has std sigma sqrt(T) = 0.002 * 10 = 0.02 rad.
    rnd = SimRandom(11)
    drifts = []
    for _ in range(600):
        m = ImuModel(ImuParams(heading_noise_rad=0.0, heading_drift_rad_per_sqrt_s=0.002),
                     rnd.imu)
        for i in range(101):
            m.measure(PlantState(1.0 * i, 0, 0, 0.0))
        drifts.append(m.drift_rad)
    # 600 walks: the std estimate is within ~3 % (1/sqrt(2n)); allow 10 %.
    assert np.std(drifts) == pytest.approx(0.02, rel=0.1)


def test_yaw_to_quaternion():
    x, y, z, w = yaw_to_quaternion(math.pi / 2)
    assert (x, y) == (0.0, 0.0)
    assert (z, w) == (pytest.approx(math.sqrt(0.5)), pytest.approx(math.sqrt(0.5)))
    # yaw back from the quaternion (as imu_driver computes it): atan2(2 w z, 1 - 2 z^2)
    for yaw in (-3.0, -1.0, 0.0, 0.7, 3.1):
        x, y, z, w = yaw_to_quaternion(yaw)
        assert math.atan2(2 * w * z, 1 - 2 * z * z) == pytest.approx(yaw)


def test_gps_flicker():
    # a 0.3 s float every 1-2 s inside the window, the first at its start; RTK fixed between
    ev = GpsEvent.from_dict({'type': 'flicker', 'start_s': 10.0, 'duration_s': 20.0,
                             'seed': 4})
    g = _gps(fix_noise_m=0.0, events=(ev,))
    t = np.arange(0.0, 40.0, 0.01)
    st = np.array([g.status(x) for x in t])
    assert set(st) == {'fix', 'float'}
    assert (st[t < 10.0] == 'fix').all() and (st[t >= 30.0] == 'fix').all()
    assert st[np.searchsorted(t, 10.0)] == 'float'
    on = t[1:][(st[1:] == 'float') & (st[:-1] == 'fix')]        # spell starts
    off = t[1:][(st[1:] == 'fix') & (st[:-1] == 'float')]
    starts = on
    assert starts[0] == pytest.approx(10.0)
    full = starts + 0.3 <= 30.0                                  # the window cuts the last
    assert np.allclose(off[:len(starts)][full] - starts[full], 0.3, atol=0.011)
    gaps = np.diff(starts)
    assert gaps.min() >= 1.0 - 0.011 and gaps.max() <= 2.0 + 0.011
    assert 10 <= len(starts) <= 20                              # 20 s / (1..2 s)
    assert g.measure(PlantState(0.0, 1.0, 2.0, 0.0), 10.1).quality == QUALITY_RTK_FLOAT
    # the same seed flickers the same way; another seed differently
    same = GpsEvent('flicker', 10.0, 20.0, seed=4)
    assert [same.active(x) for x in t] == [ev.active(x) for x in t]
    other = GpsEvent('flicker', 10.0, 20.0, seed=5)
    assert [other.active(x) for x in t] != [ev.active(x) for x in t]
    with pytest.raises(ValueError, match='min_gap_s'):
        GpsEvent('flicker', 0.0, 5.0, float_s=0.5, min_gap_s=0.4)


# -- the calibrated twin's IMU errors (issue 13) ------------------------------------------

def test_imu_wander_is_gauss_markov_with_its_sigma_and_time():
    # Stationary first-order Gauss-Markov: std sigma, correlation exp(-lag / tau).
    p = ImuParams(heading_noise_rad=0.0, heading_wander_rad=0.05, heading_wander_time_s=2.0)
    m = ImuModel(p, SimRandom(5).imu)
    w = np.array([m.measure(PlantState(0.02 * i, 0, 0, 0.0))[0] for i in range(100000)])
    assert np.std(w) == pytest.approx(0.05, rel=0.1)
    lag = 100                           # 2 s at 50 Hz = one correlation time
    r = np.corrcoef(w[:-lag], w[lag:])[0, 1]
    assert r == pytest.approx(math.exp(-1.0), abs=0.08)


@pytest.mark.parametrize('params, base', [
    (ImuParams(heading_wander_rad=0.0), 0.5),       # wander off
    (ImuParams(heading_bias_rad=0.02), 0.52),       # no start-up spread (sd 0)
])
def test_imu_without_wander_or_spread_keeps_its_noise_stream(params, base):
    # an IMU error that is off draws nothing more: the yaw is theta (+ bias) + noise * the
    # same normal draws
    a = ImuModel(params, SimRandom(3).imu)
    rng = SimRandom(3).imu
    for i in range(5):
        yaw, _ = a.measure(PlantState(0.02 * i, 0, 0, 0.5))
        n_yaw, _ = rng.standard_normal(2)
        assert yaw == pytest.approx(base + 0.005 * n_yaw, abs=1e-12)


def test_imu_iron_error_is_a_sinusoid_of_the_heading():
    p = ImuParams(heading_noise_rad=0.0, heading_hard_iron_rad=0.1,
                  heading_hard_iron_phase_rad=0.5, heading_soft_iron_rad=0.02)
    m = ImuModel(p, SimRandom(1).imu)
    # hard iron 0.1 sin(theta + 0.5), soft iron 0.02 sin(2 theta)
    for theta in (0.0, 1.0, -2.0):
        want = 0.1 * math.sin(theta + 0.5) + 0.02 * math.sin(2 * theta)
        assert m.iron_error(theta) == pytest.approx(want)
    yaw, _ = m.measure(PlantState(0.0, 0, 0, math.pi / 2))
    assert yaw == pytest.approx(math.pi / 2 + 0.1 * math.cos(0.5), abs=1e-12)


def test_imu_lag_is_a_first_order_filter_of_the_heading():
    # A step of the heading from 0 to 1 rad at t = 0: after one time constant the yaw
    # has gone 1 - exp(-1) of the way (sampled at 50 Hz: exact for a discrete filter).
    m = ImuModel(ImuParams(heading_noise_rad=0.0, heading_lag_s=0.5), SimRandom(1).imu)
    assert m.measure(PlantState(0.0, 0, 0, 0.0))[0] == 0.0
    for i in range(1, 26):
        yaw, _ = m.measure(PlantState(0.02 * i, 0, 0, 1.0))
    assert yaw == pytest.approx(1.0 - math.exp(-1.0), abs=1e-9)
    # across +-pi it takes the short way
    m = ImuModel(ImuParams(heading_noise_rad=0.0, heading_lag_s=0.5), SimRandom(1).imu)
    m.measure(PlantState(0.0, 0, 0, 3.1))
    yaw, _ = m.measure(PlantState(0.02, 0, 0, -3.1))
    assert abs(yaw) > 3.0


def test_imu_startup_bias_is_one_draw_per_model():
    # heading_bias_sd_rad: one draw at the first reading, then the same offset at every
    # reading; another start-up (model) draws another; over many start-ups the draws have
    # the given standard deviation around heading_bias_rad
    p = ImuParams(heading_noise_rad=0.0, heading_bias_rad=0.01, heading_bias_sd_rad=0.05)
    m = ImuModel(p, SimRandom(4).imu)
    yaws = [m.measure(PlantState(0.02 * i, 0, 0, 0.3))[0] for i in range(50)]
    assert max(yaws) - min(yaws) < 1e-12
    assert yaws[0] == pytest.approx(0.3 + 0.01 + m.startup_bias_rad, abs=1e-12)
    draws = []
    for seed in range(400):
        m = ImuModel(p, SimRandom(seed).imu)
        draws.append(m.measure(PlantState(0.0, 0, 0, 0.0))[0] - 0.01)
    assert np.std(draws) == pytest.approx(0.05, rel=0.12)
    assert abs(np.mean(draws)) < 4 * 0.05 / math.sqrt(400)
    assert len(set(draws)) == 400


@pytest.mark.parametrize('kw', [{'heading_wander_rad': -0.1}, {'heading_wander_time_s': 0.0},
                                {'heading_bias_sd_rad': -0.01},
                                {'heading_hard_iron_rad': -0.01}, {'heading_lag_s': -1.0},
                                {'heading_soft_iron_phase_rad': float('nan')}])
def test_imu_twin_params_are_checked(kw):
    with pytest.raises(ValueError, match=next(iter(kw))):
        ImuParams(**kw)
