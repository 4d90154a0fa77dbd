#!/usr/bin/env python3
"""Checker of sim_diagnostics.test: a fault's diagnostic status reaches its level within
max_to_level_s of the fault (ROS time) and is OK again within max_to_ok_s of its end."""
import os
import signal
import sys
import threading
import time
import unittest
import xmlrpc.client

import rosgraph
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from std_msgs.msg import Bool, String

from p2p_nav_testing.sim_check import SimRecorder, param

PKG = 'p2p_nav'
OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR
RESULTS = []


class SimDiagnostics(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('sim_diagnostics')
        cls.rec = SimRecorder()
        cls.lock = threading.Lock()
        cls.log = []                # (ROS time s, name, level, message), in arrival order
        rospy.Subscriber('/diagnostics', DiagnosticArray, cls._on_diag, queue_size=100)
        cls.fault_pub = rospy.Publisher('sim_fault', String, queue_size=5)
        cls.stop_pub = rospy.Publisher('stop_topic', Bool, queue_size=5, latch=True)
        wall = float(param('wall_timeout_s'))
        cls.started = cls.rec.wait_for(lambda: any(abs(s[3]) > 0.05 for s in cls.rec.truth),
                                       wall)

    @classmethod
    def tearDownClass(cls):
        for line in RESULTS:
            print('MEASURED ' + line, flush=True)

    @classmethod
    def _on_diag(cls, msg):
        t = rospy.get_rostime().to_sec()
        with cls.lock:
            for s in msg.status:
                cls.log.append((t, s.name, s.level, s.message))

    def _sim_sleep(self, s):
        t_end = rospy.get_rostime().to_sec() + s
        while rospy.get_rostime().to_sec() < t_end and not rospy.is_shutdown():
            time.sleep(0.01)

    def _first(self, name, levels, t0, limit_s):
        """ROS time of the first status ``name`` with a level in ``levels`` received after
        ``t0``, waiting up to ``limit_s`` + 3 s of wall time; None if none came."""
        deadline = time.monotonic() + limit_s + 3.0
        while time.monotonic() < deadline:
            with self.lock:
                hit = [e for e in self.log if e[0] >= t0 and e[1] == name and e[2] in levels]
            if hit:
                return hit[0]
            time.sleep(0.02)
        return None

    def _case(self, what, name, level, start, end):
        self.assertTrue(self.started, 'the robot never drove')
        self._sim_sleep(float(param('drive_before_s')))
        with self.lock:
            before = [e for e in self.log if e[1] == name][-1:]
        self.assertTrue(before and before[0][2] == OK, f'{name} not OK before {what}: {before}')
        t0 = rospy.get_rostime().to_sec()
        start()
        hit = self._first(name, (level,), t0, float(param('max_to_level_s')))
        self._sim_sleep(max(0.0, float(param('fault_s')) - (rospy.get_rostime().to_sec() - t0)))
        t1 = rospy.get_rostime().to_sec()
        end()
        back = self._first(name, (OK,), t1, float(param('max_to_ok_s')))
        self.assertIsNotNone(hit, f'{what}: {name} never reached level {level}')
        self.assertIsNotNone(back, f'{what}: {name} never came back to OK')
        RESULTS.append(f'{what}: {name} level {hit[2]} ({hit[3]!r}) {hit[0] - t0:.2f} s after '
                       f'the fault, OK {back[0] - t1:.2f} s after its end')
        self.assertLessEqual(hit[0] - t0, float(param('max_to_level_s')), hit)
        self.assertLessEqual(back[0] - t1, float(param('max_to_ok_s')), back)

    def _fault(self, kind):
        d = float(param('fault_s'))
        return lambda: self.fault_pub.publish(String(data=f'{{type: {kind}, duration_s: {d}}}'))

    def test_1_gps_fix_loss(self):
        self._case('GPS fix loss', 'reach_rs_driver: GPS fix', ERROR, self._fault('no_fix'),
                   lambda: None)

    def test_2_rtk_float(self):
        self._case('RTK float', 'reach_rs_driver: GPS fix', WARN, self._fault('float'),
                   lambda: None)

    def test_3_imu_silence(self):
        self._case('IMU silence', 'imu_driver: IMU', ERROR, self._fault('silence'),
                   lambda: None)

    def test_4_cmd_vel_timeout(self):
        master = rosgraph.Master('/sim_diagnostics')
        uri = master.lookupNode(rospy.resolve_name('odometry_source'))
        pid = xmlrpc.client.ServerProxy(uri).getPid('/sim_diagnostics')[2]
        try:
            self._case('cmd_vel timeout', 'drive_controller: command', ERROR,
                       lambda: os.kill(pid, signal.SIGSTOP), lambda: os.kill(pid, signal.SIGCONT))
        finally:
            os.kill(pid, signal.SIGCONT)

    def test_5_stop_latch(self):
        self._case('stop latch', 'drive_controller: command', ERROR,
                   lambda: self.stop_pub.publish(Bool(True)),
                   lambda: self.stop_pub.publish(Bool(False)))


if __name__ == '__main__':
    rostest.rosrun(PKG, 'sim_diagnostics', SimDiagnostics, sys.argv)
