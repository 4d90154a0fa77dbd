"""RunJudge: end of a simulated run (complete / timeout / stuck) and its error statistics."""
import math

import pytest

from fake_robot.run_judge import RunJudge, format_summary

LINE = [[0.0, 0.0], [10.0, 0.0]]


def drive(j, t0, t1, x0, v, y_of_x=lambda x: 0.0, dt=0.1):
    """Feed samples of a robot moving along +x at speed v from x0 (t0..t1)."""
    n = int(round((t1 - t0) / dt))
    for i in range(n + 1):
        t = t0 + i * dt
        x = x0 + v * (t - t0)
        j.add_truth(t, x, y_of_x(x), v)
    return x0 + v * (t1 - t0)


def test_complete_run_with_a_constant_offset():
    j = RunJudge(stop_check_s=3.0)
    j.set_track(LINE)
    j.start(0.0)
    drive(j, 0.0, 1.0, 0.0, 0.0, lambda x: 0.05)            # stands 1 s
    drive(j, 1.1, 21.0, 0.05, 0.5, lambda x: 0.05)          # 0.5 m/s to x = 10.0
    j.set_complete(21.0)
    assert j.check(21.0) is None
    drive(j, 21.1, 24.0, 10.0, 0.0, lambda x: 0.05)         # stopped at the end
    assert j.check(23.9) is None                            # stop check not yet due
    assert j.check(24.0) == 'complete'
    s = j.summary()
    assert s['finished'] is True and s['stopped_after_end'] is True
    assert s['reason'] == 'complete'
    # 0.05 m left of the line everywhere: max = RMS = p95 = 0.05
    c = s['cross_track']
    assert c['max_abs_error_m'] == pytest.approx(0.05, abs=1e-6)
    assert c['rms_error_m'] == pytest.approx(0.05, abs=1e-6)
    assert c['p95_abs_error_m'] == pytest.approx(0.05, abs=1e-6)
    assert s['time_s'] == pytest.approx(21.0 - 1.1)         # from the first motion
    # the scored window: first moving sample (t 1.1) to track_complete (t 21.0), both
    # ends included; the count is of the fed stamps in it (1.1 + 19.9 rounds to just above
    # 21.0 in floating point, so the last one is not)
    assert (s['scored_from_s'], s['scored_to_s']) == (pytest.approx(1.1), 21.0)
    fed = [1.1 + i * 0.1 for i in range(200)]
    assert c['n_samples'] == sum(s['scored_from_s'] <= t <= 21.0 for t in fed) == 199
    assert s['track_length_m'] == 10.0
    assert s['distance_driven_m'] == pytest.approx(10.0, abs=0.01)   # 0 -> 10 m
    assert any('finished: yes' in line for line in format_summary(s))
    assert s['start_station_m'] == 0.0


def test_sinusoidal_error_statistics():
    # y = 0.1 sin(2 pi x / 2.5) over 10 m (4 whole periods): max 0.1, RMS 0.1/sqrt(2) = 0.0707
    j = RunJudge()
    j.set_track(LINE)
    j.start(0.0)
    drive(j, 0.0, 20.0, 0.0, 0.5, lambda x: 0.1 * math.sin(2 * math.pi * x / 2.5), dt=0.01)
    j.set_complete(20.0)
    c = j.summary()['cross_track']
    assert c['max_abs_error_m'] == pytest.approx(0.1, abs=1e-4)
    assert c['rms_error_m'] == pytest.approx(0.1 / math.sqrt(2), abs=1e-3)
    # |sin| exceeds 0.95 on 2 acos(0.95)/pi = 20.2 % of the time... p95 of |0.1 sin| is
    # 0.1 sin(pi/2 * 0.95) = 0.09969
    assert c['p95_abs_error_m'] == pytest.approx(0.09969, abs=5e-4)


def test_robot_that_keeps_moving_after_the_end_did_not_stop():
    j = RunJudge(stop_check_s=2.0)
    j.set_track(LINE)
    x = drive(j, 0.0, 20.0, 0.0, 0.5)
    j.set_complete(20.0)
    drive(j, 20.1, 22.0, x, 0.3)
    assert j.check(22.0) == 'complete'
    assert j.summary()['stopped_after_end'] is False
    assert any('did NOT stop' in line for line in format_summary(j.summary()))


def test_timeout():
    j = RunJudge(timeout_s=50.0, stuck_timeout_s=100.0)
    j.set_track(LINE)
    j.start(100.0)
    drive(j, 100.0, 149.0, 0.0, 0.1)
    assert j.check(149.0) is None
    assert j.check(150.0) == 'timeout'
    s = j.summary()
    assert s['finished'] is False and s['reason'] == 'timeout'
    assert s['progress_m'] == pytest.approx(4.9, abs=0.01)
    assert s['cross_track']['n_samples'] > 0


def test_stuck_when_no_progress_and_progress_restarts_the_timer():
    j = RunJudge(stuck_timeout_s=10.0, stuck_progress_m=0.1)
    j.set_track(LINE)
    j.start(0.0)
    x = drive(j, 0.0, 5.0, 0.0, 0.4)              # to x = 2.0
    drive(j, 5.1, 14.0, x, 0.0)                   # stands still (e.g. a fix loss)
    assert j.check(14.0) is None                  # 9 s without progress
    x = drive(j, 14.1, 16.0, x, 0.4)              # moves again
    assert j.check(16.0) is None
    drive(j, 16.1, 25.0, x, 0.0)
    assert j.check(25.0) is None                  # 9 s after the last progress
    drive(j, 25.1, 26.5, x, 0.0)
    assert j.check(26.5) == 'stuck'
    assert j.check(30.0) == 'stuck'               # stays ended
    assert j.summary()['finished'] is False


def test_never_moving_is_stuck():
    j = RunJudge(stuck_timeout_s=10.0)
    j.set_track(LINE)
    j.start(0.0)
    drive(j, 0.0, 10.0, 0.0, 0.0)
    assert j.check(10.0) == 'stuck'


def test_without_a_track_the_statistics_say_so():
    j = RunJudge()
    j.start(0.0)
    drive(j, 0.0, 2.0, 0.0, 0.5)
    s = j.summary()
    assert 'error' in s['cross_track']
    assert s['track_length_m'] is None


def test_settle_distance_drops_the_approach():
    # 0.5 m off for the first 2 m, then 0.01 m: after settling the max is 0.01.
    j = RunJudge(settle_distance_m=3.0)
    j.set_track(LINE)
    drive(j, 0.0, 20.0, 0.0, 0.5, lambda x: 0.5 if x < 2.0 else 0.01)
    j.set_complete(20.0)
    s = j.summary()
    assert s['cross_track']['max_abs_error_m'] == pytest.approx(0.5)
    assert s['cross_track_after_settle']['max_abs_error_m'] == pytest.approx(0.01)


def test_invalid_settings_are_refused_by_name():
    with pytest.raises(ValueError, match='stuck_timeout_s'):
        RunJudge(stuck_timeout_s=0)
    with pytest.raises(ValueError, match='settle_distance_m'):
        RunJudge(settle_distance_m=-1)


def test_progress_station_error_speed_and_eta():
    # 0.3 m/s along the 10 m line, 0.04 m to its left: after 10 s at 3.0 m, 30 %, ETA
    # (10 - 3) / 0.3 = 23.3 s; standing afterwards: no ETA
    j = RunJudge()
    assert j.progress() is None                             # no track yet
    j.set_track(LINE)
    assert j.progress() is None                             # no sample yet
    drive(j, 0.0, 10.0, 0.0, 0.3, lambda x: 0.04)
    station, fraction, error, speed, eta = j.progress()
    assert station == pytest.approx(3.0)
    assert fraction == pytest.approx(0.3)
    assert error == pytest.approx(0.04)
    assert speed == pytest.approx(0.3)
    assert eta == pytest.approx(7.0 / 0.3)
    drive(j, 10.1, 16.0, 3.0, 0.0, lambda x: 0.04)
    assert j.progress()[3] == pytest.approx(0.0) and j.progress()[4] is None


def test_progress_line_reads_as_a_status():
    from fake_robot.monitor import progress_line
    assert progress_line(20.0, (6.1, 0.36, 0.04, 0.3, 36.4)) == (
        '[sim    20 s]   6.10 m ( 36 %), error +0.040 m, 0.30 m/s, ETA 36 s')
    assert progress_line(20.0, (6.1, 0.36, -0.04, 0.0, None)).endswith('0.00 m/s, ETA -')
    assert progress_line(1.0, None) is None


def test_a_run_started_mid_track_finishes_and_says_where_it_began():
    # a robot placed 6 m along the 10 m line drives the last 4 m at 0.5 m/s (8 s) and
    # stops: finished (the track is complete), start_station_m 6, the errors cover the
    # stations 6..10 = 40 % of the track, and it was never stuck
    j = RunJudge(stop_check_s=3.0, stuck_timeout_s=5.0)
    j.set_track(LINE)
    j.start(0.0)
    drive(j, 0.0, 8.0, 6.0, 0.5)
    j.set_complete(8.0)
    drive(j, 8.1, 11.0, 10.0, 0.0)
    assert j.check(11.0) == 'complete'
    s = j.summary()
    assert s['finished'] is True and s['start_station_m'] == 6.0
    assert s['progress_m'] == 10.0
    assert s['cross_track']['covered_fraction'] == pytest.approx(0.4)
    assert any('started at 6.0 m' in line for line in format_summary(s))


def test_samples_off_either_end_are_not_scored_and_match_the_evaluation():
    # 0.5 m off the line before its start and past its end, 0.02 m along it: those ends do
    # not project onto the track and are dropped, as evaluation.cross_track_errors drops
    # them; the judge reuses the projections it made as the samples came
    import numpy as np
    from p2p_nav_core.runs.evaluation import cross_track_errors
    j = RunJudge()
    j.set_track(LINE)
    j.start(0.0)
    def y_of_x(x):
        return 0.02 if 0.0 <= x <= 10.0 else 0.5
    drive(j, 0.0, 12.0, -1.0, 0.5, y_of_x, dt=0.02)            # 601 samples
    j.check(12.0)                       # projects them as they came (two chunks)
    drive(j, 12.02, 24.0, 5.01, 0.5, y_of_x, dt=0.02)          # 600 more, projected later
    j.set_complete(24.0)
    e, a = j.errors()
    xs = [-1.0 + 0.5 * i * 0.02 for i in range(1201)]
    pts = np.array([[x, y_of_x(x)] for x in xs])
    e_ref, a_ref = cross_track_errors(LINE, pts)
    assert len(e) == len(e_ref) > 900
    assert np.allclose(e, e_ref) and np.allclose(a, a_ref)
    assert np.allclose(e, 0.02)
    assert j.summary()['cross_track']['max_abs_error_m'] == pytest.approx(0.02, abs=1e-9)


def test_a_new_track_is_scored_against_itself():
    j = RunJudge()
    j.set_track(LINE)
    j.start(0.0)
    drive(j, 0.0, 10.0, 0.0, 0.5, lambda x: 0.1)       # 0.1 m left of y = 0
    j.check(10.0)
    j.set_track([[0.0, 0.1], [10.0, 0.1]])            # the path as it came: y = 0.1
    j.set_complete(10.0)
    assert j.summary()['cross_track']['max_abs_error_m'] == pytest.approx(0.0, abs=1e-9)
