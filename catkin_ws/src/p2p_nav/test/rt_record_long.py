#!/usr/bin/env python3
"""rostest: a 10-minute (sim time) recording with launch/record.launch loses nothing.

The test is the sim: it publishes /clock (0.01 s steps paced at ~speedup x wall time) and
the recorded topics at the sim's rates, stamped with sim time; record.launch splits the bag
every 300 s of sim time. After SIGINT (Ctrl-C) every published message must be in the
bags exactly once, no .bag.active may be left, and every file must open (indexed).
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
from geometry_msgs.msg import TransformStamped, Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import NavSatFix
from tf2_msgs.msg import TFMessage

PKG = 'p2p_nav'
STEP_NS = 10_000_000                      # 0.01 s of sim time per /clock message
T0_S = 1535018400                         # sim time starts here (as fake_robot's)
# topic -> (every how many steps, message factory)
RATES = {'fix': 10, 'odom': 5, 'cmd_vel': 5, '/tf': 5, 'ground_truth': 2}


def _msg(name, i, now):
    if name == 'fix':
        m = NavSatFix()
        m.header.stamp = now
        m.latitude, m.longitude = 50.98 + 1e-7 * i, 3.77
        return m
    if name in ('odom', 'ground_truth'):
        m = Odometry()
        m.header.stamp, m.header.frame_id = now, 'map'
        m.pose.pose.position.x = 0.001 * i
        m.pose.pose.orientation.w = 1.0
        return m
    if name == 'cmd_vel':
        m = Twist()
        m.linear.x = 1e-5 * i
        return m
    t = TransformStamped()
    t.header.stamp, t.header.frame_id, t.child_frame_id = now, 'map', 'base_link'
    t.transform.rotation.w = 1.0
    return TFMessage([t])


class RecordLongTest(unittest.TestCase):
    def test_ten_minutes_recorded_without_loss(self):
        rospy.init_node('record_long_test')
        sim_s = float(rospy.get_param('~sim_s'))
        speedup = float(rospy.get_param('~speedup'))
        track = rospy.get_param('~track')
        clock = rospy.Publisher('/clock', Clock, queue_size=100)
        clock.publish(Clock(clock=rospy.Time(T0_S)))
        pubs = {'fix': rospy.Publisher('fix', NavSatFix, queue_size=1000),
                'odom': rospy.Publisher('odom', Odometry, queue_size=1000),
                'cmd_vel': rospy.Publisher('cmd_vel', Twist, queue_size=1000),
                'ground_truth': rospy.Publisher('ground_truth', Odometry, queue_size=1000),
                '/tf': rospy.Publisher('/tf', TFMessage, queue_size=1000)}
        tmp = tempfile.mkdtemp(prefix='p2p_record_long_')
        bag_dir = os.path.join(tmp, 'bags')
        env = dict(os.environ, ROS_MASTER_URI=rosgraph.get_master_uri())
        with open(os.path.join(tmp, 'roslaunch.log'), 'w') as log:
            proc = subprocess.Popen(['roslaunch', PKG, 'record.launch', f'bag_dir:={bag_dir}',
                                     f'track:={track}', 'sim:=true'],
                                    start_new_session=True, stdout=log,
                                    stderr=subprocess.STDOUT, env=env)
        try:
            end = time.monotonic() + 60.0
            while not all(p.get_num_connections() > 0 for p in pubs.values()):
                self.assertIsNone(proc.poll(), 'record.launch exited early')
                self.assertLess(time.monotonic(), end, 'the recorder did not subscribe')
                clock.publish(Clock(clock=rospy.Time(T0_S)))
                time.sleep(0.1)
            counts = dict.fromkeys(pubs, 0)
            steps = int(round(sim_s * 1e9 / STEP_NS))
            dt_wall = STEP_NS / 1e9 / speedup
            start = time.monotonic()
            for k in range(1, steps + 1):
                ns = T0_S * 1_000_000_000 + k * STEP_NS
                now = rospy.Time(ns // 1_000_000_000, ns % 1_000_000_000)
                clock.publish(Clock(clock=now))
                for name, every in RATES.items():
                    if k % every == 0:
                        pubs[name].publish(_msg(name, counts[name], now))
                        counts[name] += 1
                lag = start + k * dt_wall - time.monotonic()
                if lag > 0:
                    time.sleep(lag)
            wall_s = time.monotonic() - start
            time.sleep(2.0)                          # the last messages in flight
        finally:
            proc.send_signal(signal.SIGINT)
            try:
                rc = proc.wait(timeout=60)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                rc = None
        try:
            self.assertEqual(rc, 0, 'roslaunch did not end cleanly after SIGINT')
            self.assertEqual(glob.glob(os.path.join(bag_dir, '*.active')), [],
                             'a .bag.active was left behind')
            bags = sorted(glob.glob(os.path.join(bag_dir, '*.bag')),
                          key=lambda p: int(re.search(r'_(\d+)\.bag$', p).group(1)))
            # 600 s of sim time, a new file every 300 s: at least two files
            self.assertGreaterEqual(len(bags), 2, bags)
            got = {}
            for path in bags:
                with rosbag.Bag(path) as b:          # raises on an unindexed bag
                    for topic, info in b.get_type_and_topic_info().topics.items():
                        got[topic] = got.get(topic, 0) + info.message_count
            print(f'{sim_s:g} s of sim time in {wall_s:.1f} s wall, {len(bags)} files; '
                  f'published {counts}; recorded {got}')
            for name, n in counts.items():
                topic = name if name.startswith('/') else '/' + name
                self.assertEqual(got.get(topic, 0), n, f'{topic}: {got.get(topic, 0)} of {n}')
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == '__main__':
    rostest.rosrun(PKG, 'record_long', RecordLongTest)
