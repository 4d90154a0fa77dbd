#!/usr/bin/env python3
"""rostest: drive_controller cmd_vel -> DAC pair, timeout, stop latch, non-finite command."""
import threading
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import Twist
from std_msgs.msg import Bool, Int16MultiArray


class DriveControllerTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('rt_drive_controller')
        cls.p = {k: rospy.get_param('~' + k) for k in (
            'cmd_v', 'cmd_omega', 'expected_left', 'expected_right', 'cap_v',
            'expected_cap', 'cmd_timeout_s', 'wait_s')}

    def setUp(self):
        self.lock = threading.Lock()
        self.msgs = []                    # (receipt wall time, (left, right))
        self.cmd = None                   # Twist to keep publishing, or None
        self.cmd_pub = rospy.Publisher('cmd_vel', Twist, queue_size=1)
        self.stop_pub = rospy.Publisher('stop_topic', Bool, queue_size=1, latch=True)
        self.sub = rospy.Subscriber('steering_topic', Int16MultiArray, self._on_steer)
        self.timer = rospy.Timer(rospy.Duration(0.05), self._tick)
        self._wait_for(lambda: self.sub.get_num_connections() > 0
                       and self.cmd_pub.get_num_connections() > 0, 'connections')
        self.stop_pub.publish(Bool(False))

    def tearDown(self):
        self.timer.shutdown()
        self.sub.unregister()

    def _on_steer(self, msg):
        with self.lock:
            self.msgs.append((time.monotonic(), tuple(msg.data)))

    def _tick(self, _ev):
        cmd = self.cmd
        if cmd is not None:
            self.cmd_pub.publish(cmd)

    def _wait_for(self, cond, what):
        deadline = time.monotonic() + self.p['wait_s']
        while time.monotonic() < deadline and not rospy.is_shutdown():
            if cond():
                return
            time.sleep(0.02)
        self.fail(f'timed out waiting for {what}')

    def _latest(self):
        with self.lock:
            return self.msgs[-1][1] if self.msgs else None

    def _since(self, t0):
        with self.lock:
            return [m for t, m in self.msgs if t >= t0]

    @staticmethod
    def _twist(v, w):
        t = Twist()
        t.linear.x = v
        t.angular.z = w
        return t

    def _expect(self, pair, what):
        self._wait_for(lambda: self._latest() == pair, f'{what}: {pair} (last {self._latest()})')

    def test_command_timeout_stop_latch(self):
        p = self.p
        expected = (p['expected_left'], p['expected_right'])
        # zero before any command
        self._expect((0, 0), 'zero before any cmd_vel')
        # the command -> the DAC pair
        self.cmd = self._twist(p['cmd_v'], p['cmd_omega'])
        self._expect(expected, 'DAC pair of the command')
        # capped
        self.cmd = self._twist(p['cap_v'], 0.0)
        self._expect((p['expected_cap'], p['expected_cap']), 'capped DAC pair')
        # silence -> zero after the timeout, and it stays zero
        self.cmd = self._twist(p['cmd_v'], p['cmd_omega'])
        self._expect(expected, 'DAC pair again')
        self.cmd = None
        t_silent = time.monotonic()
        self._expect((0, 0), 'zero after cmd_timeout_s')
        self.assertGreater(time.monotonic() - t_silent, 0.5 * p['cmd_timeout_s'],
                           'zeroed long before the timeout')
        time.sleep(0.5)
        self.assertEqual(set(self._since(time.monotonic() - 0.4)), {(0, 0)})

        # stop_topic true latches zero while commands keep coming
        self.cmd = self._twist(p['cmd_v'], p['cmd_omega'])
        self._expect(expected, 'DAC pair before stop')
        self.stop_pub.publish(Bool(True))
        self._expect((0, 0), 'zero on stop_topic')
        t_stop = time.monotonic()
        time.sleep(1.5)                          # > cmd_timeout_s, commands still flowing
        after = self._since(t_stop)
        self.assertTrue(len(after) >= 5, 'steering_topic went silent')
        self.assertEqual(set(after), {(0, 0)}, 'stop latch released without stop false')
        self.stop_pub.publish(Bool(False))
        self._expect(expected, 'DAC pair after releasing stop')

        # a non-finite command -> zero
        self.cmd = self._twist(float('nan'), 0.0)
        self._expect((0, 0), 'zero on a NaN command')
        self.cmd = None


if __name__ == '__main__':
    rostest.rosrun('drive_controller', 'drive_controller_dac', DriveControllerTest)
