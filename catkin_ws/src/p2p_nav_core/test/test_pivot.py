"""Turning in place (p2p_nav_core.control.pivot): thresholds, hysteresis, direction."""
import math

import pytest

from p2p_nav_core.control.pivot import DEFAULT_MAX_OMEGA_RADPS, MAX_RAMP_STEP_S, PivotTurn


def test_enters_above_the_threshold_and_leaves_below_the_exit():
    p = PivotTurn(enter_rad=1.0, exit_rad=0.15, omega_radps=1.0)
    assert p.update(0.9) is None and not p.active      # below enter: the controller drives
    assert p.update(1.2) == 1.0 and p.active           # CCW towards a target on the left
    assert p.update(0.5) == 1.0                         # hysteresis: still turning
    assert p.update(0.16) == 1.0
    assert p.update(0.14) is None and not p.active     # below exit: done
    assert p.update(0.9) is None                        # no new pivot below enter


def test_turns_clockwise_for_a_target_on_the_right():
    p = PivotTurn(1.0, 0.15, 0.8)
    assert p.update(-1.6) == -0.8
    assert p.update(-0.7) == -0.8


def test_keeps_its_direction_through_the_180_degree_flip():
    # a target behind: theta_e jumps between +pi and -pi with noise; the turn goes on
    p = PivotTurn(1.0, 0.15, 1.0)
    assert p.update(3.1) == 1.0
    assert p.update(-3.1) == 1.0
    assert p.update(2.0) == 1.0


def test_an_overshoot_ends_the_pivot():
    # turning CCW, the error changed sign within 90 deg: past the line, stop turning
    p = PivotTurn(1.0, 0.15, 1.0)
    p.update(1.5)
    assert p.update(-0.3) is None and not p.active


def test_off_and_non_finite():
    off = PivotTurn(enter_rad=0.0, exit_rad=0.0)
    assert off.update(3.0) is None and not off.active
    p = PivotTurn()
    p.update(2.0)
    assert p.update(float('nan')) is None and not p.active


def test_reset_stops_a_pivot():
    p = PivotTurn()
    p.update(2.0)
    p.reset()
    assert not p.active and p.update(0.5) is None


@pytest.mark.parametrize('kwargs, match', [
    ({'enter_rad': 1.0, 'exit_rad': 1.0}, 'pivot_exit_rad'),
    ({'enter_rad': 1.0, 'exit_rad': 0.0}, 'pivot_exit_rad'),
    ({'enter_rad': 4.0}, 'pivot_enter_rad'),
    ({'enter_rad': -0.1}, 'pivot_enter_rad'),
    ({'omega_radps': 0.0}, 'pivot_omega_radps'),
    ({'omega_radps': float('nan')}, 'pivot_omega_radps'),
    ({'exit_rad': math.inf}, 'pivot_exit_rad'),
])
def test_validation_names_the_parameter(kwargs, match):
    with pytest.raises(ValueError, match=match):
        PivotTurn(**kwargs)


def test_a_pivot_interrupted_by_a_stop_resumes_down_to_the_exit():
    # stopped 60 deg into a 90 deg turn: 30 deg (0.52 rad) left, below enter (1.0 rad)
    p = PivotTurn(1.0, 0.15, 1.0)
    assert p.update(1.57) == 1.0
    p.interrupt()
    p.interrupt()                       # every stopped cycle interrupts again
    assert not p.active
    assert p.update(0.52) == 1.0 and p.resumed      # resumed, though below enter
    assert p.update(0.1) is None        # and ends at exit as any pivot
    # without a pivot in progress an interruption changes nothing
    q = PivotTurn(1.0, 0.15, 1.0)
    q.interrupt()
    assert q.update(0.52) is None
    # a resumption is for the first cycle after the stop only; reset forgets it
    r = PivotTurn(1.0, 0.15, 1.0)
    r.update(1.57)
    r.interrupt()
    r.reset()
    assert r.update(0.52) is None


def test_leaving_a_corner_arms_a_pivot_above_the_exit():
    # a 50 deg corner: below enter (57 deg), so without arm() the controller would take it
    p = PivotTurn(1.0, 0.15, 1.0)
    assert p.update(math.radians(50)) is None
    p.arm()
    assert p.update(math.radians(50)) == 1.0 and p.resumed
    # armed, but already within the exit: nothing, and the arming is used up
    q = PivotTurn(1.0, 0.15, 1.0)
    q.arm()
    assert q.update(0.1) is None
    assert q.update(0.5) is None


def test_a_stalled_pivot_ramps_its_rate_until_it_turns_then_keeps_it():
    p = PivotTurn(1.0, 0.15, 1.0, 2.0)
    # standing (gyro 0): 1 rad/s until STALL_S = 1 s after the first slow cycle
    for k in range(21):                 # 0.0 .. 1.0 s at 20 Hz
        rate = p.update(1.5, 0.05 * k, 0.0)
    assert rate == pytest.approx(1.0) and p.stalled and not p.ramping
    # then +0.5 rad/s per second: 1.5 s later 1.75 rad/s
    for k in range(21, 51):
        rate = p.update(1.5, 0.05 * k, 0.0)
    assert rate == pytest.approx(1.0 + 0.5 * 1.5)
    assert p.ramping
    # it turns (the gyro 0.8 rad/s > a quarter of 1.75): the rate stays, also later
    assert p.update(1.4, 2.55, 0.8) == pytest.approx(rate) and not p.stalled
    assert p.update(1.3, 5.0, 0.8) == pytest.approx(rate)
    # stalled again for long: at most max_omega_radps
    for k in range(200):
        top = p.update(1.2, 5.05 + 0.05 * k, 0.0)
    assert top == pytest.approx(2.0) and p.stalled
    # the pivot ends below the exit; the next one starts at the rate that turned the
    # robot (1.75 rad/s), clockwise
    assert p.update(0.1, 20.0, 0.0) is None
    assert p.update(-1.5, 20.05, 0.0) == pytest.approx(-1.75) and not p.ramping


def test_a_stop_keeps_the_rate_and_restarts_the_stall_count():
    p = PivotTurn(1.0, 0.15, 1.0, 2.0)
    for k in range(41):                 # 2 s standing: 1 s of ramp, 1.5 rad/s
        rate = p.update(-1.5, 0.05 * k, 0.0)
    assert rate == pytest.approx(-1.5)
    p.interrupt()                       # a lost fix: the pivot resumes after it
    assert p.update(-1.4, 10.0, 0.0) == pytest.approx(-1.5)       # its rate, no jump
    assert p.resumed and not p.stalled                           # the stall counts afresh
    assert p.update(-1.4, 10.5, 0.0) == pytest.approx(-1.5)
    # a gap of seconds between cycles ramps by at most 0.5 * MAX_RAMP_STEP_S
    assert p.update(-1.4, 11.0, 0.0) == pytest.approx(-1.5)
    assert p.update(-1.4, 16.0, 0.0) == pytest.approx(-1.5 - 0.5 * MAX_RAMP_STEP_S)
    # a gyro that reads NaN (or none) does not ramp
    for k in range(40):
        assert p.update(-1.4, 16.05 + 0.05 * k, math.nan) == pytest.approx(-1.6)


def test_a_pivot_that_turns_never_ramps_and_a_turn_the_wrong_way_is_a_stall():
    p = PivotTurn(1.0, 0.15, 1.0, 2.0)
    for k in range(100):                # the gyro at 0.8 of the rate: no ramp
        assert p.update(-1.5, 0.05 * k, -0.8) == pytest.approx(-1.0)
    q = PivotTurn(1.0, 0.15, 1.0, 2.0)
    for k in range(60):                 # turning at 0.8 rad/s, but the other way
        rate = q.update(-1.5, 0.05 * k, 0.8)
    assert q.ramping and rate < -1.0
    # no ramp without the gyro, and none with max_omega_radps = omega_radps
    r = PivotTurn(1.0, 0.15, 1.0, 1.0)
    s = PivotTurn()
    for k in range(100):
        assert r.update(1.5, 0.05 * k, 0.0) == pytest.approx(1.0)
        assert s.update(1.5) == pytest.approx(1.0)
    with pytest.raises(ValueError, match='pivot_max_omega_radps'):
        PivotTurn(1.0, 0.15, 1.0, 0.5)
    # without a ceiling given, a rate above the default ceiling is its own ceiling
    assert PivotTurn(1.0, 0.15, 2.5).max_omega_radps == 2.5
    assert PivotTurn().max_omega_radps == DEFAULT_MAX_OMEGA_RADPS
