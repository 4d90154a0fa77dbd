#!/usr/bin/env python3
"""rostest: imu_driver's Angle returns the yaw of a published quaternion and fails when
the IMU is missing, stale, has a zero quaternion, or its stamps stop increasing; and, over 20
trials, that it fails between ~timeout_s (0.2 s) and ~timeout_s + one step of ROS time after
the last VALID message, whatever replaces it: silence, an all-zero or non-unit quaternion,
orientation_covariance[0] = -1, or a stamp that does not increase.

The test owns the ROS clock (/use_sim_time true, this test publishes /clock): it runs at
real rate for the sequence test and is held and stepped for the timing test, so that the
timeout is checked in the node's own time, exactly, whatever the load of the machine. How
late that is in wall time is the fault_report benchmark's and the graph test's business."""
import math
import re
import threading
import time

import rospy
import rostest
from sensor_msgs.msg import Imu

from imu_driver.srv import Angle
from p2p_nav_testing.harness import ClockedNodeTest

POLL_S = 0.05
WAIT_S = 10.0


class AngleTest(ClockedNodeTest):
    TEST_NODE = 'rt_angle'
    SUBJECT = 'imu_driver'

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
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

    def test_stop_in_ros_time_worst_of_20(self):
        """With the clock held, Angle answers ~timeout_s - step after the receipt of the last
        valid message and fails at ~timeout_s + step, 20 trials over five kinds of fault
        (four each); the faulty message never reaches the answer, before or after."""
        trials = int(rospy.get_param('~stop_trials', 20))
        step_ns = int(round(float(rospy.get_param('~step_s')) * 1e9))
        timeout_ns = int(round(self.timeout_s * 1e9))
        hold_s = float(rospy.get_param('~hold_wall_s', 0.1))
        poll_s = 0.005
        proxy = rospy.ServiceProxy('Angle', Angle, persistent=True)
        self.addCleanup(proxy.close)
        self.addCleanup(self.clock.run)
        self.publish(None)                          # the 20 Hz timer stays silent
        stamp_ns = [self.clock.hold()]              # header stamps: strictly increasing

        def call():
            try:
                return proxy(), None
            except rospy.ServiceException as e:
                return None, str(e)

        def valid():
            stamp_ns[0] += 1000
            m = self.make(self.q)
            m.header.stamp = rospy.Time(nsecs=stamp_ns[0])
            return m

        def fault(kind):
            if kind == 'silence':
                return None
            if kind == 'zero_quaternion':
                m = self.make((0.0, 0.0, 0.0, 0.0))
            elif kind == 'non_unit_quaternion':
                m = self.make(tuple(1.5 * c for c in self.q))
            elif kind == 'orientation_not_provided':
                m = self.make(self.q)
                m.orientation_covariance[0] = -1.0
            else:                                   # stamp_not_increasing: a 90 deg yaw
                m = self.make((math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)))
                m.header.stamp = rospy.Time(nsecs=stamp_ns[0])
                return m
            stamp_ns[0] += 1000
            m.header.stamp = rospy.Time(nsecs=stamp_ns[0])
            return m

        def until(pred, what, msg_fn=None, wait_s=5.0, once=None):
            """Poll Angle until pred(r, err): publishing msg_fn() before each call, and
            ``once`` before the first only."""
            if once is not None:
                self.pub.publish(once)
            deadline = time.monotonic() + wait_s
            while time.monotonic() < deadline:
                m = msg_fn() if msg_fn else None
                if m is not None:
                    self.pub.publish(m)
                r, err = call()
                if r is not None:
                    self.assertAlmostEqual(r.angle, self.exp[0], delta=self.tol,
                                           msg=f'{what}: a faulty message was used')
                if pred(r, err):
                    return r, err
                time.sleep(poll_s)
            self.fail(f'{what}: timed out (last answer {r}, error {err})')

        def during(kind):
            """(response, error) of Angle calls for hold_s of wall time, the fault published
            before each."""
            end = time.monotonic() + hold_s
            while time.monotonic() < end:
                m = fault(kind)
                if m is not None:
                    self.pub.publish(m)
                yield call()
                time.sleep(poll_s)

        def age_of(err):
            m = re.search(r'last valid message ([0-9.]+) s ago', err or '')
            return float(m.group(1)) if m else None

        # Prime: a receipt at a clock the node is known to have. Hold t_r, publish valid
        # messages until Angle answers, then hold t_r + 10 s in silence: the node's error
        # reports 10.000 s only once its clock is t_r + 10 and the receipt was at t_r (its
        # clock never passes the one published, so a later clock or an earlier receipt
        # would both show more).
        for attempt in range(5):
            t_r = self.clock.hold(self.clock.now_ns() + step_ns)
            until(self.ok, 'prime: answers', once=valid())
            self.clock.hold(t_r + 10 * 10**9)
            r, err = until(lambda r, e: age_of(e) is not None and age_of(e) >= 10.0,
                           'prime: stale')
            if abs(age_of(err) - 10.0) < 5e-4:
                break
        else:
            self.fail(f'prime: the node\'s receipt time never matched the clock ({err})')
        t_ns = self.clock.now_ns()                  # the node's clock, and it fails there

        kinds = ('silence', 'zero_quaternion', 'non_unit_quaternion',
                 'orientation_not_provided', 'stamp_not_increasing')
        ages = {}
        for i in range(trials):
            kind = kinds[i % len(kinds)]
            # receipt at t (the node's clock is t: it has just failed there). ONE valid
            # message: once Angle answers it has been used, and no other is in flight to
            # arrive later and revive the answer during the fault.
            until(self.ok, f'trial {i} {kind}: answers a valid message', once=valid())
            t0 = t_ns
            # the fault from now on; just inside the timeout Angle still answers
            self.clock.hold(t0 + timeout_ns - step_ns)
            for r, err in during(kind):
                self.assertIsNotNone(r, f'trial {i} {kind}: Angle failed '
                                        f'{(timeout_ns - step_ns) / 1e9:.3f} s after the last '
                                        f'valid message, inside ~timeout_s: {err}')
                self.assertAlmostEqual(r.angle, self.exp[0], delta=self.tol,
                                       msg=f'{kind}: the faulty message was used')
            # just past it, Angle fails, and keeps failing while the fault goes on
            t_ns = self.clock.hold(t0 + timeout_ns + step_ns)
            r, err = until(lambda r, e: e is not None, f'trial {i} {kind}: fails',
                           lambda: fault(kind))
            ages.setdefault(kind, []).append(age_of(err))
            self.assertAlmostEqual(age_of(err), (timeout_ns + step_ns) / 1e9, delta=5e-4,
                                   msg=f'trial {i} {kind}: {err}')
            for r, err in during(kind):
                self.assertIsNone(r, f'trial {i} {kind}: Angle answered again during the '
                                     'fault')
        print(f'IMU stop in ROS time over {trials} trials: answers at '
              f'{(timeout_ns - step_ns) / 1e9:.3f} s, fails at {(timeout_ns + step_ns) / 1e9:.3f} s '
              'after the last valid message, reported ages ' + ', '.join(
                  f'{k} {max(v):.3f} s' for k, v in ages.items()), flush=True)

if __name__ == '__main__':
    rostest.rosrun('imu_driver', 'angle', AngleTest)
