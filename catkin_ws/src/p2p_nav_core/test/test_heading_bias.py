"""The online IMU heading bias (p2p_nav_core.estimation.heading_bias), on synthetic drives."""
import math

import numpy as np
import pytest

from p2p_nav_core.estimation.heading_bias import CourseCheck, HeadingBiasEstimator


def drive(est, heading_fn, t_end_s, speed_mps=0.3, bias_rad=0.0, dt_s=0.05, fix_every=2,
          start=(0.0, 0.0)):
    """Integrate a unicycle at ``speed_mps`` with true heading ``heading_fn(t)``; the IMU
    reads heading + bias at 20 Hz, a fix comes every ``fix_every`` cycles (10 Hz)."""
    x, y = start
    for k in range(int(round(t_end_s / dt_s)) + 1):
        t = k * dt_s
        est.add_heading(t, heading_fn(t) + bias_rad)
        if k % fix_every == 0:
            est.add_fix(t, x, y)
        # midpoint rule: the position follows the true heading
        h = heading_fn(t + 0.5 * dt_s)
        x += speed_mps * dt_s * math.cos(h)
        y += speed_mps * dt_s * math.sin(h)
    return est


def test_a_straight_line_gives_the_bias():
    est = drive(HeadingBiasEstimator(), lambda t: 0.7, 40.0, bias_rad=math.radians(2.0))
    # a chord is 1 m = 3.33 s at 0.3 m/s: updates from t ~3.4 s on, one per fix
    assert est.updates > 300
    assert est.bias_rad == pytest.approx(math.radians(2.0), abs=1e-6)
    assert est.corrected(0.7 + math.radians(2.0)) == pytest.approx(0.7, abs=1e-6)


def test_a_gentle_arc_gives_the_bias_too():
    # 0.04 rad/s (a 7.5 m radius): the chord's direction is the mean heading over it
    est = drive(HeadingBiasEstimator(), lambda t: -1.0 + 0.04 * t, 40.0,
                bias_rad=math.radians(-3.0))
    assert est.updates > 300
    assert est.bias_rad == pytest.approx(math.radians(-3.0), abs=2e-4)


def test_a_wiggling_heading_averages_out():
    # PID's chatter: +-3 deg at 1 Hz around the line; the midpoint yaw alone would be off
    est = drive(HeadingBiasEstimator(),
                lambda t: 0.2 + math.radians(3.0) * math.sin(2 * math.pi * t), 60.0,
                bias_rad=math.radians(1.0))
    assert est.bias_rad == pytest.approx(math.radians(1.0), abs=math.radians(0.05))


def test_turning_standing_and_reversing_give_nothing():
    pivot = drive(HeadingBiasEstimator(), lambda t: 0.3 * t, 20.0, speed_mps=0.0)
    assert pivot.updates == 0                          # no chord of 1 m
    curve = drive(HeadingBiasEstimator(), lambda t: 0.2 * t, 30.0)
    assert curve.updates == 0                          # net 0.2 rad/s > 0.05
    slow = drive(HeadingBiasEstimator(), lambda t: 0.0, 30.0, speed_mps=0.1)
    assert slow.updates == 0                           # 0.1 m/s < 0.15
    # driving backwards: the course is opposite the heading, pi off: never taken
    back = drive(HeadingBiasEstimator(), lambda t: 0.0, 30.0, speed_mps=-0.3)
    assert back.updates == 0 and back.rejected > 0 and back.bias_rad == 0.0


def test_a_large_bias_is_learned_and_capped():
    est = drive(HeadingBiasEstimator(max_bias_rad=0.35), lambda t: 0.0, 30.0, bias_rad=0.3)
    assert est.bias_rad == pytest.approx(0.3, abs=1e-6)
    capped = drive(HeadingBiasEstimator(max_bias_rad=0.1), lambda t: 0.0, 30.0, bias_rad=0.3)
    assert capped.bias_rad == pytest.approx(0.1)


def test_outliers_are_gated_after_the_first_chords():
    est = drive(HeadingBiasEstimator(), lambda t: 0.0, 20.0, bias_rad=0.02)
    n = est.updates
    assert n >= 20
    # a fix 0.5 m to the side: the chords ending there turn by ~30 deg: rejected
    est.add_heading(20.2, 0.02)
    assert est.add_fix(20.2, 6.1, 0.5) is None and est.rejected >= 1
    assert est.bias_rad == pytest.approx(0.02, abs=1e-6)


def test_time_going_back_starts_again_and_history_reset_keeps_the_estimate():
    est = drive(HeadingBiasEstimator(), lambda t: 0.0, 20.0, bias_rad=0.02)
    est.add_fix(1.0, 0.0, 0.0)          # ROS time went back: the fixes start again
    assert est.add_fix(1.1, 0.03, 0.0) is None
    est.reset_history()
    assert est.bias_rad == pytest.approx(0.02, abs=1e-6)


@pytest.mark.parametrize('kw', [{'time_constant_s': 0.0}, {'min_baseline_m': -1.0},
                                {'gate_rad': float('nan')}, {'max_bias_rad': 0.0}])
def test_validation(kw):
    with pytest.raises(ValueError, match=next(iter(kw))):
        HeadingBiasEstimator(**kw)


def test_non_finite_input_is_ignored():
    est = HeadingBiasEstimator()
    est.add_heading(0.0, float('nan'))
    assert est.add_fix(0.0, float('inf'), 0.0) is None
    assert np.isfinite(est.bias_rad)


def test_an_uncertain_fix_closes_no_chord_and_breaks_the_chain():
    est = drive(HeadingBiasEstimator(), lambda t: 0.0, 20.0, bias_rad=0.02)
    n = est.updates
    est.add_heading(20.1, 0.02)
    # an RTK float fix (0.5 m sigma): not taken, and the chords start again after it
    assert est.add_fix(20.1, 6.03, 0.0, sigma_m=0.5) is None and est.updates == n
    est.add_heading(20.2, 0.02)
    assert est.add_fix(20.2, 6.06, 0.0, sigma_m=0.01) is None      # no fix 1 m before
    assert est.updates == n


def test_the_first_chord_after_a_stop_weighs_as_any_other():
    # 30 s straight with a bias of 1 deg, a 60 s stop, then one chord measuring 3 deg
    # (a GPS wander): the estimate moves by the chord's share, fix period / time constant
    # (0.1 / 20), not by the 60 s since the last chord
    est = drive(HeadingBiasEstimator(), lambda t: 0.0, 30.0, bias_rad=math.radians(1.0))
    before = est.bias_rad
    est.reset_history()
    est2 = drive(est, lambda t: 0.0 if t < 4.0 else 0.0, 4.0, bias_rad=math.radians(3.0),
                 start=(100.0, 0.0))
    assert est2 is est
    assert abs(est.bias_rad - before) < 0.05 * math.radians(2.0)


def test_chords_weigh_the_heading_by_distance():
    # accelerating from standstill with the heading still settling: 0.1 rad off for the
    # first 2 s at 0.02 m/s, then on the line at 0.3 m/s; the distance-weighted mean is the
    # course (the time-weighted mean would read ~0.05 rad); bias 0
    est = HeadingBiasEstimator()
    x, dt, first = 0.0, 0.05, None
    for k in range(int(8.0 / dt) + 1):
        t = k * dt
        slow = t < 2.0
        est.add_heading(t, 0.1 if slow else 0.0)
        if k % 2 == 0:
            m = est.add_fix(t, x, 0.0)
            first = m if first is None else first
        x += (0.02 if slow else 0.3) * dt
    # the first chord: 0.04 m at 0.1 rad and 0.96 m at 0: 0.004 rad by distance, against
    # 0.1 * 2.0 / 4.1 = 0.049 rad by time
    assert first is not None and abs(first) < 0.01


def test_the_mean_heading_over_a_window_is_the_trapezoid_integral_of_the_samples():
    """The running integral gives what a trapezoid sum over the samples inside the window
    (and the interpolated ends) gives, also across the unwrap at +-pi."""
    rng = np.random.default_rng(7)
    est = HeadingBiasEstimator()
    t = np.cumsum(rng.uniform(0.01, 0.05, 200))
    yaw = np.cumsum(rng.normal(0.0, 0.3, 200)) + 3.0       # crosses pi many times
    for tk, yk in zip(t, yaw):
        est.add_heading(float(tk), math.atan2(math.sin(yk), math.cos(yk)))
    kept_t = [h[0] for h in est._headings]
    kept_y = np.unwrap([h[1] for h in est._headings])
    for _ in range(50):
        t0, t1 = sorted(rng.uniform(kept_t[0], kept_t[-1], 2))
        grid = [t0] + [tk for tk in kept_t if t0 < tk < t1] + [t1]
        y = np.interp(grid, kept_t, kept_y)
        expected = float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(grid)) / (t1 - t0))
        a, b = est._heading_at(t0), est._heading_at(t1)
        got = (b[1] - a[1]) / (t1 - t0)
        assert got - est._headings[0][1] == pytest.approx(expected - kept_y[0], abs=1e-9)
    assert est._heading_at(kept_t[0] - 1.0) is None     # outside the history


def test_a_fix_keeps_the_heading_at_its_time_while_the_history_is_the_same():
    """What a fix kept from its arrival is what the history gives at its time later, with
    more headings after it; once the history started again (time went back), it is not
    used: the new history's integrals do not continue the old ones."""
    est = HeadingBiasEstimator()
    for k in range(200):                # 4 s of a turn at 0.2 rad/s, at 50 Hz
        t = 0.02 * k
        est.add_heading(t, 0.2 * t)
        if k % 5 == 2 and k > 2:        # a fix at 10 Hz, stamped 40 ms back
            est.add_fix(t - 0.04, 0.3 * t, 0.0, 0.01)
    assert len(est._fixes) > 10
    for f in est._fixes:
        assert f[3] is not None
        assert est._at_fix(f) == pytest.approx(est._heading_at(f[0]), abs=1e-12)
    est.add_heading(1.0, 0.0)           # time went back: a new history from t = 1 s
    f = est._fixes[-1]                  # at about 3.9 s: outside the new history
    assert est._at_fix(f) is None


def test_a_heading_a_quarter_turn_off_is_a_disagreement_that_lasts():
    # a compass yaw taken for ENU: the IMU reads the heading + pi/2. Every chord is 90 deg
    # off, beyond the cap (0.35) and the gate (0.3): nothing is learned, and the run of
    # disagreeing chords grows from the first chord (1 m = 3.33 s at 0.3 m/s) on
    est = drive(HeadingBiasEstimator(), lambda t: 0.7, 10.0, bias_rad=math.pi / 2)
    d = est.disagreement
    assert est.updates == 0 and est.bias_rad == 0.0
    assert d.measured_rad == pytest.approx(math.pi / 2, abs=1e-6)
    assert d.first_s == pytest.approx(3.4, abs=0.051) and d.last_s == pytest.approx(10.0)
    assert d.duration_s == pytest.approx(6.6, abs=0.051) and d.samples == 67
    # kept over a history reset (a gate rejection; it is about the IMU), cleared on demand
    est.reset_history()
    assert est.disagreement == d
    est.clear_disagreement()
    assert est.disagreement is None
    # a chord within the cap and the gate ends a run: 0.6 rad off is learnable
    near = drive(HeadingBiasEstimator(), lambda t: 0.7, 10.0, bias_rad=0.6)
    assert near.disagreement is None
    # and a reversing robot reads pi: a disagreement too (odometry_source knows it reversed)
    back = drive(HeadingBiasEstimator(), lambda t: 0.0, 10.0, speed_mps=-0.3)
    assert abs(back.disagreement.measured_rad) == pytest.approx(math.pi, abs=1e-6)


def test_a_run_of_disagreeing_chords_is_chords_in_a_row():
    # a quarter turn off: the run from 3.4 s to 5 s; then 2 s without a chord (more than
    # DISAGREEMENT_MAX_GAP_S), and the next chord starts a new run
    est = drive(HeadingBiasEstimator(), lambda t: 0.0, 5.0, bias_rad=math.pi / 2)
    assert est.disagreement.first_s == pytest.approx(3.4, abs=0.051)
    x = 0.3 * 5.0
    for k in range(0, 21):
        t = 7.0 + 0.05 * k
        est.add_heading(t, math.pi / 2)
        if k % 2 == 0:
            est.add_fix(t, x + 0.3 * (t - 5.0), 0.0)
    d = est.disagreement
    assert d.first_s == pytest.approx(7.0) and d.last_s == pytest.approx(8.0)
    assert d.samples == 11


def test_the_course_check_counts_gps_velocities_in_a_row():
    c = CourseCheck(0.65)
    # driving east at 0.3 m/s, the IMU a quarter turn off: a run from the first sample
    for k in range(31):
        c.add(10.0 + 0.1 * k, 0.3, 0.0, math.pi / 2, 0.0)
    d = c.disagreement
    assert d.first_s == pytest.approx(10.0) and d.duration_s == pytest.approx(3.0)
    assert d.samples == 31 and d.measured_rad == pytest.approx(math.pi / 2)
    # too slow, or turning faster than 0.1 rad/s: not counted, the run goes on
    c.add(13.1, 0.1, 0.0, 0.0, 0.0)
    c.add(13.2, 0.3, 0.0, 0.0, 0.5)
    c.add(13.3, 0.3, 0.0, math.nan, 0.0)
    assert c.disagreement == d
    # more than 1.5 s later: a new run; a sample within the limit (less the bias) ends it
    c.add(15.0, 0.3, 0.0, math.pi / 2, 0.0)
    assert c.disagreement.first_s == 15.0 and c.disagreement.samples == 1
    c.add(15.1, 0.3, 0.0, 0.5, 0.0, bias_rad=0.2)
    assert c.disagreement is None
    # 0.6 rad off with a bias estimate of 0.35: 0.25 from it, no disagreement
    c.add(15.2, 0.0, 0.3, math.pi / 2 + 0.6, 0.0, bias_rad=0.35)
    assert c.disagreement is None
    c.add(15.3, 0.0, -0.3, math.pi / 2, 0.0)            # driving south, the IMU says north
    assert c.disagreement.measured_rad == pytest.approx(math.pi)
    c.clear()
    assert c.disagreement is None
