"""Heading and turn rate from an IMU reading (the imu_driver's ``Angle`` service).

Pure functions over plain numbers (no ROS messages), so they are unit-tested without a
master. The node passes the fields of a ``sensor_msgs/Imu``:

* yaw by the paper's formula (NASA [14]) theta = atan2(2(q0 q3 + q1 q2), 1 - 2(q2^2 + q3^2))
  with q0 = w, q1 = x, q2 = y, q3 = z, plus a yaw offset (magnetometer heading -> ENU),
  wrapped to (-pi, pi]. The formula holds for a unit quaternion; a quaternion within the
  norm tolerance is normalised first, so a slightly off-unit quaternion still gives the yaw
  of the rotation it stands for.
* a quaternion is invalid when it is not finite, all zero, or its norm is more than
  ``max_norm_error`` from 1.
* covariances follow the sensor_msgs/Imu documentation: element 0 == -1 means "this
  quantity is not provided" (-> invalid reading); an all-zero matrix means "covariance
  unknown" (-> the configured default standard deviation); otherwise the standard
  deviation is the square root of the diagonal element (index 8 = yaw / about z for the
  orientation; 0, 4, 8 = about x, y, z for the angular velocity). A negative or non-finite
  variance is invalid.
"""
from dataclasses import dataclass
import math

from p2p_nav_core.geo.angles import wrap_angle

AXES = {'x': 0, 'y': 1, 'z': 2}

DEFAULT_STD_DEV_ANG_RAD = 0.01745        # 1 degree (the authors' value)
DEFAULT_STD_DEV_OMEGA_RADPS = 0.0698     # 4 deg/s (paper's Kalman scenario)
DEFAULT_MAX_QUATERNION_NORM_ERROR = 0.1
#: imu_driver's ``~timeout_s``: Angle fails when no valid reading came this long (s)
DEFAULT_TIMEOUT_S = 0.2
#: imu_driver's ``~yaw_offset_rad`` for razor_imu_9dof (rad): its yaw is the compass's, 0
#: facing magnetic north and counter-clockwise (yaw = -AHRS yaw + imu_yaw_calibration);
#: ENU's 0 faces east, a quarter turn clockwise of north
RAZOR_YAW_OFFSET_RAD = math.pi / 2


class ImuInvalid(ValueError):
    """An IMU reading that must not be used; ``str()`` is the reason."""


@dataclass(frozen=True)
class ImuConfig:
    """The imu_driver parameters (see docs/interfaces.md)."""

    yaw_offset_rad: float = 0.0
    omega_axis: str = 'z'
    default_std_dev_ang_rad: float = DEFAULT_STD_DEV_ANG_RAD
    default_std_dev_omega_radps: float = DEFAULT_STD_DEV_OMEGA_RADPS
    max_quaternion_norm_error: float = DEFAULT_MAX_QUATERNION_NORM_ERROR

    def __post_init__(self):
        if not math.isfinite(self.yaw_offset_rad):
            raise ValueError(f'yaw_offset_rad must be finite, got {self.yaw_offset_rad}')
        if self.omega_axis not in AXES:
            raise ValueError(f"omega_axis must be one of 'x', 'y', 'z', got {self.omega_axis!r}")
        for name in ('default_std_dev_ang_rad', 'default_std_dev_omega_radps'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f'{name} must be a finite number > 0, got {v}')
        e = self.max_quaternion_norm_error
        if not (math.isfinite(e) and 0.0 < e < 1.0):
            raise ValueError(f'max_quaternion_norm_error must be in (0, 1), got {e}')


@dataclass(frozen=True)
class Heading:
    """What ``Angle`` returns: yaw (rad, ENU), its std dev, turn rate (rad/s), its std dev."""

    angle: float
    std_dev_ang: float
    omega: float
    std_dev_omega: float


def quaternion_problem(w, x, y, z, max_norm_error=DEFAULT_MAX_QUATERNION_NORM_ERROR):
    """``None`` for a usable quaternion, else a short reason why it is not."""
    if not (math.isfinite(w) and math.isfinite(x) and math.isfinite(y)
            and math.isfinite(z)):
        return f'quaternion is not finite (w={w}, x={x}, y={y}, z={z})'
    if w == 0.0 and x == 0.0 and y == 0.0 and z == 0.0:
        return 'quaternion is all zero (no orientation)'
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    if abs(norm - 1.0) > max_norm_error:
        return (f'quaternion norm {norm:.4f} is more than {max_norm_error:g} from 1 '
                '(not a rotation)')
    return None


def yaw_from_quaternion(w, x, y, z, yaw_offset_rad=0.0):
    """Yaw (rad, wrapped to (-pi, pi]) by the paper's formula, plus ``yaw_offset_rad``.

    The quaternion is normalised first (the formula assumes a unit quaternion); an all-zero
    or non-finite quaternion raises :class:`ImuInvalid`.
    """
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    if not (math.isfinite(norm) and norm > 0.0):
        raise ImuInvalid(f'quaternion cannot give a yaw (w={w}, x={x}, y={y}, z={z})')
    q0, q1, q2, q3 = w / norm, x / norm, y / norm, z / norm
    theta = math.atan2(2.0 * (q0 * q3 + q1 * q2), 1.0 - 2.0 * (q2 * q2 + q3 * q3))
    return wrap_angle(theta + yaw_offset_rad)


def std_dev_from_covariance(covariance, index, default, what):
    """Std dev of one diagonal element of a row-major 3x3 covariance (9 numbers).

    ``covariance[0] == -1`` -> :class:`ImuInvalid` (the quantity is not provided);
    all zero -> ``default`` (covariance unknown); otherwise sqrt(covariance[index]).
    """
    cov = [float(c) for c in covariance]
    if len(cov) != 9:
        raise ImuInvalid(f'{what} covariance has {len(cov)} elements, expected 9')
    if cov[0] == -1.0:
        raise ImuInvalid(f'{what} not provided (covariance[0] == -1)')
    if all(c == 0.0 for c in cov):
        return float(default)
    var = cov[index]
    if not (math.isfinite(var) and var >= 0.0):
        raise ImuInvalid(f'{what} variance covariance[{index}] = {var} is not a finite '
                         'number >= 0')
    return math.sqrt(var)


def yaw_std_dev(orientation_covariance, default=DEFAULT_STD_DEV_ANG_RAD):
    """Std dev of the yaw (rad) from ``orientation_covariance`` (index 8 = about z).

    ``default``: the std dev (rad) when the covariance is unknown (all zero).
    """
    return std_dev_from_covariance(orientation_covariance, 8, default, 'orientation')


def omega_about(angular_velocity, angular_velocity_covariance, axis='z',
                default=DEFAULT_STD_DEV_OMEGA_RADPS):
    """(omega, std dev) of the angular velocity (x, y, z) about ``axis``.

    ``angular_velocity``: (x, y, z) rad/s; ``default``: the std dev (rad/s) when the
    covariance is unknown (all zero). Both results are in rad/s.
    """
    if axis not in AXES:
        raise ValueError(f"axis must be one of 'x', 'y', 'z', got {axis!r}")
    i = AXES[axis]
    omega = float(angular_velocity[i])
    if not math.isfinite(omega):
        raise ImuInvalid(f'angular velocity about {axis} is not finite ({omega})')
    std = std_dev_from_covariance(angular_velocity_covariance, 4 * i, default,
                                  'angular velocity')
    return omega, std


def heading_from_imu(orientation, orientation_covariance, angular_velocity,
                     angular_velocity_covariance, config=ImuConfig()):
    """The whole ``Angle`` answer from one IMU reading.

    ``orientation`` is (w, x, y, z) -- note w first, as q0 in the paper;
    ``angular_velocity`` is (x, y, z) rad/s; covariances are 9 numbers, row-major.
    Raises :class:`ImuInvalid` with the reason when the reading must not be used.
    """
    w, x, y, z = (float(c) for c in orientation)
    problem = quaternion_problem(w, x, y, z, config.max_quaternion_norm_error)
    if problem:
        raise ImuInvalid(problem)
    angle = yaw_from_quaternion(w, x, y, z, config.yaw_offset_rad)
    std_ang = yaw_std_dev(orientation_covariance, config.default_std_dev_ang_rad)
    omega, std_omega = omega_about(angular_velocity, angular_velocity_covariance,
                                   config.omega_axis, config.default_std_dev_omega_radps)
    return Heading(angle, std_ang, omega, std_omega)


def angle_problem(have_reading, age_s, timeout_s):
    """Why imu_driver's Angle service cannot answer (a string), or None when it can.

    ``have_reading``: a valid reading came at all; ``age_s``: how old the last valid one
    is (s, ROS time); ``timeout_s``: the oldest it may be (``~timeout_s``). A negative age
    (ROS time went back) is stale too."""
    if not have_reading:
        return 'no valid IMU message received'
    if not 0.0 <= age_s <= timeout_s:
        return f'IMU stale: last valid message {age_s:.3f} s ago (timeout_s {timeout_s:g})'
    return None
