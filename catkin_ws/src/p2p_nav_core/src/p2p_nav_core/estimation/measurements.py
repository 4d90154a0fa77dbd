"""Checks and conversions of the measurements odometry_source fuses: GPS fix, GPS velocity,
the Angle service; the filter's process noise and its odometry covariances.

Plain numbers in, plain numbers out, so they are unit-tested without a master.
"""
import math

import numpy as np

from p2p_nav_core.estimation.imu import DEFAULT_STD_DEV_ANG_RAD, DEFAULT_STD_DEV_OMEGA_RADPS
from p2p_nav_core.nmea.navsat import (COVARIANCE_TYPE_UNKNOWN, STATUS_FIX, STATUS_NO_FIX,
                                      STATUS_SBAS_FIX)

# Used when a fix carries no usable covariance: conservative (1 m), so such a fix cannot
# pull the estimate harder than a metre-level receiver deserves.
DEFAULT_FIX_VARIANCE_M2 = 1.0
# The GPS velocity (RMC/VTG) carries no covariance; the authors used a variance of 0.05.
DEFAULT_VEL_VARIANCE_M2PS2 = 0.05
MIN_VARIANCE = 1e-6                 # floor: a zero variance would make the update singular
UNKNOWN_VARIANCE = 1e6              # odom covariance of what is not estimated (z, roll, pitch)


def fix_problem(status, lat, lon, age_s, timeout_s):
    """Why a fix must not be used (a string), or None when it is good.

    ``status``: the NavSatStatus status; ``lat``, ``lon``: degrees; ``age_s``: how old the
    fix is and ``timeout_s`` the oldest allowed (s).
    """
    if status <= STATUS_NO_FIX:
        return f'no GPS fix (status {status})'
    if not (math.isfinite(lat) and math.isfinite(lon)):
        return 'GPS fix without a finite latitude/longitude'
    if abs(lat) > 90.0 or abs(lon) > 180.0:
        return f'GPS fix out of range ({lat}, {lon})'
    if not age_s <= timeout_s:
        return f'GPS fix older than {timeout_s:g} s'
    return None


def fix_covariance(cov9, cov_type):
    """2x2 east/north covariance (m^2) of a NavSatFix, and whether the default was used.

    ``cov9``: the row-major 3x3 ENU position_covariance; ``cov_type``: its
    position_covariance_type. The default (:data:`DEFAULT_FIX_VARIANCE_M2` on the diagonal)
    replaces an unknown type, a non-finite or a negative variance; variances are floored at
    :data:`MIN_VARIANCE`, and a matrix that is not positive definite keeps only its
    variances.
    """
    # the east/north block, in plain floats (numpy costs more than the arithmetic for 2x2)
    v = [float(e) for e in cov9]
    if len(v) != 9:
        raise ValueError(f'position_covariance needs 9 values, got {len(v)}')
    ee, en, ne, nn = v[0], v[1], v[3], v[4]
    if cov_type == COVARIANCE_TYPE_UNKNOWN or not all(
            math.isfinite(e) for e in (ee, en, ne, nn)) or ee < 0.0 or nn < 0.0:
        return np.eye(2) * DEFAULT_FIX_VARIANCE_M2, True
    off = 0.5 * (en + ne)
    ee, nn = max(ee, MIN_VARIANCE), max(nn, MIN_VARIANCE)
    if ee * nn - off * off <= 0.0:      # not positive definite: keep the variances only
        off = 0.0
    return np.array([[ee, off], [off, nn]]), False


def angle_variances(std_dev_ang, std_dev_omega):
    """Variances (rad^2, (rad/s)^2) of the Angle service's heading and turn rate.

    ``std_dev_ang`` (rad), ``std_dev_omega`` (rad/s): the service's standard deviations;
    the imu_driver defaults (1 deg, 4 deg/s) replace a missing (<= 0) or non-finite
    standard deviation. Both variances are floored at :data:`MIN_VARIANCE`.
    """
    s_a = std_dev_ang if math.isfinite(std_dev_ang) and std_dev_ang > 0 \
        else DEFAULT_STD_DEV_ANG_RAD
    s_w = std_dev_omega if math.isfinite(std_dev_omega) and std_dev_omega > 0 \
        else DEFAULT_STD_DEV_OMEGA_RADPS
    return max(s_a * s_a, MIN_VARIANCE), max(s_w * s_w, MIN_VARIANCE)


def body_velocity(vx, vy, theta):
    """Map-frame velocity (east, north) -> base_link (forward, left).

    ``vx``, ``vy``: east, north (m/s); ``theta``: the heading (rad, ENU). Returns m/s.
    """
    c, s = math.cos(theta), math.sin(theta)
    return c * vx + s * vy, -s * vx + c * vy


def odom_covariances(p, theta):
    """Row-major 6x6 pose and twist covariances of nav_msgs/Odometry from the filter's P.

    ``p``: the 6x6 covariance of the state [X, vX, Y, vY, theta, omega]; ``theta``: the
    heading (rad): the twist is in base_link (rotated by theta). What is not estimated (z,
    roll, pitch and their rates) gets :data:`UNKNOWN_VARIANCE`.
    """
    p = np.asarray(p, dtype=float)
    pose = np.diag([0.0, 0.0, UNKNOWN_VARIANCE, UNKNOWN_VARIANCE, UNKNOWN_VARIANCE, 0.0])
    idx = {0: 0, 1: 2, 5: 4}            # odom (x, y, yaw) <- state (X, Y, theta)
    for i, si in idx.items():
        for j, sj in idx.items():
            pose[i, j] = p[si, sj]
    c, s = math.cos(theta), math.sin(theta)
    rot = np.array([[c, s], [-s, c]])
    vel = rot @ p[np.ix_([1, 3], [1, 3])] @ rot.T
    twist = np.diag([0.0, 0.0, UNKNOWN_VARIANCE, UNKNOWN_VARIANCE, UNKNOWN_VARIANCE,
                     p[5, 5]])
    twist[:2, :2] = vel
    return pose.ravel().tolist(), twist.ravel().tolist()


# Per-cycle process noise Q of the filter, [X, vX, Y, vY, theta, omega]: position
# (0.01 m)^2 per 0.05 s cycle (a random walk of 0.045 m/sqrt(s): wheel slip, terrain); the
# velocity prior from the command may be wrong by the whole command, ~0.5 m/s: the robot
# does not move as commanded under drive_controller's stop latch, in the DAC dead band
# (< 0.17 m/s), with a negative v and no reverse, or during the motor lag; heading and turn
# rate keep the paper's 1 (the IMU is trusted each cycle, as before). The paper's Q = I
# made P ~ 1 m^2, which lets any fix through a gate; (0.1 m/s)^2 on the velocity made a
# standing robot whose command was not executed reject its own good fixes.
DEFAULT_PROCESS_NOISE = (1.0e-4, 0.25, 1.0e-4, 0.25, 1.0, 1.0)


def process_noise(values):
    """Validate ``~process_noise`` (6 per-cycle variances, or one for all); a tuple of 6."""
    if isinstance(values, (int, float)) and not isinstance(values, bool):
        values = [values] * 6
    if not isinstance(values, (list, tuple)) or len(values) != 6:
        raise ValueError(f'process_noise: expected 6 variances [X, vX, Y, vY, theta, omega] '
                         f'or one number, got {values!r}')
    out = []
    for i, v in enumerate(values):
        if isinstance(v, bool) or not isinstance(v, (int, float)) \
                or not math.isfinite(v) or v <= 0.0:
            raise ValueError(f'process_noise[{i}]: must be a finite variance > 0, got {v!r}')
        out.append(float(v))
    return tuple(out)


#: A ground-based (GBAS, RTK) fix with a horizontal sigma up to this is RTK fixed (m).
#: nmea_navsat_driver maps RTK fixed and float to the same status; they differ by their
#: covariance: (HDOP * 0.02 m)^2 against (HDOP * 4 m)^2 with its default errors.
RTK_FIXED_MAX_SIGMA_M = 0.1


def fix_type(status, cov9, cov_type):
    """The fix type a NavSatFix shows, as a short word for the operator.

    One of ``none``, ``single``, ``SBAS``, ``RTK fixed``, ``RTK float`` or ``GBAS``
    (RTK without a usable covariance).
    ``status``: NavSatStatus.status; ``cov9``: the row-major 3x3 position_covariance (m2);
    ``cov_type``: its position_covariance_type."""
    if status <= STATUS_NO_FIX:
        return 'none'
    if status == STATUS_FIX:
        return 'single'
    if status == STATUS_SBAS_FIX:
        return 'SBAS'
    cov, defaulted = fix_covariance(cov9, cov_type)
    if defaulted:
        return 'GBAS'
    sigma = math.sqrt(max(cov[0, 0], cov[1, 1]))
    return 'RTK fixed' if sigma <= RTK_FIXED_MAX_SIGMA_M else 'RTK float'
