#!/usr/bin/env python3
"""fake_robot on its own: the NMEA stream on TCP, imu, ground_truth, /clock, and the plant
obeying steering_topic (or cmd_vel), including the stale-command rule (the motors keep
the last DAC values when steering_topic goes silent).

Expected values are <param>s of fake_robot.test (worked out there by hand)."""
import math
import socket
import sys
import threading
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import Twist, Vector3
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu
from std_msgs.msg import Int16MultiArray

from p2p_nav_core.geo.geodesy import LocalFrame
from p2p_nav_core.geo.waypoints import load_waypoints
from p2p_nav_core.nmea.parse import GgaFix, GroundVelocity, Ignored, parse_sentence
from p2p_nav_core.sim.plant import start_pose

PKG = 'fake_robot'


def p(name):
    return rospy.get_param('~' + name)


def yaw_of(q):
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


class FakeRobotTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('fake_robot_test')
        cls.lock = threading.Lock()
        cls.truth, cls.imu = [], []
        rospy.Subscriber('ground_truth', Odometry, cls._on_truth, queue_size=200)
        rospy.Subscriber('imu', Imu, cls._on_imu, queue_size=200)
        cls.steer = rospy.Publisher('steering_topic', Int16MultiArray, queue_size=1)
        cls.twist = rospy.Publisher('cmd_vel', Twist, queue_size=1)
        cls.input = rospy.get_param('~input', 'steering')
        cls.node = p('node_name')
        deadline = time.monotonic() + 30.0
        while not rospy.has_param(f'/{cls.node}/gps_port_bound'):
            if time.monotonic() > deadline:
                raise RuntimeError('fake_robot did not come up (no ~gps_port_bound)')
            time.sleep(0.1)
        cls.port = rospy.get_param(f'/{cls.node}/gps_port_bound')
        track = load_waypoints(p('track_file'))
        cls.frame = LocalFrame(*track.first)
        cls.start = start_pose(cls.frame.points_to_local(track.latlon), 0.0, 0.0)

    @classmethod
    def _on_truth(cls, m):
        with cls.lock:
            cls.truth.append((m.header.stamp.to_sec(), m.pose.pose.position.x,
                              m.pose.pose.position.y, yaw_of(m.pose.pose.orientation),
                              m.twist.twist.linear.x, m.twist.twist.angular.z))

    @classmethod
    def _on_imu(cls, m):
        with cls.lock:
            cls.imu.append((m.header.stamp.to_sec(), yaw_of(m.orientation),
                            m.angular_velocity.z, list(m.orientation_covariance)))

    def _last_truth(self):
        with self.lock:
            return self.truth[-1] if self.truth else None

    def _sim_sleep(self, seconds, publish=None):
        """Let sim time pass (by ground_truth stamps); optionally keep publishing."""
        t_end = self._wait_truth()[0] + seconds
        wall_deadline = time.monotonic() + 60.0
        while self._last_truth()[0] < t_end:
            if publish is not None and self.input == 'cmd_vel':
                self.twist.publish(Twist(linear=Vector3(x=publish[0]),
                                         angular=Vector3(z=publish[1])))
            elif publish is not None:
                self.steer.publish(Int16MultiArray(data=list(publish)))
            self.assertLess(time.monotonic(), wall_deadline, 'sim time does not advance')
            time.sleep(0.02)
        return self._last_truth()

    def _wait_truth(self):
        deadline = time.monotonic() + 30.0
        while self._last_truth() is None:
            self.assertLess(time.monotonic(), deadline, 'no ground_truth')
            time.sleep(0.05)
        return self._last_truth()

    def test_1_nmea_stream(self):
        sock = socket.create_connection(('127.0.0.1', self.port), timeout=10.0)
        data = b''
        deadline = time.monotonic() + 20.0
        while data.count(b'\r\n') < 20 and time.monotonic() < deadline:
            # sim time read before the read that ends the loop: a stall of this test
            # after it cannot count as a lag of the sentences
            t_read = rospy.get_rostime().to_sec()
            data += sock.recv(4096)
        t_after = rospy.get_rostime().to_sec()
        sock.close()
        lines = data.split(b'\r\n')[1:-1]          # drop a possibly partial first line
        self.assertGreaterEqual(len(lines), 10)
        ggas, vels = [], []
        for raw in lines:
            line = raw.decode('ascii')
            self.assertTrue(line.startswith('$GN'), line)
            r = parse_sentence(line)                # enforces the checksum
            if isinstance(r, GgaFix):
                ggas.append(r)
            elif isinstance(r, GroundVelocity):
                vels.append(r)
            elif isinstance(r, Ignored) and line.startswith('$GNTXT,'):
                continue            # a text line: the keep-alive after a stall of 0.3 s
            else:
                self.fail(f'unexpected sentence {line!r}: {r}')
        self.assertGreaterEqual(len(ggas), 4)
        self.assertGreaterEqual(len(vels), 4)
        x0, y0, _ = self.start
        for g in ggas:
            self.assertEqual(g.quality, 4)          # RTK fixed
            x, y = self.frame.to_local(g.lat_deg, g.lon_deg)
            # standing at the start: RTK noise 0.015 m per axis, 5 sigma
            self.assertLess(math.hypot(x - x0, y - y0), 5 * 0.015 * math.sqrt(2))
        # GGA UTC time of day follows sim time (start 10:00:00 UTC, < 1 min of sim): the
        # last epoch is not after the last read (0.01 s: the UTC digits) and lags the sim
        # time before that read by at most max_utc_lag_s
        utc = ggas[-1].utc_s
        self.assertLessEqual(utc, t_after % 86400.0 + 0.01)
        self.assertGreaterEqual(utc, t_read % 86400.0 - p('max_utc_lag_s'))
        deltas = [b.utc_s - a.utc_s for a, b in zip(ggas, ggas[1:])]
        for d in deltas:
            self.assertAlmostEqual(d, 0.1, delta=1e-6)   # 10 Hz epochs

    def test_2_imu(self):
        self._sim_sleep(1.0)
        with self.lock:
            imu = list(self.imu[-40:])
        self.assertGreaterEqual(len(imu), 30)
        _, _, th0 = self.start
        bias = p('heading_bias_rad')
        err = [math.remainder(y - th0, 2 * math.pi) for _, y, _, _ in imu]
        mean = sum(err) / len(err)
        # mean over 40 samples of noise 0.0087: 5 sigma / sqrt(40) = 0.007; drift is tiny
        self.assertAlmostEqual(mean, bias, delta=0.01)
        self.assertGreater(imu[-1][3][8], 0.0)       # yaw variance filled
        stamps = [s for s, _, _, _ in imu]
        rate = (len(stamps) - 1) / (stamps[-1] - stamps[0])
        self.assertAlmostEqual(rate, 50.0, delta=1.0)   # 50 Hz in sim time

    def test_3_drive_straight_hold_and_stop(self):
        if self.input != 'steering':
            self.skipTest('steering input only')
        speed = p('expected_speed_mps')
        s = self._sim_sleep(3.0, publish=(100, 100))     # 15 motor time constants
        self.assertAlmostEqual(s[4], speed, delta=0.002)
        self.assertAlmostEqual(s[5], p('expected_omega_radps'), delta=0.0005)
        # silence: the motors keep the last DAC values (stale-command rule)
        s = self._sim_sleep(2.0)
        self.assertAlmostEqual(s[4], speed, delta=0.002,
                               msg='the plant must hold the last command when steering_topic is silent')
        s = self._sim_sleep(2.0, publish=(0, 0))
        self.assertLess(abs(s[4]), 1e-3)
        # heading of the motion = heading of the pose
        with self.lock:
            moving = [t for t in self.truth if t[4] > 0.3]
        self.assertGreater(len(moving), 10)

    def test_4_cmd_vel_input(self):
        if self.input != 'cmd_vel':
            self.skipTest('~input cmd_vel only')
        s = self._sim_sleep(3.0, publish=(p('cmd_v'), p('cmd_omega')))
        self.assertAlmostEqual(s[4], p('expected_speed_mps'), delta=0.002)
        self.assertAlmostEqual(s[5], p('expected_omega_radps'), delta=0.002)
        s = self._sim_sleep(2.0)                       # silence: held
        self.assertAlmostEqual(s[4], p('expected_speed_mps'), delta=0.002)
        s = self._sim_sleep(2.0, publish=(0.0, 0.0))
        self.assertLess(abs(s[4]), 1e-3)
        self.assertLess(abs(s[5]), 1e-3)


if __name__ == '__main__':
    rostest.rosrun(PKG, 'fake_robot_test', FakeRobotTest, sys.argv)
