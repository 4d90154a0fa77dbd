"""The paper's simulation study (Sections II-IV), reproduced from the Simulink facts.

These tests pin down what the reproduction FOUND. Where it contradicts the paper the test
says so in its name and docstring, and README.md ("The paper's simulation study")
explains why; no controller was tuned to make a claim come true.
"""
import dataclasses
import math

import numpy as np
import pytest

from p2p_nav_core.control.fuzzy_pid import FuzzyPidController
from p2p_nav_core.estimation import kalman
from p2p_nav_core.sim.study import paper_scenarios, simulate


def _scenario(name, **changes):
    sc = {s.name: s for s in paper_scenarios()}[name]
    return dataclasses.replace(sc, **changes)


def test_scenarios_are_the_authors():
    smc, fuzzy, pid = paper_scenarios()
    assert smc.params == dict(k1=1.0, k2=1.0, k3=1.0, vr=1.0) and smc.duration_s == 80.0
    assert len(smc.points) == 101 and np.allclose(smc.points[-1], [30, 30])
    assert fuzzy.params['kp'] == 1.0 and fuzzy.params['ki'] == 1.0 and fuzzy.params['kd'] == 0.0
    assert len(fuzzy.points) == 51 and np.allclose(fuzzy.points[-1], [50, 50])
    assert pid.params == dict(kp=3.0, ki=0.9, kd=3.0, n=100.0, v=1.0)
    assert all(s.start == (0.0, 0.0, -math.pi / 4) and s.d_switch_m == 0.25
               for s in (smc, fuzzy, pid))


def test_every_controller_follows_the_line_from_a_good_start():
    # Sanity of the harness: starting on the line with the line's heading, nothing moves
    # the robot off it by more than 1 cm.
    for name in ('smc', 'pid'):
        res = simulate(_scenario(name, start=(0.0, 0.0, math.pi / 4), duration_s=10.0))
        assert np.max(np.abs(res.error_m)) < 0.01, name


def test_pid_baseline_converges_from_fig2_start():
    res = simulate(_scenario('pid', duration_s=25.0))
    s = res.summary
    assert s['converge_time_s'] < 15.0                    # found: 9.4 s
    assert s['max_abs_error_after_converge_m'] <= 0.05
    assert 0.4 < s['max_abs_error_m'] < 1.0               # the turn-in swings out 0.64 m


def test_contradiction_smc_as_printed_orbits_the_first_target():
    """Paper Fig. 2 shows SMC converging from (0, 0, -pi/4). With eq. 5 as printed and the
    Simulink facts the robot locks into a circle around the first target point: at
    theta_e = pi/2, x_e = 0 the law gives v = y_e*omega (the measured-turn-rate term), so a
    circle of radius y_e is self-sustaining; it is larger than d_switch = 0.25 m, so the
    target is never reached."""
    res = simulate(_scenario('smc', duration_s=20.0))
    target = np.array([0.3, 0.3])                         # the first point after the start
    r = np.hypot(res.x - target[0], res.y - target[1])
    late = res.t > 5.0
    assert not res.finished
    assert np.all(r[late] > 0.25)                         # never within d_switch
    assert np.ptp(r[late]) < 0.15                         # a steady circle around it
    assert res.summary['max_abs_error_m'] == pytest.approx(0.42, abs=0.03)
    assert res.summary['distance_m'] > 20.0               # driving, at ~1.4 m/s, in circles


def test_smc_converges_once_off_the_orbit():
    # Started facing east (pi/4 closer to the line's heading than Fig. 2's start) the orbit
    # is not entered: the limit cycle is a property of the start, not a coding error.
    res = simulate(_scenario('smc', start=(0.0, 0.0, 0.0), duration_s=40.0))
    assert res.finished
    assert res.summary['converge_time_s'] < 2.0
    assert res.summary['max_abs_error_after_converge_m'] <= 0.05


def test_contradiction_fuzzy_pid_derivative_gain_goes_negative_near_the_line():
    """Paper Fig. 4 shows Fuzzy PID converging and beating PID. Near the line (d_e and
    theta_e small) the authors' rules pick dKd = N, so Kd = D + dKd = 0 - 2.07: with a
    derivative gain below -1 the loop omega = Kp*e + Kd*de/dt, de/dt = -omega, has its
    filtered-derivative pole at +N*(-1 - Kd) > 0: unstable. The robot ends up spinning on
    the spot instead of driving."""
    c = FuzzyPidController()
    kp, ki, kd = c.gains(0.0, 0.0)
    assert kd < -1.0
    res = simulate(_scenario('fuzzy_pid', duration_s=30.0))
    assert not res.finished
    assert res.summary['distance_m'] < 15.0               # of a 70.7 m line in 30 s
    assert np.max(np.abs(res.omega)) > 50.0               # rad/s: spinning, not steering


def _kalman_ratio(model, scale, gps_every, seeds=8):
    est, raw = [], []
    for seed in range(seeds):
        r = kalman.kalman_scenario(model, seed=seed, noise_scale=scale, gps_every=gps_every)
        est.append(r.rms_est_x + r.rms_est_y)
        raw.append(r.rms_raw_x + r.rms_raw_y)
    return np.mean(est) / np.mean(raw)


def test_kalman_paper_scenario_equal_to_raw_with_q_identity():
    """Paper Figs. 5-6: the estimate beats the observations, but not at low noise. Found:
    with Q = I and every observation every step the filter trusts the measurements almost
    fully; the estimate equals the raw observation at and below the paper's noise, and
    gains only at ten times that noise."""
    for model in ('paper', 'cv'):
        assert _kalman_ratio(model, 0.01, 1) == pytest.approx(1.0, abs=0.002)
        assert _kalman_ratio(model, 1.0, 1) == pytest.approx(1.0, abs=0.005)
        assert _kalman_ratio(model, 10.0, 1) < 0.985


def test_kalman_helps_between_gps_fixes_with_the_consistent_model():
    # On the robot the GPS arrives every 2nd filter step (10 Hz GPS, 20 Hz filter). There the
    # cv model predicts between fixes and beats the last fix held; the printed model, whose
    # velocity accumulates the command every step, does not.
    assert _kalman_ratio('cv', 1.0, 2) < 0.6
    assert _kalman_ratio('paper', 1.0, 2) > 0.95
