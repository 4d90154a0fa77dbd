"""Turning in place (p2p_nav_core.control.pivot): thresholds, hysteresis, direction."""
import math

import pytest

from p2p_nav_core.control.pivot import PivotTurn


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
