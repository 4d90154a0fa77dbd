"""Yaw, covariances and turn rate of imu_driver (p2p_nav_core.estimation.imu), hand-worked."""
import math

import pytest

from p2p_nav_core.estimation.imu import (Heading, ImuConfig, ImuInvalid, heading_from_imu,
                                         omega_about, quaternion_problem, yaw_from_quaternion,
                                         yaw_std_dev)

C45 = math.cos(math.pi / 4)      # = sin(pi/4) = 0.70710678
ZERO9 = [0.0] * 9


def diag(a, b, c):
    return [a, 0.0, 0.0, 0.0, b, 0.0, 0.0, 0.0, c]


def test_identity_is_east():
    # q = (1, 0, 0, 0): atan2(2(1*0 + 0*0), 1 - 2(0 + 0)) = atan2(0, 1) = 0
    assert yaw_from_quaternion(1.0, 0.0, 0.0, 0.0) == 0.0


def test_ninety_degrees_about_z():
    # q = (cos45, 0, 0, sin45): 2(q0 q3) = 2 * 0.5 = 1; 1 - 2 q3^2 = 1 - 1 = 0
    # atan2(1, 0) = pi/2 (facing north, CCW positive)
    assert yaw_from_quaternion(C45, 0.0, 0.0, C45) == pytest.approx(math.pi / 2, abs=1e-12)
    # q = (cos45, 0, 0, -sin45): atan2(-1, 0) = -pi/2
    assert yaw_from_quaternion(C45, 0.0, 0.0, -C45) == pytest.approx(-math.pi / 2, abs=1e-12)


def test_half_turn_is_plus_pi():
    # q = (0, 0, 0, 1): atan2(2(0*1 + 0), 1 - 2*1) = atan2(0, -1) = pi; (-pi, pi] keeps +pi
    assert yaw_from_quaternion(0.0, 0.0, 0.0, 1.0) == pytest.approx(math.pi, abs=1e-12)
    # q = (0, 0, 0, -1) is the same rotation: atan2(-0.0, -1) = -pi -> wrapped to +pi
    assert yaw_from_quaternion(0.0, 0.0, 0.0, -1.0) == pytest.approx(math.pi, abs=1e-12)


def test_yaw_independent_of_roll():
    # q = qz(psi) * qx(phi): w = c_psi c_phi, x = c_psi s_phi, y = s_psi s_phi, z = s_psi c_phi
    # (half angles). 2(wz + xy) = 2 c_psi s_psi (c_phi^2 + s_phi^2) = sin(psi);
    # 1 - 2(y^2 + z^2) = 1 - 2 s_psi^2 = cos(psi)  ->  yaw = psi for any roll phi.
    psi, phi = math.radians(30.0), math.radians(20.0)
    cp, sp = math.cos(psi / 2), math.sin(psi / 2)
    cr, sr = math.cos(phi / 2), math.sin(phi / 2)
    yaw = yaw_from_quaternion(cp * cr, cp * sr, sp * sr, sp * cr)
    assert yaw == pytest.approx(psi, abs=1e-12)
    # pure roll of 45 degrees: z = y = 0 -> atan2(0, 1) = 0
    assert yaw_from_quaternion(math.cos(math.pi / 8), math.sin(math.pi / 8), 0, 0) == 0.0


def test_slightly_off_unit_quaternion_is_normalised():
    # 1.05 * (cos45, 0, 0, sin45): unnormalised the formula would give
    # atan2(2 * 1.1025 * 0.5, 1 - 2 * 1.1025 * 0.5) = atan2(1.1025, -0.1025) = 95.3 deg;
    # normalised it is the 90 degree rotation it stands for.
    k = 1.05
    assert quaternion_problem(k * C45, 0, 0, k * C45, 0.1) is None
    assert yaw_from_quaternion(k * C45, 0, 0, k * C45) == pytest.approx(math.pi / 2, abs=1e-12)


def test_yaw_offset_and_wrap():
    # pi/2 + pi/2 = pi; pi/2 + pi = 3pi/2 -> -pi/2; 0 - 0.1 = -0.1
    assert yaw_from_quaternion(C45, 0, 0, C45, math.pi / 2) == pytest.approx(math.pi)
    assert yaw_from_quaternion(C45, 0, 0, C45, math.pi) == pytest.approx(-math.pi / 2)
    assert yaw_from_quaternion(1, 0, 0, 0, -0.1) == pytest.approx(-0.1)


@pytest.mark.parametrize('q, word', [
    ((0.0, 0.0, 0.0, 0.0), 'all zero'),
    ((float('nan'), 0.0, 0.0, 1.0), 'not finite'),
    ((float('inf'), 0.0, 0.0, 0.0), 'not finite'),
    ((2 * C45, 0.0, 0.0, 2 * C45), 'norm 2.0000'),     # norm 2: 1 away from unit
    ((0.8, 0.0, 0.0, 0.0), 'norm 0.8000'),             # |0.8 - 1| = 0.2 > 0.1
])
def test_invalid_quaternions(q, word):
    reason = quaternion_problem(*q, max_norm_error=0.1)
    assert reason is not None and word in reason
    with pytest.raises(ImuInvalid, match=word):
        heading_from_imu(q, ZERO9, (0, 0, 0), ZERO9)


def test_norm_tolerance_boundary():
    # norm 0.95: |0.95 - 1| = 0.05 <= 0.1 valid; but invalid with a tolerance of 0.01
    assert quaternion_problem(0.95, 0, 0, 0, 0.1) is None
    assert quaternion_problem(0.95, 0, 0, 0, 0.01) is not None


def test_yaw_std_dev():
    # index 8 is the variance about z: sqrt(0.0025) = 0.05 rad
    assert yaw_std_dev(diag(0.01, 0.04, 0.0025)) == pytest.approx(0.05)
    # all zero = covariance unknown -> the default
    assert yaw_std_dev(ZERO9, default=0.01745) == 0.01745
    # element 0 == -1: orientation not provided
    with pytest.raises(ImuInvalid, match='not provided'):
        yaw_std_dev([-1.0] + [0.0] * 8)
    with pytest.raises(ImuInvalid, match='covariance'):
        yaw_std_dev(diag(0.01, 0.01, -0.01))
    with pytest.raises(ImuInvalid, match='covariance'):
        yaw_std_dev(diag(0.01, 0.01, float('nan')))
    with pytest.raises(ImuInvalid, match='9'):
        yaw_std_dev([0.0] * 4)


def test_omega_about_each_axis():
    av = (0.1, -0.3, 0.2)
    cov = diag(0.01, 0.04, 0.09)      # std devs 0.1, 0.2, 0.3
    assert omega_about(av, cov, 'x') == pytest.approx((0.1, 0.1))
    assert omega_about(av, cov, 'y') == pytest.approx((-0.3, 0.2))
    assert omega_about(av, cov, 'z') == pytest.approx((0.2, 0.3))
    assert omega_about(av, ZERO9, 'y', default=0.0698) == pytest.approx((-0.3, 0.0698))
    with pytest.raises(ImuInvalid, match='not provided'):
        omega_about(av, [-1.0] + [0.0] * 8, 'z')
    with pytest.raises(ImuInvalid, match='not finite'):
        omega_about((0.0, 0.0, float('nan')), cov, 'z')
    with pytest.raises(ValueError):
        omega_about(av, cov, 'w')


def test_heading_from_imu_whole_answer():
    cfg = ImuConfig(yaw_offset_rad=-math.pi / 2, omega_axis='y',
                    default_std_dev_ang_rad=0.02, default_std_dev_omega_radps=0.07)
    # yaw pi/2 (quaternion above) + offset -pi/2 = 0; orientation covariance unknown -> 0.02;
    # omega about y = -0.3 with variance 0.04 -> std 0.2
    h = heading_from_imu((C45, 0, 0, C45), ZERO9, (0.1, -0.3, 0.2), diag(0.01, 0.04, 0.09), cfg)
    assert isinstance(h, Heading)
    assert h.angle == pytest.approx(0.0, abs=1e-12)
    assert h.std_dev_ang == 0.02
    assert h.omega == pytest.approx(-0.3)
    assert h.std_dev_omega == pytest.approx(0.2)


def test_orientation_not_provided_makes_reading_invalid():
    with pytest.raises(ImuInvalid, match='orientation not provided'):
        heading_from_imu((1, 0, 0, 0), [-1.0] + [0.0] * 8, (0, 0, 0), ZERO9)


@pytest.mark.parametrize('kwargs', [
    {'omega_axis': 'q'},
    {'yaw_offset_rad': float('nan')},
    {'default_std_dev_ang_rad': 0.0},
    {'default_std_dev_omega_radps': -1.0},
    {'max_quaternion_norm_error': 0.0},
    {'max_quaternion_norm_error': 1.5},
])
def test_config_validation(kwargs):
    with pytest.raises(ValueError):
        ImuConfig(**kwargs)
