#!/usr/bin/env python3
"""rostest of launch/record.launch: nothing lost, clean close, parameters beside the bag.

The test starts `roslaunch p2p_nav record.launch ...` itself (on the rostest master), so
that it can end it the way a user does: SIGINT to roslaunch, which shuts its nodes down
with SIGINT. It publishes a known number of messages on some recorded topics (and on one
topic that must NOT be recorded), then checks the bags: every message there, exactly once,
split into several files, indexed, no .bag.active, the params YAML next to them.
"""
import glob
import os
import re
import shutil
import signal
import subprocess
import tempfile
import time
import unittest

import rosbag
import rosgraph
import rospy
import rostest
import yaml
from geometry_msgs.msg import TransformStamped, Twist
from nav_msgs.msg import Odometry
from sensor_msgs.msg import NavSatFix
from std_msgs.msg import Bool, String
from tf2_msgs.msg import TFMessage

PKG = 'p2p_nav'


class RecordRunTest(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        rospy.init_node('record_test')     # (rostest names it after test-name)
        cls.rate_hz = float(rospy.get_param('~rate_hz', 20.0))
        cls.publish_s = float(rospy.get_param('~publish_s', 7.0))
        cls.split_s = float(rospy.get_param('~split_duration_s', 3.0))
        cls.track = rospy.get_param('~track', '/somewhere/test_track.csv')
        cls.tmp = tempfile.mkdtemp(prefix='p2p_record_test_')
        cls.pubs = {
            'fix': rospy.Publisher('fix', NavSatFix, queue_size=100),
            'odom': rospy.Publisher('odom', Odometry, queue_size=100),
            'cmd_vel': rospy.Publisher('cmd_vel', Twist, queue_size=100),
            'ground_truth': rospy.Publisher('ground_truth', Odometry, queue_size=100),
            '/tf': rospy.Publisher('/tf', TFMessage, queue_size=100),
            'chatter': rospy.Publisher('chatter', String, queue_size=100),   # not recorded
        }
        # latched, published once: every recording gets each exactly once, on connecting
        cls.latched = {
            'map_datum': rospy.Publisher('map_datum', NavSatFix, queue_size=1, latch=True),
            'track_complete': rospy.Publisher('track_complete', Bool, queue_size=1,
                                              latch=True),
        }
        cls.latched['map_datum'].publish(NavSatFix(latitude=50.98, longitude=3.77))
        cls.latched['track_complete'].publish(Bool(False))

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    # -- helpers -----------------------------------------------------------------------
    def _launch(self, bag_dir, sim, split_s):
        args = ['roslaunch', PKG, 'record.launch', f'bag_dir:={bag_dir}',
                f'track:={self.track}', f'sim:={str(sim).lower()}',
                f'split_duration_s:={split_s:g}']
        # rostest hands its master to test nodes as a __master remapping, not in the env
        env = dict(os.environ, ROS_MASTER_URI=rosgraph.get_master_uri())
        log = open(os.path.join(self.tmp, f'roslaunch_{"sim" if sim else "robot"}.log'), 'w')
        return subprocess.Popen(args, start_new_session=True, stdout=log,
                                stderr=subprocess.STDOUT, env=env)

    def _wait_subscribed(self, names, proc, timeout_s=40.0):
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            self.assertIsNone(proc.poll(), 'roslaunch record.launch exited early')
            if all(self.pubs[n].get_num_connections() > 0 for n in names):
                return
            time.sleep(0.1)
        self.fail(f'the recorder did not subscribe to {names} within {timeout_s} s; '
                  f'roslaunch said:\n{self._log_text()}')

    def _log_text(self):
        text = ''
        for p in sorted(glob.glob(os.path.join(self.tmp, 'roslaunch_*.log'))):
            with open(p, errors='replace') as f:
                text += f.read()[-3000:]
        return text

    def _publish(self, names, n):
        rate = rospy.Rate(self.rate_hz)
        for i in range(n):
            now = rospy.get_rostime()
            for name in names:
                self.pubs[name].publish(self._msg(name, i, now))
            rate.sleep()

    @staticmethod
    def _msg(name, i, now):
        if name == 'fix':
            m = NavSatFix()
            m.header.stamp = now
            m.latitude, m.longitude = 50.98 + 1e-6 * i, 3.77
            return m
        if name in ('odom', 'ground_truth'):
            m = Odometry()
            m.header.stamp, m.header.frame_id = now, 'map'
            m.pose.pose.position.x = 0.01 * i
            m.pose.pose.orientation.w = 1.0
            return m
        if name == 'cmd_vel':
            m = Twist()
            m.linear.x = 0.001 * i
            return m
        if name == '/tf':
            t = TransformStamped()
            t.header.stamp, t.header.frame_id, t.child_frame_id = now, 'map', 'base_link'
            t.transform.rotation.w = 1.0
            return TFMessage([t])
        return String(f'chatter {i}')

    def _stop(self, proc):
        proc.send_signal(signal.SIGINT)          # what Ctrl-C / the end of a launch does
        try:
            rc = proc.wait(timeout=40)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            self.fail('roslaunch did not shut down within 40 s of SIGINT')
        return rc

    @staticmethod
    def _counts(bags):
        counts = {}
        for path in bags:
            with rosbag.Bag(path) as b:              # raises on an unindexed bag
                for topic, info in b.get_type_and_topic_info().topics.items():
                    counts[topic] = counts.get(topic, 0) + info.message_count
        return counts

    def _record(self, sim, split_s, n_msgs, names, recorded):
        bag_dir = os.path.join(self.tmp, 'sim' if sim else 'robot')
        proc = self._launch(bag_dir, sim, split_s)
        try:
            self._wait_subscribed(recorded, proc)
            self._publish(names, n_msgs)
            time.sleep(1.0)                          # the last messages in flight
        finally:
            rc = self._stop(proc)
        return bag_dir, rc

    # -- tests -------------------------------------------------------------------------
    def test_sim_recording_is_complete_split_and_closed(self):
        n = int(round(self.publish_s * self.rate_hz))
        names = ['fix', 'odom', 'cmd_vel', 'ground_truth', '/tf', 'chatter']
        bag_dir, rc = self._record(True, self.split_s, n, names, names[:-1])
        self.assertEqual(rc, 0, 'roslaunch exited with an error')
        self.assertEqual(glob.glob(os.path.join(bag_dir, '*.active')), [],
                         'a .bag.active was left behind')
        bags = sorted(glob.glob(os.path.join(bag_dir, '*.bag')),
                      key=lambda p: int(re.search(r'_(\d+)\.bag$', p).group(1)))
        # ~9 s recorded, a new file every 3 s: several files, all named after date and track
        self.assertGreaterEqual(len(bags), 2, bags)
        for p in bags:
            self.assertRegex(os.path.basename(p),
                             r'^\d{4}-\d\d-\d\d-\d\d-\d\d-\d\d_test_track_\d+\.bag$')
        counts = self._counts(bags)
        for topic in ('/fix', '/odom', '/cmd_vel', '/ground_truth', '/tf'):
            self.assertEqual(counts.get(topic, 0), n, f'{topic}: {counts.get(topic, 0)} of {n}')
        self.assertEqual(counts.get('/map_datum'), 1)        # latched: once, not per file
        self.assertEqual(counts.get('/track_complete'), 1)
        self.assertNotIn('/chatter', counts, 'recorded a topic outside the list (-a?)')
        prefix = re.sub(r'_\d+\.bag$', '', bags[0])
        params_file = prefix + '_params.yaml'
        self.assertTrue(os.path.isfile(params_file), params_file)
        with open(params_file) as f:
            params = yaml.safe_load(f)
        self.assertEqual(params['record_test_marker']['k1'], 0.6)     # set in the .test
        self.assertEqual(params['record_run']['track'], self.track)
        self.assertIs(params['record_run']['sim'], True)

    def test_robot_recording_without_ground_truth_in_one_file(self):
        n = int(round(2.0 * self.rate_hz))
        # ground_truth is published but must not be recorded outside the sim
        bag_dir, rc = self._record(False, 0, n, ['fix', 'odom', 'ground_truth'],
                                   ['fix', 'odom'])
        self.assertEqual(rc, 0)
        bags = glob.glob(os.path.join(bag_dir, '*.bag'))
        self.assertEqual(len(bags), 1, bags)
        self.assertTrue(bags[0].endswith('_test_track.bag'), bags[0])
        self.assertEqual(glob.glob(os.path.join(bag_dir, '*.active')), [])
        counts = self._counts(bags)
        self.assertEqual(counts.get('/fix'), n)
        self.assertEqual(counts.get('/odom'), n)
        self.assertNotIn('/ground_truth', counts)
        self.assertEqual(self.pubs['ground_truth'].get_num_connections(), 0)
        self.assertTrue(os.path.isfile(bags[0][:-len('.bag')] + '_params.yaml'))


if __name__ == '__main__':
    rostest.rosrun(PKG, 'record_run', RecordRunTest)
