"""imu_driver's parameters, each with its one code default (ROS-free).

The heading and timeout defaults are p2p_nav_core.estimation.imu's; all equal
config/robot.yaml's imu_driver section (a unit test compares them).
"""
from dataclasses import dataclass

from p2p_nav_core.estimation.imu import (DEFAULT_MAX_QUATERNION_NORM_ERROR,
                                         DEFAULT_STD_DEV_ANG_RAD, DEFAULT_STD_DEV_OMEGA_RADPS,
                                         DEFAULT_TIMEOUT_S, RAZOR_YAW_OFFSET_RAD,
                                         ImuConfig)
from p2p_nav_runtime.params import ParamError


@dataclass(frozen=True)
class ImuDriverConfig:
    """What imu_driver runs with."""

    heading: ImuConfig          # how a sensor_msgs/Imu becomes a heading
    timeout_s: float            # Angle fails when no valid message came this long (s)


def read_config(params):
    """Read and check the parameters with ``params`` (p2p_nav_runtime.params.Params);
    raises its ParamError naming the parameter."""
    axis = params.string('omega_axis', 'z', choices=('x', 'y', 'z'), lower=True)
    kwargs = dict(
        yaw_offset_rad=params.number('yaw_offset_rad', RAZOR_YAW_OFFSET_RAD),
        omega_axis=axis,
        default_std_dev_ang_rad=params.number(
            'default_std_dev_ang_rad', DEFAULT_STD_DEV_ANG_RAD, positive=True),
        default_std_dev_omega_radps=params.number(
            'default_std_dev_omega_radps', DEFAULT_STD_DEV_OMEGA_RADPS, positive=True),
        max_quaternion_norm_error=params.number(
            'max_quaternion_norm_error', DEFAULT_MAX_QUATERNION_NORM_ERROR, positive=True))
    try:
        heading = ImuConfig(**kwargs)
    except ValueError as e:      # ImuConfig names the field = the parameter
        raise ParamError(f'~{e}') from None
    return ImuDriverConfig(heading, params.number('timeout_s', DEFAULT_TIMEOUT_S, positive=True))
