"""The calibrated twin's arithmetic (p2p_nav_core.sim.twin), against hand-worked values."""
import math

import numpy as np
import pytest

from p2p_nav_core.sim.twin import (LOSS_SPREAD_FLOOR, LOSS_SPREAD_FLOORS, LOSS_WEIGHTS,
                                   PACE_SPREAD_FLOOR, UNFINISHED_LOSS,
                                   TwinError, TwinParameter, authors_axes_offset_m, band,
                                   error_wavelength_m,
                                   fix_step_m, latin_hypercube, run_loss, speed_offset_fit,
                                   start_from_fixes)


def test_latin_hypercube_has_one_point_per_stratum_of_each_axis():
    u = latin_hypercube(10, 3, seed=4)
    assert u.shape == (10, 3)
    for j in range(3):
        assert sorted((u[:, j] * 10).astype(int)) == list(range(10))
    assert np.array_equal(u, latin_hypercube(10, 3, seed=4))
    assert not np.array_equal(u, latin_hypercube(10, 3, seed=5))
    with pytest.raises(TwinError):
        latin_hypercube(0, 3, seed=1)


def test_twin_parameter_maps_the_unit_range_and_knows_its_bounds():
    p = TwinParameter('x', -1.0, 3.0, 'm', 'why')
    assert p.value(0.0) == -1.0 and p.value(0.25) == 0.0 and p.value(1.0) == 3.0
    assert p.at_bound(-0.95) and p.at_bound(2.95) and not p.at_bound(1.0)
    with pytest.raises(TwinError, match='x'):
        TwinParameter('x', 1.0, 1.0, 'm', 'why')


def test_start_from_fixes_standing_then_driving_at_30_deg():
    # five fixes standing at (1, 2) (+-1 cm), then driving at 30 deg in 0.1 m steps
    rng = np.random.default_rng(1)
    stand = np.array([1.0, 2.0]) + rng.uniform(-0.01, 0.01, (5, 2))
    h = math.radians(30.0)
    drive = np.array([[1.0 + 0.1 * k * math.cos(h), 2.0 + 0.1 * k * math.sin(h)]
                      for k in range(1, 20)])
    x, y, theta = start_from_fixes(np.vstack([stand, drive]))
    assert (x, y) == (pytest.approx(1.0, abs=0.01), pytest.approx(2.0, abs=0.01))
    assert theta == pytest.approx(h, abs=0.02)


def test_start_from_fixes_refuses_a_robot_that_never_moves():
    with pytest.raises(TwinError, match='never move'):
        start_from_fixes(np.zeros((50, 2)))
    with pytest.raises(TwinError):
        start_from_fixes(np.zeros((1, 2)))


def test_error_wavelength_of_a_sine_a_trend_and_too_few_cells():
    s = np.linspace(0.0, 16.0, 400, endpoint=False)
    assert error_wavelength_m(0.2 * np.sin(2 * math.pi * s / 4.0), s) == pytest.approx(4.0)
    # a trend over the whole run: k = 1, the span (16 m rounded to the 5 cm grid)
    assert error_wavelength_m(0.01 * s, s) == pytest.approx(16.0, abs=0.1)
    # gaps are interpolated: the same sine with two metres missing
    keep = ~np.isin(s.astype(int), (5, 9))
    assert error_wavelength_m(np.sin(2 * math.pi * s[keep] / 4.0), s[keep]) == \
        pytest.approx(4.0, rel=0.05)
    assert math.isnan(error_wavelength_m([0.1, 0.2], [0.0, 0.1]))
    assert math.isnan(error_wavelength_m([], []))


def test_band_quantiles_and_non_finite_values():
    b = band(list(range(1, 21)) + [float('nan'), None])
    assert b == {'median': 10.5, 'p05': pytest.approx(1.95), 'p95': pytest.approx(19.05),
                 'min': 1.0, 'max': 20.0}
    assert all(math.isnan(v) for v in band([float('nan')]).values())


def _runs(rms, mx, wl, finished=True, step=0.04):
    return [{'rms_error_m': r, 'max_abs_error_m': m, 'wavelength_m': w, 'fix_step_m': step,
             'finished': finished} for r, m, w in zip(rms, mx, wl)]


def test_fix_step_is_the_median_pace_over_ten_fixes():
    # 4 cm north per fix (0.4 m/s at 10 Hz) for 20 fixes, then standing still with 2 mm
    # of noise: of the 40 ten-fix windows, 0-9 move 0.4 m (0.04 per fix), 10-16 part of it
    # (0.036 .. 0.012), 17-39 less than 0.1 m (standing, left out): the median of the 17
    # kept is 0.04
    lat0, lon0 = 50.98, 3.78
    dlat = math.degrees(0.04 / 6371008.8)
    moving = [(lat0 + i * dlat, lon0) for i in range(20)]
    standing = [(moving[-1][0] + (0.002 / 0.04) * dlat * (i % 2), lon0) for i in range(30)]
    assert fix_step_m(moving + standing) == pytest.approx(0.04, rel=1e-6)
    # 3 cm of noise on every fix hardly moves the pace: 0.03 / 10 per fix at most
    rng = np.random.default_rng(1)
    noisy = [(la + math.degrees(0.03 / 6371008.8) * rng.standard_normal(), lo)
             for la, lo in moving]
    assert fix_step_m(noisy) == pytest.approx(0.04, abs=0.006)
    # east: a degree of longitude is cos(lat) shorter
    dlon = math.degrees(0.03 / (6371008.8 * math.cos(math.radians(lat0))))
    assert fix_step_m([(lat0, lon0 + i * dlon) for i in range(15)]) == pytest.approx(0.03,
                                                                                 rel=1e-6)
    assert math.isnan(fix_step_m(standing))
    assert math.isnan(fix_step_m(moving[:10]))          # no ten-fix window


def test_run_loss_of_a_twin_on_the_field_value_is_the_spread_term_only():
    field = {'rms_error_m': 0.1, 'max_abs_error_m': 0.3, 'wavelength_m': 5.0,
             'fix_step_m': 0.04}
    # one seed exactly on the field: each term w * log(floor) (the (x-m)^2 term is 0)
    want = (sum(LOSS_WEIGHTS.values()) - LOSS_WEIGHTS['fix_step_m']) * math.log(
        LOSS_SPREAD_FLOOR) + LOSS_WEIGHTS['fix_step_m'] * math.log(PACE_SPREAD_FLOOR)
    assert run_loss(_runs([0.1], [0.3], [5.0]), field) == pytest.approx(want)
    # twice too much RMS: + 1.0 * log(2)^2 / (2 floor^2)
    off = run_loss(_runs([0.2], [0.3], [5.0]), field)
    assert off - want == pytest.approx(math.log(2.0) ** 2 / (2 * LOSS_SPREAD_FLOOR ** 2))
    # a factor 2 too little costs the same as a factor 2 too much
    assert run_loss(_runs([0.05], [0.3], [5.0]), field) == pytest.approx(off)
    # a pace 10 % too fast: 0.25 * log(1.1)^2 / (2 * 0.03^2) = 1.262 (its floor is 3 %, the
    # error statistics' 15 %, where the same 10 % would cost 0.050)
    assert LOSS_SPREAD_FLOORS['fix_step_m'] == 0.03
    fast = run_loss(_runs([0.1], [0.3], [5.0], step=0.044), field)
    assert fast - want == pytest.approx(1.262, abs=1e-3)


def test_run_loss_prefers_a_band_that_covers_the_field_and_punishes_unfinished_runs():
    field = {'rms_error_m': 0.1, 'max_abs_error_m': 0.3, 'wavelength_m': 5.0,
             'fix_step_m': 0.04}
    narrow = _runs([0.2, 0.2, 0.2], [0.3] * 3, [5.0] * 3)        # sure, and wrong
    wide = _runs([0.1, 0.2, 0.4], [0.3] * 3, [5.0] * 3)          # the field in its band
    assert run_loss(wide, field) < run_loss(narrow, field)
    assert run_loss(_runs([0.1], [0.3], [5.0], finished=False), field) == UNFINISHED_LOSS
    # ... which costs more than a finished twin 10x off on every statistic
    assert UNFINISHED_LOSS > run_loss(_runs([1.0], [3.0], [50.0]), field)
    assert run_loss([], field) == UNFINISHED_LOSS


def test_run_loss_leaves_out_what_the_field_run_does_not_tell():
    field = {'rms_error_m': 0.1, 'max_abs_error_m': 0.3, 'wavelength_m': 5.0,
             'fix_step_m': 0.04}
    runs = _runs([0.1, 0.2], [0.3, 0.4], [5.0, 6.0])
    without = run_loss(runs, dict(field, fix_step_m=float('nan')))
    # the pace term alone, one seed exactly on it: 0.25 * log(spread) with no miss term
    logs = np.log([0.04, 0.04])
    pace = LOSS_WEIGHTS['fix_step_m'] * 0.5 * math.log(logs.var(ddof=1)
                                                       + PACE_SPREAD_FLOOR ** 2)
    assert run_loss(runs, field) - without == pytest.approx(pace)
    assert without < UNFINISHED_LOSS


def test_speed_against_the_offset_is_a_straight_line():
    # 0.4 m/s + 0.6 x a 0.1 m swing of 5 m wavelength, at 10 Hz: the stations advance by
    # v / 10 per fix; the fit finds a 0.4, b 0.6 (up to the centred difference's
    # smoothing of a 1 s window, 0.4 % of b here) and a correlation of 1
    e, s = [], [0.0]
    for _ in range(600):
        e.append(0.1 * math.sin(2 * math.pi * s[-1] / 5.0))
        s.append(s[-1] + (0.4 + 0.6 * e[-1]) / 10.0)
    a, b, r = speed_offset_fit(e, s[:-1])
    assert a == pytest.approx(0.4, abs=0.005) and b == pytest.approx(0.6, rel=0.02)
    assert r == pytest.approx(1.0, abs=1e-3)
    # the speed does not follow the offset: no slope
    flat = speed_offset_fit(e, [0.04 * i for i in range(600)])
    assert flat[0] == pytest.approx(0.4) and abs(flat[1]) < 1e-9 and flat[2] == 0.0
    assert all(math.isnan(x) for x in speed_offset_fit(e[:15], s[:15]))


def test_authors_axes_offset_against_a_hand_worked_root():
    # k2 0.6, k3 0, v_r 0.4, d 0.5 m: atan(0.2) = 0.197396, 1 + 0.2^2 = 1.04, so the turn
    # rate 0.16 sin(t) / 1.04 + 0.6 (t + 0.197396) is zero at t = -0.157244 (Newton from
    # the linear -0.118438 / 0.753846 = -0.157112, one step), and e = 1.0 tan(0.157244)
    assert authors_axes_offset_m(0.6, 0.0, 0.4, 0.5, 1.0) == pytest.approx(0.15855, abs=2e-5)
    # the offset scales with the look-ahead distance (the same heading error)
    assert authors_axes_offset_m(0.6, 0.0, 0.4, 0.5, 2.0) == pytest.approx(
        2.0 * authors_axes_offset_m(0.6, 0.0, 0.4, 0.5, 1.0), rel=1e-9)


def test_authors_axes_offset_small_angle_limit_and_gains():
    # slow: t = -k2 v_r d / (k2 + k3 + v_r^2) = -0.5 * 0.005 / 0.6001, e = L tan(-t)
    assert authors_axes_offset_m(0.5, 0.1, 0.01, 0.5, 1.0) == pytest.approx(
        math.tan(0.0025 / 0.6001), rel=1e-4)
    # without k2 there is no standing term, so no offset; k3 pulls it down
    assert authors_axes_offset_m(0.0, 0.1, 0.4, 0.5, 1.0) == pytest.approx(0.0, abs=1e-12)
    assert authors_axes_offset_m(0.6, 0.2, 0.3, 0.49, 1.0) < \
        authors_axes_offset_m(0.6, 0.0, 0.3, 0.49, 1.0)
    # the root in saturation: k2 0.1, v_r 5, d 1 (atan(5) = 1.373 rad), so 25 sin(t) / 26 +
    # 0.1 = 0, t = -asin(0.104), t + 1.373 = 1.27 > 1, and e = tan(asin(0.104))
    assert authors_axes_offset_m(0.1, 0.0, 5.0, 1.0, 1.0) == pytest.approx(
        0.104 / math.sqrt(1.0 - 0.104 ** 2), rel=1e-9)


def test_authors_axes_offset_on_a_curve():
    # no standing term (d 0): on a right curve of 20 m (kappa -0.05 1/m) at v_r 0.3 eq. 5
    # must turn at -0.015 rad/s: 0.09 sin(t) + 0.2 t = -0.015 at t = -0.051731 (fixed
    # point from -0.015 / 0.29), and the look-ahead chord lies -0.025 rad off the tangent:
    # e = tan(-0.025 + 0.051731) = 0.026738 m, outside the curve
    assert authors_axes_offset_m(0.2, 0.0, 0.3, 0.0, 1.0, -0.05) == pytest.approx(
        0.026738, abs=3e-6)
    # a left curve mirrors it
    assert authors_axes_offset_m(0.2, 0.0, 0.3, 0.0, 1.0, 0.05) == pytest.approx(
        -0.026738, abs=3e-6)
    # a turn the gains cannot command within 90 deg of heading error
    with pytest.raises(TwinError, match='turn rate'):
        authors_axes_offset_m(0.2, 0.0, 0.3, 0.5, 1.0, -5.0)


@pytest.mark.parametrize('args', [(0.6, 0.0, 0.0, 0.5, 1.0), (-0.1, 0.0, 0.4, 0.5, 1.0),
                                  (0.6, 0.0, 0.4, 0.5, 0.0), (0.6, math.nan, 0.4, 0.5, 1.0),
                                  (0.6, 0.0, 0.4, '0.5', 1.0), (True, 0.0, 0.4, 0.5, 1.0)])
def test_authors_axes_offset_refuses_bad_arguments(args):
    with pytest.raises(TwinError, match='authors_axes_offset_m'):
        authors_axes_offset_m(*args)
