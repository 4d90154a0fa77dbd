#!/usr/bin/env python3
"""rostest: odometry_source with fake point/Angle services and published fix/vel/map_datum."""
import math
import subprocess
import threading
import time
import unittest

import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import NavSatFix, NavSatStatus
from std_msgs.msg import Bool

from imu_driver.srv import Angle, AngleResponse
from point_creator.srv import GetPoint, GetPointResponse
from p2p_nav_core.geo.geodesy import LocalFrame


class OdometrySourceTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('rt_odometry_source')
        cls.p = {k: rospy.get_param('~' + k) for k in (
            'datum_lat', 'datum_lon', 'pos_x', 'pos_y', 'angle', 'omega', 'x_e', 'y_e',
            'theta_e', 'expected_v', 'expected_omega', 'cmd_tol', 'pose_tol_m',
            'theta_tol_rad', 'wait_s', 'angle_delay_s', 'live_k2', 'live_expected_v',
            'live_expected_omega')}

    def _start_fakes(self):
        """The fake point/Angle services and the sensor publishers (once per process)."""
        p = self.p
        self.lock = threading.Lock()
        self.cmds = []                 # (wall time, (v, omega))
        self.requests = []             # GetPoint requests
        self.odom = None
        self.angle_mode = 'ok'         # ok | fail | slow
        self.fix_mode = 'ok'           # ok | nofix | silent
        lat, lon = LocalFrame(p['datum_lat'], p['datum_lon']).to_geodetic(p['pos_x'],
                                                                          p['pos_y'])
        self.lat, self.lon = lat, lon
        self.angle_srv = rospy.Service('Angle', Angle, self._on_angle)
        self.point_srv = rospy.Service('point', GetPoint, self._on_point)
        self.fix_pub = rospy.Publisher('fix', NavSatFix, queue_size=5)
        self.vel_pub = rospy.Publisher('vel', TwistStamped, queue_size=5)
        self.datum_pub = rospy.Publisher('map_datum', NavSatFix, queue_size=1, latch=True)
        self.done_pub = rospy.Publisher('track_complete', Bool, queue_size=1, latch=True)
        self.tf_buf = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buf)
        rospy.Subscriber('cmd_vel', Twist, self._on_cmd)
        rospy.Subscriber('odom', Odometry, self._on_odom)
        self.timer = rospy.Timer(rospy.Duration(0.1), self._publish_sensors)   # 10 Hz GPS
        self._wait_for(lambda: self.fix_pub.get_num_connections() > 0, 'fix subscriber')

    def _on_angle(self, _req):
        mode = self.angle_mode
        if mode == 'fail':
            raise rospy.ServiceException('IMU stale (test)')
        if mode == 'slow':
            time.sleep(self.p['angle_delay_s'])
        return AngleResponse(angle=self.p['angle'], std_dev_ang=0.01745,
                             omega=self.p['omega'], std_dev_omega=0.0698)

    def _on_point(self, req):
        with self.lock:
            self.requests.append(req)
        return GetPointResponse(x_e=self.p['x_e'], y_e=self.p['y_e'],
                                theta_e=self.p['theta_e'])

    def _on_cmd(self, msg):
        with self.lock:
            self.cmds.append((time.monotonic(), (msg.linear.x, msg.angular.z)))

    def _on_odom(self, msg):
        self.odom = msg

    def _publish_sensors(self, _ev):
        mode = self.fix_mode
        if mode == 'silent':
            return
        fix = NavSatFix()
        fix.header.stamp = rospy.get_rostime()
        fix.header.frame_id = 'gps'
        if mode == 'ok':
            fix.status.status = NavSatStatus.STATUS_GBAS_FIX
            fix.latitude, fix.longitude, fix.altitude = self.lat, self.lon, 10.0
            fix.position_covariance = [0.0004, 0, 0, 0, 0.0004, 0, 0, 0, 0.0016]
            fix.position_covariance_type = NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
        else:
            fix.status.status = NavSatStatus.STATUS_NO_FIX
            fix.latitude = fix.longitude = fix.altitude = float('nan')
        self.fix_pub.publish(fix)
        vel = TwistStamped()
        vel.header = fix.header
        self.vel_pub.publish(vel)

    def _dynparam(self, name, value):
        """``rosrun dynamic_reconfigure dynparam set /odometry_source NAME VALUE``."""
        proc = subprocess.run(['rosrun', 'dynamic_reconfigure', 'dynparam', 'set',
                               '/odometry_source', name, str(value)],
                              capture_output=True, text=True, timeout=30)
        self.assertEqual(proc.returncode, 0, proc.stdout + proc.stderr)
        return proc.stdout + proc.stderr

    def _wait_for(self, cond, what):
        deadline = time.monotonic() + self.p['wait_s']
        while time.monotonic() < deadline and not rospy.is_shutdown():
            if cond():
                return
            time.sleep(0.02)
        self.fail(f'timed out waiting for {what}')

    def _since(self, t0):
        with self.lock:
            return [c for t, c in self.cmds if t >= t0]

    def _is_expected(self, c):
        return (abs(c[0] - self.p['expected_v']) < self.p['cmd_tol']
                and abs(c[1] - self.p['expected_omega']) < self.p['cmd_tol'])

    def _expect_eq5(self, what):
        t0 = time.monotonic()
        self._wait_for(lambda: any(self._is_expected(c) for c in self._since(t0)), what)

    def _expect_zero(self, what):
        # zero arrives, and then stays zero for a while. (A cycle waiting for a timed-out
        # service lasts service_timeout_s, so only a few messages arrive per second then.)
        t0 = time.monotonic()
        self._wait_for(lambda: (0.0, 0.0) in self._since(t0), what)
        t1 = time.monotonic()
        time.sleep(1.0)
        after = self._since(t1)
        self.assertGreaterEqual(len(after), 2, f'{what}: cmd_vel went silent')
        self.assertEqual(set(after), {(0.0, 0.0)}, f'{what}: not held at zero: {after[-3:]}')

    def test_eq5_command_and_zero_cases(self):
        self._start_fakes()
        p = self.p
        # 1. fixes and services, but no map datum yet: zero
        self._wait_for(lambda: len(self._since(0)) >= 10, 'cmd_vel')
        self.assertEqual(set(self._since(0)), {(0.0, 0.0)}, 'commanded before map_datum')
        # 2. map datum -> eq. 5's command for the known state
        datum = NavSatFix()
        datum.latitude, datum.longitude = p['datum_lat'], p['datum_lon']
        self.datum_pub.publish(datum)
        self._expect_eq5("eq. 5's command")
        time.sleep(0.5)
        with self.lock:
            req = self.requests[-1]
        self.assertAlmostEqual(req.x, p['pos_x'], delta=p['pose_tol_m'])
        self.assertAlmostEqual(req.y, p['pos_y'], delta=p['pose_tol_m'])
        self.assertAlmostEqual(req.theta, p['angle'], delta=p['theta_tol_rad'])
        odom = self.odom
        self.assertIsNotNone(odom, 'no odom')
        self.assertEqual((odom.header.frame_id, odom.child_frame_id), ('map', 'base_link'))
        self.assertAlmostEqual(odom.pose.pose.position.x, p['pos_x'], delta=p['pose_tol_m'])
        self.assertAlmostEqual(odom.pose.pose.position.y, p['pos_y'], delta=p['pose_tol_m'])
        yaw = 2 * math.atan2(odom.pose.pose.orientation.z, odom.pose.pose.orientation.w)
        self.assertAlmostEqual(yaw, p['angle'], delta=p['theta_tol_rad'])
        tf = self.tf_buf.lookup_transform('map', 'base_link', rospy.Time(0),
                                          rospy.Duration(2.0))
        self.assertAlmostEqual(tf.transform.translation.x, p['pos_x'], delta=p['pose_tol_m'])

        # 3. NO_FIX (status -1, NaN) -> zero; back -> command again
        self.fix_mode = 'nofix'
        self._expect_zero('zero on NO_FIX')
        self.fix_mode = 'ok'
        self._expect_eq5('command after the fix came back')
        # 4. fixes stop -> zero after fix_timeout_s
        self.fix_mode = 'silent'
        self._expect_zero('zero on a stale fix')
        self.fix_mode = 'ok'
        self._expect_eq5('command after the fix resumed')
        # 5. Angle fails -> zero
        self.angle_mode = 'fail'
        self._expect_zero('zero when Angle fails')
        self.angle_mode = 'ok'
        self._expect_eq5('command after Angle recovered')
        # 6. Angle too slow (> service_timeout_s) -> zero
        self.angle_mode = 'slow'
        self._expect_zero('zero when Angle times out')
        self.angle_mode = 'ok'
        self._expect_eq5('command after Angle answers in time again')
        # 7. gains changed live with dynamic_reconfigure, as a user does: k2 0.12 -> 0.3,
        # the new eq. 5 turn within 2 cycles of dynparam returning
        self._dynparam('k2', p['live_k2'])
        t_set = time.monotonic()
        self._wait_for(lambda: len(self._since(t_set)) >= 3, 'commands after the change')
        after = self._since(t_set)
        new = [k for k, c in enumerate(after)
               if abs(c[0] - p['live_expected_v']) < p['cmd_tol']
               and abs(c[1] - p['live_expected_omega']) < p['cmd_tol']]
        self.assertTrue(new and new[0] <= 1, f'the new k2 is not in the 2 commands after '
                                             f'the change: {after[:4]}')
        print(f'MEASURED k2 {p["live_k2"]:g} live: the new turn {after[new[0]][1]:.6f} rad/s '
              f'in command {new[0] + 1} after dynparam returned', flush=True)
        # out of its range: refused, k2 keeps its value, and so does the command
        out = self._dynparam('k2', -1.0)
        self.assertAlmostEqual(rospy.get_param('/odometry_source/k2'), p['live_k2'])
        time.sleep(0.5)
        v, w = self._since(time.monotonic() - 0.3)[-1]
        self.assertAlmostEqual(v, p['live_expected_v'], delta=p['cmd_tol'], msg=out)
        self.assertAlmostEqual(w, p['live_expected_omega'], delta=p['cmd_tol'], msg=out)
        # 8. track complete -> zero
        self.done_pub.publish(Bool(True))
        self._expect_zero('zero when the track is complete')

    def test_bad_parameters_exit_non_zero(self):
        """The real node, started with one bad parameter, refuses to start and names it."""
        for k, case in enumerate(rospy.get_param('~bad_params')):
            name, value, words = case['param'], case['value'], case['expect']
            proc = subprocess.run(['rosrun', 'odometry_source', 'odometry_source',
                                   f'__name:=odom_bad_{k}', f'_{name}:={value}'],
                                  capture_output=True, text=True, timeout=30)
            out = proc.stdout + proc.stderr
            self.assertEqual(proc.returncode, 2, f'~{name}:={value}: exit {proc.returncode}: '
                                                 f'{out}')
            self.assertIn(words, out, f'~{name}:={value}: message does not name it')


if __name__ == '__main__':
    rostest.rosrun('odometry_source', 'odometry_source_smc', OdometrySourceTest)
