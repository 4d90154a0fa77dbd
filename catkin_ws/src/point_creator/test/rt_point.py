#!/usr/bin/env python3
"""rostest: point_creator's reference_path, map_datum, point service (hand-computed errors,
advance after d_switch, end of track) and track_complete; and that the node refuses a bad
waypoint file or parameter with a message naming it and a non-zero exit."""
import os
import subprocess
import tempfile
import threading
import unittest

import rospy
import rostest
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Path
from sensor_msgs.msg import NavSatFix
from std_msgs.msg import Bool

from point_creator.srv import GetPoint

WAIT_S = 15.0
POLL_S = 0.05


class PointTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('rt_point')
        cls.tol_m = float(rospy.get_param('~tolerance_m'))
        cls.tol_rad = float(rospy.get_param('~tolerance_rad'))
        cls.lock = threading.Lock()
        cls.latest = {}
        for topic, typ in (('reference_path', Path), ('map_datum', NavSatFix),
                           ('track_complete', Bool), ('target_point', PointStamped)):
            rospy.Subscriber(topic, typ, cls._store, callback_args=topic)
        rospy.wait_for_service('point', timeout=30.0)
        cls.point = rospy.ServiceProxy('point', GetPoint)

    @classmethod
    def _store(cls, msg, topic):
        with cls.lock:
            cls.latest[topic] = msg

    def wait_for(self, topic, pred=lambda m: True):
        deadline = rospy.get_rostime() + rospy.Duration(WAIT_S)
        while rospy.get_rostime() < deadline:
            with self.lock:
                msg = self.latest.get(topic)
            if msg is not None and pred(msg):
                return msg
            rospy.sleep(POLL_S)
        with self.lock:
            msg = self.latest.get(topic)
        self.fail(f'{topic}: no matching message within {WAIT_S} s (last: {msg})')

    def near(self, a, b, tol):
        return all(abs(x - y) <= tol for x, y in zip(a, b))

    def test_1_latched_topics(self):
        path = self.wait_for('reference_path')
        self.assertEqual(len(path.poses), rospy.get_param('~expected_poses'))
        self.assertEqual(path.header.frame_id, rospy.get_param('~expected_frame'))
        first = path.poses[0].pose.position
        self.assertTrue(self.near((first.x, first.y), rospy.get_param('~expected_first_pose'),
                                  self.tol_m), f'first pose {first}')
        datum = self.wait_for('map_datum')
        lat, lon = rospy.get_param('~expected_datum')
        self.assertAlmostEqual(datum.latitude, lat, delta=1e-9)
        self.assertAlmostEqual(datum.longitude, lon, delta=1e-9)
        self.assertEqual(datum.status.status, 0)        # STATUS_FIX
        # latched and false before the end of the track
        self.assertFalse(self.wait_for('track_complete').data)

    def test_2_calls(self):
        for n, call in enumerate(rospy.get_param('~calls'), start=1):
            x, y, theta = (float(v) for v in call['pose'])
            what = f'call {n} pose ({x}, {y}, {theta})'
            if 'fail' in call:
                with self.assertRaises(rospy.ServiceException, msg=what) as cm:
                    self.point(x, y, theta)
                self.assertIn(call['fail'], str(cm.exception), what)
            else:
                r = self.point(x, y, theta)
                got = (r.x_e, r.y_e, r.theta_e)
                ex = call['expect']
                self.assertAlmostEqual(got[0], ex[0], delta=self.tol_m, msg=f'{what}: x_e {got}')
                self.assertAlmostEqual(got[1], ex[1], delta=self.tol_m, msg=f'{what}: y_e {got}')
                self.assertAlmostEqual(got[2], ex[2], delta=self.tol_rad,
                                       msg=f'{what}: theta_e {got}')
                tgt = call['target']
                self.wait_for('target_point',
                              lambda m: self.near((m.point.x, m.point.y), tgt, self.tol_m))
            if call.get('complete'):
                self.wait_for('track_complete', lambda m: m.data)
            else:
                with self.lock:
                    done = self.latest.get('track_complete')
                self.assertFalse(done is not None and done.data, f'{what}: complete too early')

    def run_bad_node(self, name, *args):
        p = subprocess.run(['rosrun', 'point_creator', 'point_creator', f'__name:={name}',
                            *args], capture_output=True, text=True, timeout=30)
        return p.returncode, p.stdout + p.stderr

    def test_3_bad_inputs_exit_non_zero(self):
        if not rospy.get_param('~check_bad_inputs', False):
            return
        with tempfile.TemporaryDirectory() as d:
            bad = os.path.join(d, 'bad.waypoint')
            with open(bad, 'w') as f:
                f.write('51.0 3.7\n50.98248481905635-3.7779334581744775\n')
            rc, out = self.run_bad_node('pc_bad_file', f'_waypoint_file:={bad}')
            self.assertNotEqual(rc, 0, out)
            self.assertIn(f'{bad}:2:', out)
            self.assertIn('glued', out)
        rc, out = self.run_bad_node('pc_no_file')
        self.assertNotEqual(rc, 0, out)
        self.assertIn('~waypoint_file is required', out)
        fixture = rospy.get_param('~waypoint_fixture')
        rc, out = self.run_bad_node('pc_bad_arrlength', f'_waypoint_file:={fixture}',
                                    '_arrlength:=0')
        self.assertNotEqual(rc, 0, out)
        self.assertIn('~arrlength', out)


if __name__ == '__main__':
    rostest.rosrun('point_creator', 'point', PointTest)
