"""FixTypePolicy: the action per fix type and the flicker debounce, by hand."""
import math

import pytest

from p2p_nav_core.control.speed import approach_speed, limit_speed
from p2p_nav_core.estimation.fix_policy import NAVSAT_FIX_TYPES, FixTypePolicy


def test_actions_per_type():
    p = FixTypePolicy(on_float='slow', on_dgps='stop', on_single='continue',
                      float_speed_mps=0.25, hold_s=0.0)
    d = p.update(0.0, 'rtk_fixed')
    assert (d.action, d.speed_limit_mps, d.reason) == ('continue', math.inf, '')
    d = p.update(0.1, 'rtk_float')
    assert (d.action, d.speed_limit_mps) == ('slow', 0.25)
    assert 'rtk_float' in d.reason and '0.25 m/s' in d.reason
    assert p.update(0.2, 'dgps').action == 'stop'
    assert p.update(0.3, 'dgps').speed_limit_mps == 0.0
    assert p.update(0.4, 'single').action == 'continue'       # hold 0: at once
    for t in ('none', 'dead_reckoning', 'other', 'nonsense'):
        assert p.update(0.5, t).action == 'stop'


def test_defaults_stop_on_single_and_dgps():
    p = FixTypePolicy()
    assert p.action_for('rtk_float') == 'slow'
    assert p.action_for('dgps') == 'stop' and p.action_for('single') == 'stop'
    assert p.float_speed_mps == 0.2 and p.hold_s == 2.0


def test_debounce_leaving_fixed_at_once_coming_back_after_hold():
    p = FixTypePolicy(on_float='slow', hold_s=2.0)
    assert p.update(0.0, 'rtk_fixed').action == 'continue'
    assert p.update(0.05, 'rtk_float').action == 'slow'        # at once
    # fixed again: still slow until 2 s of fixed without a break
    assert p.update(0.35, 'rtk_fixed').action == 'slow'
    d = p.update(2.3, 'rtk_fixed')
    assert d.action == 'slow' and 'now rtk_fixed' in d.reason
    assert p.update(2.35, 'rtk_fixed').action == 'continue'    # 0.35 + 2.0
    # a float inside the hold restarts it
    p.update(3.0, 'rtk_float')
    p.update(3.3, 'rtk_fixed')
    p.update(4.5, 'rtk_float')
    assert p.update(4.8, 'rtk_fixed').action == 'slow'
    assert p.update(6.79, 'rtk_fixed').action == 'slow'
    assert p.update(6.8, 'rtk_fixed').action == 'continue'


def test_flicker_changes_the_action_at_most_once_per_hold():
    # a 0.3 s float every 1.2 s for 12 s (the last at 10.8 s): one change to slow, one
    # back after the hold
    p = FixTypePolicy(on_float='slow', hold_s=2.0)
    changes, last = [], None
    for i in range(400):
        t = 0.05 * i
        ft = 'rtk_float' if t < 12.0 and (t % 1.2) < 0.3 else 'rtk_fixed'
        a = p.update(t, ft).action
        if a != last:
            changes.append((round(t, 2), a))
            last = a
    assert changes == [(0.0, 'slow'), (round(10.8 + 0.3 + 2.0, 2), 'continue')]


def test_stricter_within_a_hold_acts_at_once():
    p = FixTypePolicy(on_float='slow', on_single='stop', hold_s=2.0)
    p.update(0.0, 'rtk_float')
    p.update(0.5, 'rtk_fixed')                                 # holding, still slow
    assert p.update(0.6, 'single').action == 'stop'
    assert p.update(0.7, 'rtk_float').action == 'stop'         # laxer: waits
    assert p.update(2.69, 'rtk_float').action == 'stop'
    assert p.update(2.7, 'rtk_float').action == 'slow'
    p.reset()
    assert p.update(2.8, 'rtk_fixed').action == 'continue'


def test_bad_parameters():
    with pytest.raises(ValueError, match='on_float'):
        FixTypePolicy(on_float='crawl')
    with pytest.raises(ValueError, match='float_speed_mps'):
        FixTypePolicy(float_speed_mps=0.0)
    with pytest.raises(ValueError, match='hold_s'):
        FixTypePolicy(hold_s=-1.0)


def test_navsat_fix_types_map_to_policy_types():
    assert NAVSAT_FIX_TYPES['RTK float'] == 'rtk_float'
    assert NAVSAT_FIX_TYPES['SBAS'] == 'dgps'
    assert NAVSAT_FIX_TYPES['GBAS'] == 'rtk_float'         # RTK, fixed or float unknown
    assert set(NAVSAT_FIX_TYPES.values()) <= {'none', 'single', 'dgps', 'rtk_fixed',
                                              'rtk_float'}


def test_limit_speed_keeps_curvature():
    assert limit_speed(0.3, 0.6, 0.2) == pytest.approx((0.2, 0.4))
    assert limit_speed(0.1, 0.6, 0.2) == (0.1, 0.6)
    assert limit_speed(-0.4, 0.2, 0.2) == pytest.approx((-0.2, 0.1))
    assert limit_speed(0.3, 0.6, math.inf) == (0.3, 0.6)
    assert limit_speed(0.3, 0.6, 0.0) == (0.0, 0.0)
    with pytest.raises(ValueError):
        limit_speed(0.3, 0.0, -1.0)


def test_approach_speed():
    # sqrt(0.2^2 + 2 * 0.1 * 0.25) = 0.3: slowing from v_r 0.3 starts 0.25 m before the end
    assert approach_speed(0.25, 0.1, 0.2) == pytest.approx(0.3)
    assert approach_speed(0.0, 0.1, 0.2) == pytest.approx(0.2)
    assert approach_speed(-0.1, 0.1, 0.2) == pytest.approx(0.2)
    assert approach_speed(math.nan) == math.inf
    assert approach_speed(10.0) > 1.0
    with pytest.raises(ValueError):
        approach_speed(1.0, 0.0, 0.2)


def test_relaxing_in_steps():
    # after stop (single), a float at 0.6 s and RTK fixed from 1.0 s: slow at 2.6 s,
    # continue at 3.0 s (hold 2 s)
    p = FixTypePolicy(on_float='slow', on_single='stop', hold_s=2.0)
    assert p.update(0.0, 'single').action == 'stop'
    assert p.update(0.6, 'rtk_float').action == 'stop'
    assert p.update(1.0, 'rtk_fixed').action == 'stop'
    assert p.update(2.55, 'rtk_fixed').action == 'stop'
    assert p.update(2.6, 'rtk_fixed').action == 'slow'
    assert p.update(2.95, 'rtk_fixed').action == 'slow'
    assert p.update(3.0, 'rtk_fixed').action == 'continue'


def test_time_going_back_forgets_the_hold():
    p = FixTypePolicy(on_float='slow', hold_s=2.0)
    p.update(10.0, 'rtk_float')
    p.update(10.5, 'rtk_fixed')
    # the clock went back (a restarted sim): the old hold does not count; the first fix
    # type acts at once
    assert p.update(1.0, 'rtk_fixed').action == 'continue'


def test_stricter_of_two_types():
    p = FixTypePolicy(on_float='slow', on_single='stop')
    assert p.stricter('rtk_fixed', 'rtk_float') == 'rtk_float'
    assert p.stricter('rtk_float', 'rtk_fixed') == 'rtk_float'
    assert p.stricter('single', 'rtk_float') == 'single'
    assert p.stricter('rtk_fixed', 'rtk_fixed') == 'rtk_fixed'
