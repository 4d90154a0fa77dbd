"""imu_driver: heading service ``Angle`` from the sensor_msgs/Imu on ``imu``.

The subscriber keeps the latest VALID reading and its receipt time (ROS time): each
message is checked on receipt with :func:`p2p_nav_core.estimation.imu.heading_from_imu` (a few
arithmetic operations), and one is dropped, with a throttled warning, when its header stamp
does not increase or the reading is invalid (zero / non-finite / non-unit quaternion,
orientation or angular velocity marked "not provided" by covariance[0] = -1). The
``Angle`` handler answers from the kept reading and fails (rospy.ServiceException on the
client, so odometry_source commands zero) when there is none or it is older than
``~timeout_s`` (0.2 s: ten periods of the Razor's 50 Hz). So an invalid message is a
missing one, and no valid message for 0.2 s stops the robot. While no message has come at
all, it says so every NO_IMU_WARN_S (with whether anything publishes ``imu``; invalid ones
have their own warning):
robot.launch with dry_run:=true starts no IMU publisher, and the robot would wait silently.
"""
import threading

import rospy
from sensor_msgs.msg import Imu

from imu_driver.config import read_config
from imu_driver.srv import Angle, AngleResponse
from p2p_nav_runtime import diagnostics
from p2p_nav_core.estimation.imu import ImuInvalid, angle_problem, heading_from_imu

NO_IMU_WARN_S = 5.0     # without any valid IMU message, warn this often


class ImuDriver:
    """The latest valid IMU reading, served as ``Angle``."""

    def __init__(self, runtime):
        cfg = read_config(runtime.params)
        self.config = cfg.heading
        self.timeout_s = cfg.timeout_s

        self._lock = threading.Lock()
        self._heading = None        # the last valid reading (p2p_nav_core.estimation.imu heading)
        self._receipt = None        # its receipt time
        self._last_stamp = None     # header stamp of the last message used
        self._invalid = 0
        self._last_problem = None
        # tcp_nodelay: readings are not held back by Nagle's algorithm (their age counts)
        self._sub = rospy.Subscriber('imu', Imu, self._on_imu, queue_size=10, tcp_nodelay=True)
        self._srv = rospy.Service('Angle', Angle, self._handle_angle)
        self._rate = diagnostics.RateMeter()
        self._invalid_seen = 0      # invalid count at the last diagnostics update
        self.diagnostics = diagnostics.start(runtime, rospy.resolve_name('imu'), [
            ('IMU', self._diagnose)])
        self._no_imu_timer = runtime.timer(NO_IMU_WARN_S, self._check_started)
        rospy.loginfo('imu_driver: yaw offset %g rad, omega about %s, timeout %g s',
                      self.config.yaw_offset_rad, self.config.omega_axis, self.timeout_s)

    def _check_started(self, _event):
        """Warn while no IMU message has come; quiet (and stopped) once one has, valid or
        not (an invalid one has its own warning)."""
        with self._lock:
            started = self._heading is not None or self._invalid > 0
        if started:
            self._no_imu_timer.shutdown()
            return
        topic = rospy.resolve_name('imu')
        who = ('nothing publishes it (robot.launch with dry_run:=true or imu_source:=none '
               'starts no IMU publisher)' if self._sub.get_num_connections() == 0 else
               'its publisher sends nothing')
        rospy.logwarn(f'imu_driver: no message on {topic} yet: {who}; Angle fails and the '
                      'robot will not move until one comes')

    def _on_imu(self, msg):
        now = rospy.get_rostime()
        stamp = msg.header.stamp
        q, av = msg.orientation, msg.angular_velocity
        try:
            heading = heading_from_imu((q.w, q.x, q.y, q.z), msg.orientation_covariance,
                                       (av.x, av.y, av.z), msg.angular_velocity_covariance,
                                       self.config)
            problem = None
        except ImuInvalid as e:
            heading, problem = None, f'invalid IMU reading: {e}'
        with self._lock:
            if self._receipt is not None and now < self._receipt:
                # ROS time jumped backwards (simulation or bag restarted): start afresh
                self._heading = self._receipt = self._last_stamp = None
            if self._last_stamp is not None and stamp <= self._last_stamp:
                problem = (f'imu header.stamp {stamp.to_sec():.6f} does not increase (last '
                           f'{self._last_stamp.to_sec():.6f})')
            elif heading is not None:
                self._heading, self._receipt, self._last_stamp = heading, now, stamp
                self._rate.tick(now.to_sec())
            if problem:
                self._invalid += 1
                self._last_problem = problem
        if problem:
            rospy.logwarn_throttle(5.0, f'imu_driver: {problem}; message dropped')

    def _diagnose(self, stat):
        """IMU: ERROR when no valid message came for ~timeout_s (Angle fails then), WARN
        when invalid messages were dropped since the last update; rate, age, counts."""
        with self._lock:            # the time under the lock: see _handle_angle
            now = rospy.get_rostime().to_sec()
            receipt, invalid, problem = self._receipt, self._invalid, self._last_problem
        age = now - receipt.to_sec() if receipt is not None else float('inf')
        new_invalid, self._invalid_seen = invalid - self._invalid_seen, invalid
        if receipt is None:
            stat.summary(diagnostics.ERROR, 'no valid IMU message yet')
        elif not age <= self.timeout_s:
            stat.summary(diagnostics.ERROR, f'IMU silent or invalid for {age:.2f} s '
                                            f'(timeout {self.timeout_s:g} s)')
        elif new_invalid:
            stat.summary(diagnostics.WARN, f'{new_invalid} invalid messages dropped')
        else:
            stat.summary(diagnostics.OK, 'valid readings')
        stat.add('rate (Hz)', f'{self._rate.rate_hz(now):.1f}')
        stat.add('age of the last valid message (s)', f'{age:.3f}')
        stat.add('invalid messages', invalid)
        stat.add('last problem', problem or '')
        return stat

    def _handle_angle(self, _req):
        # the time under the lock, as the reading: a reading stored between a clock read
        # outside it and the lock would be younger than now, a negative age, and a fresh
        # heading would be refused as stale (158 of 180453 calls under load)
        with self._lock:
            now = rospy.get_rostime()
            h, receipt, problem = self._heading, self._receipt, self._last_problem
        if h is None:
            why = f' (last message dropped: {problem})' if problem else ''
            raise rospy.ServiceException(
                f'{angle_problem(False, 0.0, self.timeout_s)} on '
                f'{rospy.resolve_name("imu")}{why}')
        stale = angle_problem(True, (now - receipt).to_sec(), self.timeout_s)
        if stale:
            why = f'; last message dropped: {problem}' if problem else ''
            raise rospy.ServiceException(f'{stale}{why}')
        return AngleResponse(angle=h.angle, std_dev_ang=h.std_dev_ang, omega=h.omega,
                             std_dev_omega=h.std_dev_omega)

