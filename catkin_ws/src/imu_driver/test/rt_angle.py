#!/usr/bin/env python3
"""rostest: imu_driver's Angle returns the yaw of a published quaternion and fails when
the IMU is missing, stale, has a zero quaternion, or its stamps stop increasing; and,
worst of 20 trials, that it fails within ~timeout_s (0.2 s) of the last VALID message
whatever replaces it: silence, an all-zero or non-unit quaternion, orientation_covariance[0]
= -1, or a stamp that does not increase."""
import math
import threading
import time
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
        cls.last_valid_wall = None  # wall time of the last publication of a valid message
        cls.template_valid = False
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
            if cls.template_valid:
                cls.last_valid_wall = time.monotonic()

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

    def publish(self, msg, fixed_stamp=None, valid=False):
        cls = type(self)            # the timer reads the class attributes
        with cls.lock:
            cls.template, cls.fixed_stamp = msg, fixed_stamp
            cls.template_valid = valid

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
        self.assertIn('no valid IMU message', err)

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

    def test_stop_latency_worst_of_20(self):
        """Angle fails within the bound after the last valid message, 20 trials over five
        kinds of fault (four each); the faulty message never reaches the answer."""
        trials = int(rospy.get_param('~stop_trials', 20))
        bound_s = float(rospy.get_param('~max_stop_latency_s'))
        poll_s = 0.005
        proxy = rospy.ServiceProxy('Angle', Angle, persistent=True)

        def fault(kind):
            if kind == 'silence':
                return None, None
            if kind == 'zero_quaternion':
                return self.make((0.0, 0.0, 0.0, 0.0)), None
            if kind == 'non_unit_quaternion':
                return self.make(tuple(1.5 * c for c in self.q)), None
            if kind == 'orientation_not_provided':
                m = self.make(self.q)
                m.orientation_covariance[0] = -1.0
                return m, None
            with self.lock:                         # stamp_not_increasing
                stamp = self.last_stamp
            return self.make((math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4))), stamp

        kinds = ('silence', 'zero_quaternion', 'non_unit_quaternion',
                 'orientation_not_provided', 'stamp_not_increasing')
        latencies = {}
        for i in range(trials):
            kind = kinds[i % len(kinds)]
            self.publish(self.make(self.q), valid=True)
            r, err = self.poll(self.ok)
            self.assert_expected(r, err)
            rospy.sleep(0.15)
            msg, stamp = fault(kind)
            self.publish(msg, fixed_stamp=stamp)
            deadline = time.monotonic() + 5.0
            while time.monotonic() < deadline:
                try:
                    r = proxy()
                except rospy.ServiceException:
                    break
                self.assertAlmostEqual(r.angle, self.exp[0], delta=self.tol,
                                       msg=f'{kind}: the faulty message was used')
                time.sleep(poll_s)
            failed_at = time.monotonic()
            with self.lock:
                last_valid = self.last_valid_wall
            latencies.setdefault(kind, []).append(failed_at - last_valid)
        proxy.close()
        worst = {k: max(v) for k, v in latencies.items()}
        rospy.loginfo('rt_angle: worst stop latency of %d trials: %s', trials,
                      {k: round(v, 3) for k, v in worst.items()})
        print(f'IMU stop latency, worst of {trials}: ' + ', '.join(
            f'{k} {v:.3f} s' for k, v in worst.items()))
        for kind, w in worst.items():
            self.assertLessEqual(w, bound_s, f'{kind}: Angle still answered {w:.3f} s after '
                                             f'the last valid IMU message')


if __name__ == '__main__':
    rostest.rosrun('imu_driver', 'angle', AngleTest)
