"""drive_controller's pure logic: wheel equations, DAC values, safety selection."""
import math

import pytest
from hypothesis import assume, given, strategies as st

from p2p_nav_core.control.kinematics import DacFit, wheel_speeds, wheel_speeds_paper

from drive_controller.mapping import dac_pair, is_pivot, select_command

FIT = DacFit()          # 421.3 * v - 71.43, cap 300
TRACK = 0.46            # a = 0.23


# Magnitudes away from 0 and a random sign (filtering zeros out with assume() makes
# hypothesis's filter-too-much health check fail at random).
_NONZERO_V = st.builds(lambda m, s: m * s, st.floats(1e-3, 2), st.sampled_from((-1.0, 1.0)))
_NONZERO_W = st.builds(lambda m, s: m * s, st.floats(1e-3, 3), st.sampled_from((-1.0, 1.0)))


@given(_NONZERO_V, _NONZERO_W)
def test_difference_form_matches_paper_form_where_defined(v, omega):
    a = TRACK / 2
    r = v / omega
    assume(abs(r - a) > 1e-3 and abs(r + a) > 1e-3)      # the paper's form is singular there
    lp, rp = wheel_speeds_paper(v, omega, TRACK)
    ld, rd = wheel_speeds(v, omega, TRACK)
    assert ld == pytest.approx(lp, rel=1e-9, abs=1e-9)
    assert rd == pytest.approx(rp, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize('v, omega, rev, pair', [
    (0.5, 0.0, False, (139, 139)),     # 421.3*0.5 - 71.43 = 139.22 -> 139
    (1.0, 0.0, False, (300, 300)),     # 349.87 -> cap 300
    (0.0, 0.0, False, (0, 0)),         # v <= 0 -> 0
    (-0.5, 0.0, False, (0, 0)),        # no reverse by default
    (-0.5, 0.0, True, (-139, -139)),   # reverse: sign selects the direction
    (0.1, 0.0, False, (0, 0)),         # 42.13 - 71.43 < 0: dead band
    # v 0.5, omega 1: wheels 0.5 -/+ 0.23 = 0.27, 0.73 -> 42.321 -> 42, 236.119 -> 236
    (0.5, 1.0, False, (42, 236)),
    # pivot v 0, omega 2: -0.46, +0.46 -> 0 (or -122 with reverse), 193.798 - 71.43 -> 122
    (0.0, 2.0, False, (0, 122)),
    (0.0, 2.0, True, (-122, 122)),
    (float('nan'), 0.0, True, (0, 0)),
    (0.5, float('inf'), True, (0, 0)),
])
def test_dac_pair_hand_computed(v, omega, rev, pair):
    assert dac_pair(v, omega, FIT, TRACK, rev) == pair


def test_select_command():
    P = 0.05                        # 20 Hz control period
    assert select_command((0.5, 0.1), 0.1, 0.5, False, P) == ((0.5, 0.1), '')
    assert select_command((0.5, 0.1), 0.1, 0.5, True, P)[0] is None       # stop latched
    assert select_command(None, math.inf, 0.5, False, P)[0] is None       # nothing yet
    assert select_command((0.5, 0.1), 0.6, 0.5, False, P)[0] is None      # stale
    assert select_command((0.5, 0.1), math.nan, 0.5, False, P)[0] is None
    assert select_command((math.nan, 0.1), 0.0, 0.5, False, P)[0] is None  # non-finite
    assert 'older' in select_command((0.5, 0.1), 0.6, 0.5, False, P)[1]
    # received after now: ROS time went back (a restarted sim), its sender may be dead
    cmd, why = select_command((0.5, 0.1), -30.0, 0.5, False, P)
    assert cmd is None and why == 'cmd_vel received after now: ROS time went back'
    assert select_command((0.5, 0.1), 0.0, 0.5, False, P) == ((0.5, 0.1), '')


@pytest.mark.parametrize('age_s, drive', [
    # stale when age + period > timeout: 0.5 - 0.05 = 0.45 s is the last age still driven
    (0.40, True),       # 0.40 + 0.05 = 0.45 <= 0.5
    (0.44, True),       # 0.49 <= 0.5: the next tick (age 0.49) still comes before 0.5 s
    (0.46, False),      # 0.51 > 0.5: held until the next tick it would be 0.51 s old
    (0.49, False),      # the old rule (age <= timeout) drove here, and the receiver then
                        # held it until age 0.54 s
    (0.50, False),
])
def test_select_command_stale_before_the_next_tick(age_s, drive):
    cmd, reason = select_command((0.5, 0.1), age_s, 0.5, False, 0.05)
    assert (cmd is not None) == drive
    assert (reason == '') == drive


def test_select_command_last_tick_before_the_deadline():
    # ticks every 0.05 s at a phase of 0.013 s after the last command: ages 0.013, 0.063,
    # ... The last one driven is 0.413 (0.463 <= 0.5), the first zero is at 0.463
    # (0.513 > 0.5), i.e. before the 0.5 s deadline, not after it (0.513 under the old rule).
    ages = [0.013 + 0.05 * k for k in range(12)]
    first_zero = next(a for a in ages if select_command((0.5, 0.1), a, 0.5, False, 0.05)[0]
                      is None)
    assert first_zero == pytest.approx(0.463)


def test_pivot_reverses_one_wheel_without_allow_reverse():
    # v = 0, omega = 1 rad/s: wheels -/+ 0.23 m/s -> DAC 421.3 * 0.23 - 71.43 = 25.47 -> 25
    assert dac_pair(0.0, 1.0, FIT, TRACK, allow_reverse=False, allow_pivot=True) == (-25, 25)
    assert dac_pair(0.0, -1.0, FIT, TRACK, allow_reverse=False, allow_pivot=True) == (25, -25)
    # without allow_pivot the authors' rule: the backward wheel gets 0
    assert dac_pair(0.0, 1.0, FIT, TRACK, allow_reverse=False, allow_pivot=False) == (0, 25)
    # not a pivot (v > 0): no reverse without allow_reverse, whatever allow_pivot says;
    # the right wheel 0.24 m/s -> 421.3 * 0.24 - 71.43 = 29.68 -> 30
    assert dac_pair(0.01, 1.0, FIT, TRACK, allow_reverse=False, allow_pivot=True) == (0, 30)


def test_a_slow_pivot_stays_in_the_dead_band():
    # 0.5 rad/s: wheels -/+ 0.115 m/s, below the fit's 0.1695 m/s: both 0
    assert dac_pair(0.0, 0.5, FIT, TRACK, allow_pivot=True) == (0, 0)


def test_is_pivot():
    assert is_pivot(0.0, 0.3) and is_pivot(0.0, -2.0)
    assert not is_pivot(0.0, 0.0) and not is_pivot(0.1, 1.0) and not is_pivot(-0.1, 1.0)
