#!/usr/bin/env python3
"""rostest: imu_driver's Angle returns the yaw of a published quaternion and fails when
the IMU is missing, stale, has a zero quaternion, or its stamps stop increasing."""
import math
import threading
import unittest

import rospy
import rostest
from sensor_msgs.msg import Imu

from imu_driver.srv import Angle

POLL_S = 0.05
WAIT_S = 10.0


class AngleTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('rt_angle')
        cls.q = rospy.get_param('~quaternion_wxyz')
        cls.ovar = rospy.get_param('~orientation_variances')
        cls.av = rospy.get_param('~angular_velocity')
        cls.exp = (rospy.get_param('~expected_angle'), rospy.get_param('~expected_std_dev_ang'),
                   rospy.get_param('~expected_omega'), rospy.get_param('~expected_std_dev_omega'))
        cls.tol = float(rospy.get_param('~tolerance'))
        cls.timeout_s = rospy.get_param('~imu_timeout_s')
        cls.pub = rospy.Publisher('imu', Imu, queue_size=10)
        cls.lock = threading.Lock()
        cls.template = None         # message to publish at 20 Hz (None = silent)
        cls.fixed_stamp = None      # publish with this stamp instead of "now"
        cls.last_stamp = None
        cls.timer = rospy.Timer(rospy.Duration(0.05), cls._tick)
        rospy.wait_for_service('Angle', timeout=30.0)
        cls.angle = rospy.ServiceProxy('Angle', Angle)
        deadline = rospy.get_rostime() + rospy.Duration(WAIT_S)
        while cls.pub.get_num_connections() == 0 and rospy.get_rostime() < deadline:
            rospy.sleep(POLL_S)

    @classmethod
    def _tick(cls, _event):
        with cls.lock:
            msg, fixed = cls.template, cls.fixed_stamp
            if msg is None:
                return
            msg.header.stamp = fixed if fixed is not None else rospy.get_rostime()
            cls.last_stamp = msg.header.stamp
            cls.pub.publish(msg)

    def make(self, q):
        m = Imu()
        m.header.frame_id = 'imu_link'
        m.orientation.w, m.orientation.x, m.orientation.y, m.orientation.z = q
        a, b, c = self.ovar
        m.orientation_covariance = [a, 0, 0, 0, b, 0, 0, 0, c]
        m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = self.av
        m.angular_velocity_covariance = [0.0] * 9
        m.linear_acceleration_covariance = [-1.0] + [0.0] * 8
        return m

    def publish(self, msg, fixed_stamp=None):
        cls = type(self)            # the timer reads the class attributes
        with cls.lock:
            cls.template, cls.fixed_stamp = msg, fixed_stamp

    def call(self):
        """(response, None) or (None, error message)."""
        try:
            return self.angle(), None
        except rospy.ServiceException as e:
            return None, str(e)

    def poll(self, pred, wait_s=WAIT_S):
        """Call Angle until pred(response, error) holds; return the last (response, error)."""
        deadline = rospy.get_rostime() + rospy.Duration(wait_s)
        while True:
            r, err = self.call()
            if pred(r, err) or rospy.get_rostime() > deadline:
                return r, err
            rospy.sleep(POLL_S)

    def assert_expected(self, r, err=None):
        self.assertIsNotNone(r, f'Angle failed: {err}')
        got = (r.angle, r.std_dev_ang, r.omega, r.std_dev_omega)
        for name, g, e in zip(('angle', 'std_dev_ang', 'omega', 'std_dev_omega'), got, self.exp):
            self.assertAlmostEqual(g, e, delta=self.tol, msg=f'{name}: got {g}, expected {e}')

    def ok(self, r, _err):
        return r is not None and abs(r.angle - self.exp[0]) < self.tol

    def test_sequence(self):
        # 1. nothing published yet -> fails
        r, err = self.call()
        self.assertIsNone(r)
        self.assertIn('no IMU message', err)

        # 2. the published quaternion -> its yaw, std devs and omega
        self.publish(self.make(self.q))
        r, err = self.poll(self.ok)
        self.assert_expected(r, err)

        # 3. all-zero quaternion -> fails with the reason
        self.publish(self.make((0.0, 0.0, 0.0, 0.0)))
        r, err = self.poll(lambda r, e: e is not None)
        self.assertIsNone(r)
        self.assertIn('all zero', err)

        # 4. valid again -> answers again
        self.publish(self.make(self.q))
        r, err = self.poll(self.ok)
        self.assert_expected(r, err)

        # 5. a different yaw (90 deg) whose stamp does not increase (equal to the last
        #    accepted one) for 3 timeouts: ignored, so Angle never returns it and goes stale
        with self.lock:
            stamp = self.last_stamp
        self.publish(self.make((math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4))),
                     fixed_stamp=stamp)
        deadline = rospy.get_rostime() + rospy.Duration(3 * self.timeout_s)
        while rospy.get_rostime() < deadline:
            r, err = self.call()
            if r is not None:
                self.assertAlmostEqual(r.angle, self.exp[0], delta=self.tol,
                                       msg='a message with a non-increasing stamp was used')
            rospy.sleep(POLL_S)
        r, err = self.poll(lambda r, e: e is not None)
        self.assertIsNone(r)
        self.assertIn('stale', err)

        # 6. valid messages again, then silence -> stale
        self.publish(self.make(self.q))
        r, err = self.poll(self.ok)
        self.assert_expected(r, err)
        self.publish(None)
        r, err = self.poll(lambda r, e: e is not None)
        self.assertIsNone(r)
        self.assertIn('stale', err)


if __name__ == '__main__':
    rostest.rosrun('imu_driver', 'angle', AngleTest)
