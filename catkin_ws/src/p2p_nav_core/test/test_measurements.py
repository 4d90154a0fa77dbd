"""The measurement checks and the fix gate of odometry_source (p2p_nav_core.estimation)."""
import math
import re

import numpy as np
import pytest

from p2p_nav_core.estimation.fix_gate import FixGate
from p2p_nav_core.estimation.measurements import (DEFAULT_FIX_VARIANCE_M2, angle_variances,
                                                  body_velocity, fix_covariance, fix_problem,
                                                  odom_covariances)
from p2p_nav_core.geo.angles import yaw_to_quaternion


def test_fix_problem():
    assert fix_problem(0, 51.0, 3.7, 0.1, 0.5) is None
    assert fix_problem(2, 51.0, 3.7, 0.5, 0.5) is None            # GBAS (RTK) fix, at the limit
    assert 'no GPS fix' in fix_problem(-1, 51.0, 3.7, 0.1, 0.5)
    assert 'finite' in fix_problem(0, math.nan, math.nan, 0.1, 0.5)
    assert 'older' in fix_problem(0, 51.0, 3.7, 0.6, 0.5)
    assert 'range' in fix_problem(0, 91.0, 3.7, 0.1, 0.5)


def test_fix_covariance():
    cov = [0.0004, 0.0001, 0, 0.0001, 0.0009, 0, 0, 0, 0.01]
    c, d = fix_covariance(cov, 2)                # APPROXIMATED... any known type
    np.testing.assert_allclose(c, [[0.0004, 0.0001], [0.0001, 0.0009]])
    assert not d
    c, d = fix_covariance(cov, 0)                # unknown type -> default
    np.testing.assert_allclose(c, np.eye(2) * DEFAULT_FIX_VARIANCE_M2)
    assert d
    c, d = fix_covariance([math.nan] * 9, 1)
    assert d
    c, d = fix_covariance([0] * 9, 1)            # zero -> floored, still invertible
    assert np.linalg.det(c) > 0


def test_angle_variances():
    # 1 deg -> 0.01745^2 = 3.045e-4; 0.1 rad/s -> 0.01
    a, w = angle_variances(0.01745, 0.1)
    assert a == pytest.approx(0.01745 ** 2)
    assert w == pytest.approx(0.01)
    a, w = angle_variances(0.0, math.nan)        # missing -> imu_driver defaults
    assert a == pytest.approx(0.01745 ** 2)
    assert w == pytest.approx(0.0698 ** 2)


def test_yaw_quaternion_and_body_velocity():
    x, y, z, w = yaw_to_quaternion(math.pi / 2)     # 90 deg about z: z = w = sqrt(1/2)
    assert (x, y) == (0.0, 0.0)
    assert z == pytest.approx(math.sqrt(0.5)) and w == pytest.approx(math.sqrt(0.5))
    # facing north (pi/2), moving north at 1 m/s = forward 1, left 0
    f, l = body_velocity(0.0, 1.0, math.pi / 2)
    assert f == pytest.approx(1.0) and l == pytest.approx(0.0, abs=1e-12)
    # facing east, moving north = to the left
    f, l = body_velocity(0.0, 1.0, 0.0)
    assert f == pytest.approx(0.0) and l == pytest.approx(1.0)


def test_odom_covariances():
    p = np.diag([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    p[0, 2] = p[2, 0] = 0.5
    pose, twist = odom_covariances(p, math.pi / 2)
    pose = np.reshape(pose, (6, 6))
    twist = np.reshape(twist, (6, 6))
    assert pose[0, 0] == 1.0 and pose[1, 1] == 3.0 and pose[0, 1] == 0.5 and pose[5, 5] == 5.0
    assert pose[2, 2] > 1e3                       # z not estimated
    # heading north: forward = north (var vY = 4), left = -east (var vX = 2)
    assert twist[0, 0] == pytest.approx(4.0) and twist[1, 1] == pytest.approx(2.0)
    assert twist[5, 5] == 6.0


def test_process_noise_validation():
    from p2p_nav_core.estimation.measurements import DEFAULT_PROCESS_NOISE, process_noise
    assert process_noise(list(DEFAULT_PROCESS_NOISE)) == DEFAULT_PROCESS_NOISE
    assert process_noise(1.0) == (1.0,) * 6                   # the paper's Q = I
    for bad, where in (([1.0] * 5, 'expected 6'), ([1, 1, 0, 1, 1, 1], 'process_noise[2]'),
                       ([1, 1, 1, -1, 1, 1], 'process_noise[3]'), ('x', 'expected 6'),
                       ([1, 1, 1, 1, 1, math.inf], 'process_noise[5]'),
                       ([True] * 6, 'process_noise[0]')):
        with pytest.raises(ValueError, match=re.escape(where)):
            process_noise(bad)


def test_fix_gate_rejects_then_reinitialises():
    g = FixGate(chi2=18.42, max_rejected_s=1.0, consistent_fixes=3)
    assert not g.trusted
    g.initialized_from_fix()                                  # fix 1 (initialisation)
    assert g.judge(1.0, 0.1) == 'accept'                      # fix 2
    assert not g.trusted
    assert g.judge(18.42, 0.2) == 'accept'                    # fix 3: at the limit
    assert g.trusted
    # a 1 m jump (d^2 1250) for 0.9 s: rejected, still trusted (the fix timeout stops)
    for k in range(10):
        assert g.judge(1250.0, 0.3 + 0.1 * k) == 'reject'
    assert g.trusted and g.rejecting_since_s == pytest.approx(0.3)
    # 1.0 s after the first rejection: re-initialise, no longer trusted
    assert g.judge(1250.0, 1.3) == 'reinit'
    assert not g.trusted and g.rejecting_since_s is None
    assert g.rejected_total == 11 and g.accepted_total == 2
    assert g.max_accepted_nis == pytest.approx(18.42)


def test_fix_gate_good_fix_ends_rejection_and_untrusted_start_restarts_count():
    g = FixGate(chi2=10.0, max_rejected_s=1.0, consistent_fixes=3)
    g.initialized_from_fix()
    assert g.judge(50.0, 0.0) == 'reject'          # before trust: the count starts again
    assert g.judge(1.0, 0.1) == 'accept'
    assert g.judge(1.0, 0.2) == 'accept'
    assert not g.trusted                            # 2 in a row since the rejection
    assert g.judge(1.0, 0.3) == 'accept'
    assert g.trusted
    assert g.judge(50.0, 0.4) == 'reject'
    assert g.judge(1.0, 1.35) == 'accept'           # a good fix ends the rejection window
    assert g.judge(50.0, 1.4) == 'reject'
    assert g.judge(50.0, 2.3) == 'reject'           # 0.9 s since the new first rejection
    assert g.judge(math.nan, 2.4) == 'reinit'       # a non-finite d^2 is never accepted


def test_fix_gate_disabled_and_bad_arguments():
    g = FixGate(chi2=0.0, consistent_fixes=1)
    assert g.judge(1e9, 0.0) == 'accept' and g.trusted
    for kwargs, name in (({'chi2': -1.0}, 'gate_chi2'), ({'max_rejected_s': 0.0},
                         'max_rejected_s'), ({'consistent_fixes': 0}, 'consistent_fixes'),
                         ({'consistent_fixes': 1.5}, 'consistent_fixes')):
        with pytest.raises(ValueError, match=name):
            FixGate(**kwargs)


def test_fix_type_from_status_and_covariance():
    from p2p_nav_core.estimation.measurements import fix_type
    from p2p_nav_core.nmea.parse import navsat_from_gga, parse_sentence
    from p2p_nav_core.nmea.write import format_gga
    kinds = {}
    for quality in (0, 1, 2, 4, 5):
        gga = parse_sentence(format_gga(1.0e9, 51.0, 3.7, quality=quality, hdop=0.9).strip())
        c = navsat_from_gga(gga)
        kinds[quality] = fix_type(c.status, c.position_covariance, c.position_covariance_type)
    # nmea_navsat_driver's mapping: 4 and 5 share a status; HDOP 0.9 x 0.02 m vs x 4 m
    assert kinds == {0: 'none', 1: 'single', 2: 'SBAS', 4: 'RTK fixed', 5: 'RTK float'}
    assert fix_type(2, [0.0] * 9, 0) == 'GBAS'
