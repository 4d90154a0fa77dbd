"""odometry_source's ROS-free helpers."""
import math

import numpy as np
import pytest

from odometry_source.logic import (DEFAULT_FIX_VARIANCE_M2, angle_variances, body_velocity,
                                   fix_covariance, fix_problem, odom_covariances,
                                   yaw_quaternion)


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
    x, y, z, w = yaw_quaternion(math.pi / 2)     # 90 deg about z: z = w = sqrt(1/2)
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
