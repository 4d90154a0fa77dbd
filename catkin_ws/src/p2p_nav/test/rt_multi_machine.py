#!/usr/bin/env python3
"""rostest: the robot/laptop convention of docs/multi_machine.md on loopback.

multi_machine.test declares two machines with their own addresses, "robot" (127.0.0.1) and
"laptop" (127.0.0.2; Linux routes all of 127/8 to lo, and roslaunch starts nodes of any
127.x machine locally, without ssh), and gives each machine's nodes that machine's own
ROS_IP. The sim graph runs on "robot"; this checker is the laptop's rviz and tools; a third
node, mm_misconfigured_laptop.py, is a laptop whose advertised host does not resolve.

Checks:
1. every robot node registered with the robot's address, this checker with the laptop's
   (the master's lookupNode: the host of each node's XML-RPC URI);
2. the laptop receives what rviz and the tools show: odom (at a minimum rate), tf
   map -> base_link, the latched reference_path, /diagnostics of the robot's nodes,
   run_status;
3. the misconfigured laptop is listed by the master (rosnode/rostopic list work) and
   receives odom, yet none of its stop_topic messages reach anyone: the robot keeps
   driving (the one-way symptom);
4. a stop_topic true published on the laptop reaches the robot: steering_topic is [0, 0]
   and run_status is "stopped" within max_stop_latency_s (wall time), which needs the
   robot to connect back to the laptop's address.

Params: robot_host, laptop_host, bad_host, robot_nodes, bad_node, startup_timeout_s,
observe_s, min_odom_hz, max_stop_latency_s.
"""
import threading
import time
import unittest
from urllib.parse import urlparse

import rosgraph
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry, Path
from odometry_source.msg import RunStatus
from std_msgs.msg import Bool, Int16MultiArray
from tf2_msgs.msg import TFMessage

PKG = 'p2p_nav'
NAME = 'rt_multi_machine'


class MultiMachineTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node(NAME)
        cls.robot_host = rospy.get_param('~robot_host')
        cls.laptop_host = rospy.get_param('~laptop_host')
        cls.bad_host = rospy.get_param('~bad_host')
        cls.robot_nodes = ['/' + n for n in rospy.get_param('~robot_nodes')]
        cls.bad_node = '/' + rospy.get_param('~bad_node')
        cls.startup_timeout_s = float(rospy.get_param('~startup_timeout_s'))
        cls.observe_s = float(rospy.get_param('~observe_s'))
        cls.min_odom_hz = float(rospy.get_param('~min_odom_hz'))
        cls.max_stop_latency_s = float(rospy.get_param('~max_stop_latency_s'))
        cls.master = rosgraph.Master(rospy.get_name())
        cls.lock = threading.Lock()
        cls.counts = {'odom': 0, 'reference_path': 0}
        cls.tf_pairs = set()
        cls.diag_names = set()
        cls.status = []            # (wall time, state, reason)
        cls.steering = []          # (wall time, (left, right))
        cls.stops_from = {}        # callerid -> stop_topic messages received here
        subs = [('odom', Odometry, cls._count('odom')),
                ('reference_path', Path, cls._count('reference_path')),
                ('ground_truth', Odometry, lambda _m: None),   # rviz shows it; starts the clock
                ('/tf', TFMessage, cls._on_tf),
                ('/diagnostics', DiagnosticArray, cls._on_diag),
                ('run_status', RunStatus, cls._on_status),
                ('steering_topic', Int16MultiArray, cls._on_steering),
                ('stop_topic', Bool, cls._on_stop)]
        cls.subs = [rospy.Subscriber(t, c, cb, queue_size=100) for t, c, cb in subs]
        cls.stop_pub = rospy.Publisher('stop_topic', Bool, queue_size=10)
        cls.up = cls._wait(cls._driving_and_bad_laptop_sending, cls.startup_timeout_s)
        with cls.lock:
            cls.odom_before = cls.counts['odom']
            cls.status_before = len(cls.status)
        cls.bad_stops_before = rospy.get_param(cls.bad_node + '/stop_count', 0)
        time.sleep(cls.observe_s)
        with cls.lock:
            cls.odom_observed = cls.counts['odom'] - cls.odom_before
            cls.status_observed = cls.status[cls.status_before:]
        cls.bad_stops_observed = rospy.get_param(cls.bad_node + '/stop_count', 0) \
            - cls.bad_stops_before

    @classmethod
    def _count(cls, key):
        def cb(_msg):
            with cls.lock:
                cls.counts[key] += 1
        return cb

    @classmethod
    def _on_tf(cls, msg):
        with cls.lock:
            cls.tf_pairs.update((t.header.frame_id.lstrip('/'), t.child_frame_id.lstrip('/'))
                                for t in msg.transforms)

    @classmethod
    def _on_diag(cls, msg):
        with cls.lock:
            cls.diag_names.update(s.name.split(':')[0].strip() for s in msg.status)

    @classmethod
    def _on_status(cls, msg):
        with cls.lock:
            cls.status.append((time.monotonic(), msg.state, msg.reason))

    @classmethod
    def _on_steering(cls, msg):
        with cls.lock:
            cls.steering.append((time.monotonic(), tuple(msg.data)))

    @classmethod
    def _on_stop(cls, msg):
        caller = msg._connection_header.get('callerid', '?')
        with cls.lock:
            cls.stops_from[caller] = cls.stops_from.get(caller, 0) + 1

    @classmethod
    def _driving_and_bad_laptop_sending(cls):
        with cls.lock:
            driving = bool(cls.status) and cls.status[-1][1] == 'driving'
        return driving and rospy.get_param(cls.bad_node + '/stop_count', 0) >= 5

    @staticmethod
    def _wait(pred, timeout_s):
        deadline = time.monotonic() + timeout_s
        while not rospy.is_shutdown() and time.monotonic() < deadline:
            if pred():
                return True
            time.sleep(0.1)
        return False

    def _host(self, node):
        return urlparse(rosgraph.Master(NAME).lookupNode(node)).hostname

    def test_0_up(self):
        with self.lock:
            last = self.status[-1:] or None
        self.assertTrue(self.up, f'not driving, or the misconfigured laptop not publishing, '
                                 f'after {self.startup_timeout_s} s (last run_status {last})')

    def test_1_nodes_registered_with_their_machine_address(self):
        hosts = {n: self._host(n) for n in self.robot_nodes}
        self.assertEqual(hosts, {n: self.robot_host for n in self.robot_nodes})
        self.assertEqual(self._host(rospy.get_name()), self.laptop_host)
        self.assertEqual(urlparse(rospy.get_node_uri()).hostname, self.laptop_host)

    def test_2_laptop_receives_the_robot_topics(self):
        with self.lock:
            counts, tf_pairs, diag = dict(self.counts), set(self.tf_pairs), set(self.diag_names)
        self.assertGreaterEqual(self.odom_observed / self.observe_s, self.min_odom_hz,
                                f'odom: {self.odom_observed} messages in {self.observe_s} s')
        self.assertGreater(counts['reference_path'], 0, 'no reference_path (latched)')
        self.assertIn(('map', 'base_link'), tf_pairs)
        for node in ('odometry_source', 'point_creator', 'drive_controller'):
            self.assertIn(node, diag, f'no /diagnostics status of {node}: {sorted(diag)}')

    def test_3_misconfigured_laptop_is_one_way(self):
        self.assertEqual(self._host(self.bad_node), self.bad_host)
        self.assertGreater(rospy.get_param(self.bad_node + '/odom_count', 0), 0,
                           'the misconfigured laptop received no odom')
        self.assertGreaterEqual(self.bad_stops_observed, 5,
                                'the misconfigured laptop did not publish stop_topic')
        with self.lock:
            stops_from = dict(self.stops_from)
        self.assertNotIn(self.bad_node, stops_from,
                         'a stop_topic message of the misconfigured laptop arrived')
        states = {s for _, s, _ in self.status_observed}
        self.assertEqual(states, {'driving'}, f'the robot did not keep driving: '
                                              f'{self.status_observed[-3:]}')

    def test_4_stop_from_the_laptop_reaches_the_robot(self):
        self.assertTrue(self._wait(lambda: self.stop_pub.get_num_connections() > 0, 5.0),
                        'no robot node connected to the laptop\'s stop_topic publisher')
        t0 = time.monotonic()
        deadline = t0 + 3 * self.max_stop_latency_s
        stopped_at = zero_at = None
        while time.monotonic() < deadline and (stopped_at is None or zero_at is None):
            self.stop_pub.publish(Bool(data=True))
            time.sleep(0.05)
            with self.lock:
                if zero_at is None:
                    zero_at = next((t for t, d in self.steering if t >= t0 and d == (0, 0)),
                                   None)
                if stopped_at is None:
                    stopped_at = next((t for t, s, _ in self.status if t >= t0
                                       and s == 'stopped'), None)
        with self.lock:
            before = [d for t, d in self.steering if t < t0]
        self.assertNotEqual(before[-1:], [(0, 0)], 'steering_topic was [0, 0] before the stop')
        self.assertIsNotNone(zero_at, 'steering_topic never [0, 0] after the laptop\'s stop')
        self.assertIsNotNone(stopped_at, 'run_status never "stopped" after the laptop\'s stop')
        rospy.loginfo('%s: stop from the laptop: steering zero after %.3f s, run_status '
                      'stopped after %.3f s (wall)', rospy.get_name(), zero_at - t0,
                      stopped_at - t0)
        self.assertLessEqual(zero_at - t0, self.max_stop_latency_s)
        self.assertLessEqual(stopped_at - t0, self.max_stop_latency_s)


if __name__ == '__main__':
    rostest.rosrun(PKG, NAME, MultiMachineTest)
