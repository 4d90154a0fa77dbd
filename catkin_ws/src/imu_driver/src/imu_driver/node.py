"""imu_driver: heading service ``Angle`` from the sensor_msgs/Imu on ``imu``.

The subscriber only stores the latest message and its receipt time (ROS time); messages
whose header stamp does not increase are ignored. The ``Angle`` handler computes the answer
from the stored message with :func:`p2p_nav_core.imu.heading_from_imu` and fails
(rospy.ServiceException on the client, so the controller stops) when no message arrived
within ``~timeout_s`` or the reading is invalid (zero / non-finite / non-unit quaternion,
orientation or angular velocity marked "not provided").
"""
import sys
import threading

import rospy
from sensor_msgs.msg import Imu

from imu_driver.srv import Angle, AngleResponse
from p2p_nav_core.imu import (DEFAULT_MAX_QUATERNION_NORM_ERROR, DEFAULT_STD_DEV_ANG_RAD,
                              DEFAULT_STD_DEV_OMEGA_RADPS, ImuConfig, ImuInvalid,
                              heading_from_imu)
from p2p_nav_core.params import ParamError, Params


class ImuDriver:
    def __init__(self):
        params = Params(lambda n, d: rospy.get_param('~' + n, d))
        axis = params.string('omega_axis', 'z', choices=('x', 'y', 'z'), lower=True)
        kwargs = dict(
            yaw_offset_rad=params.number('yaw_offset_rad', 0.0),
            omega_axis=axis,
            default_std_dev_ang_rad=params.number(
                'default_std_dev_ang_rad', DEFAULT_STD_DEV_ANG_RAD, positive=True),
            default_std_dev_omega_radps=params.number(
                'default_std_dev_omega_radps', DEFAULT_STD_DEV_OMEGA_RADPS, positive=True),
            max_quaternion_norm_error=params.number(
                'max_quaternion_norm_error', DEFAULT_MAX_QUATERNION_NORM_ERROR, positive=True))
        try:
            self.config = ImuConfig(**kwargs)
        except ValueError as e:      # ImuConfig names the field = the parameter
            raise ParamError(f'~{e}') from None
        self.timeout_s = params.number('timeout_s', 0.5, positive=True)

        self._lock = threading.Lock()
        self._msg = None
        self._receipt = None
        self._last_stamp = None
        self._sub = rospy.Subscriber('imu', Imu, self._on_imu, queue_size=10)
        self._srv = rospy.Service('Angle', Angle, self._handle_angle)
        rospy.loginfo('imu_driver: yaw offset %g rad, omega about %s, timeout %g s',
                      self.config.yaw_offset_rad, self.config.omega_axis, self.timeout_s)

    def _on_imu(self, msg):
        now = rospy.get_rostime()
        stamp = msg.header.stamp
        with self._lock:
            if self._receipt is not None and now < self._receipt:
                # ROS time jumped backwards (simulation or bag restarted): start afresh
                self._msg = self._receipt = self._last_stamp = None
            if self._last_stamp is not None and stamp <= self._last_stamp:
                last = self._last_stamp
                ignore = True
            else:
                self._msg, self._receipt, self._last_stamp = msg, now, stamp
                ignore = False
        if ignore:
            rospy.logwarn_throttle(
                5.0, 'imu_driver: imu header.stamp %.6f does not increase (last %.6f); '
                'message ignored' % (stamp.to_sec(), last.to_sec()))

    def _handle_angle(self, _req):
        now = rospy.get_rostime()
        with self._lock:
            msg, receipt = self._msg, self._receipt
        if msg is None:
            raise rospy.ServiceException(
                f'no IMU message received on {rospy.resolve_name("imu")}')
        age = (now - receipt).to_sec()
        if not 0.0 <= age <= self.timeout_s:
            raise rospy.ServiceException(
                f'IMU stale: last message {age:.3f} s ago (timeout_s {self.timeout_s:g})')
        q, av = msg.orientation, msg.angular_velocity
        try:
            h = heading_from_imu((q.w, q.x, q.y, q.z), msg.orientation_covariance,
                                 (av.x, av.y, av.z), msg.angular_velocity_covariance,
                                 self.config)
        except ImuInvalid as e:
            rospy.logwarn_throttle(5.0, f'imu_driver: invalid IMU reading: {e}')
            raise rospy.ServiceException(f'IMU reading invalid: {e}') from None
        return AngleResponse(angle=h.angle, std_dev_ang=h.std_dev_ang, omega=h.omega,
                             std_dev_omega=h.std_dev_omega)


def main():
    rospy.init_node('imu_driver')
    try:
        ImuDriver()
    except ParamError as e:
        rospy.logfatal('imu_driver: %s', e)
        sys.exit(1)
    rospy.spin()
