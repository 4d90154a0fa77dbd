#!/usr/bin/env python3
"""Checker of a fleet run (launch/fleet.launch, sim_fleet.test): every robot finishes its
own track, and no robot's topics, services or frames leak into another's namespace.

Params (<param> in the .test): n (robots), wall_timeout_s (limit to wait for the fleet
summary, wall s), max_error_m, max_rms_m (each robot's cross-track error against its own
track), spacing_m (the distance between the parallel tracks), max_spacing_error_m (how far
the robots' first ground-truth positions may be from k * spacing_m apart).

While the robots drive, the checker takes the master's system state once every robot's
ground_truth has come, and checks that every topic a node of /robotK publishes, every
topic it subscribes and every service it offers lies under /robotK/ or is one of the
graph's global names (GLOBAL); the one exception is the clock owner, /robot1/fake_robot,
which subscribes the other robots' pacing topics (PACING). It also collects the child
frames on /tf: every robot's base_link is robotK/base_link, and no bare base_link exists.
"""
import math
import sys
import threading
import time
import unittest

import rosgraph
import rospy
import rostest
import yaml
from nav_msgs.msg import Odometry
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from p2p_nav_testing.sim_check import param, wait_connected

PKG = 'p2p_nav'
GLOBAL = ('/rosout', '/rosout_agg', '/clock', '/tf', '/tf_static', '/diagnostics')
PACING = ('steering_topic', 'fix', 'ground_truth')     # fleet_robots.launch's more_sync
CLOCK_OWNER = '/robot1/fake_robot'


def robot_of(name):
    """'robotK' of a name under /robotK/, else None."""
    parts = name.split('/')
    return parts[1] if len(parts) > 2 and parts[1].startswith('robot') else None


def leaks(state, clock_owner=CLOCK_OWNER):
    """(kind, node, name) for every name a robot's node uses outside its namespace."""
    pubs, subs, srvs = state
    out = []
    for kind, entries in (('publishes', pubs), ('subscribes', subs), ('offers', srvs)):
        for name, nodes in entries:
            for node in nodes:
                robot = robot_of(node)
                if robot is None or name in GLOBAL or robot_of(name) == robot:
                    continue
                if (kind == 'subscribes' and node == clock_owner
                        and name.rsplit('/', 1)[-1] in PACING):
                    continue
                out.append((kind, node, name))
    return out


class SimFleet(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('sim_fleet_check')
        cls.n = int(param('n'))
        cls.names = [f'robot{k}' for k in range(1, cls.n + 1)]
        cls.lock = threading.Lock()
        cls.first_xy = {}
        cls.frames = set()
        cls.fleet = None
        others = [rospy.Subscriber(f'/{name}/ground_truth', Odometry, cls._on_truth,
                                   callback_args=name, queue_size=5)
                  for name in cls.names[1:]]
        cls.subs = list(others)
        cls.subs.append(rospy.Subscriber('/tf', TFMessage, cls._on_tf, queue_size=50))
        cls.subs.append(rospy.Subscriber('/fleet_summary', String, cls._on_fleet,
                                         queue_size=1))
        # robot1's ground_truth last: the clock starts once this checker is connected to
        # it (sim_fleet.test's wait_for_subscribers), so the others are connected first
        # and every robot's first sample is its start at rest
        # (30 s: a fleet's start is long, fleet.launch holds the clock 10 + 3 n s)
        cls.connected = wait_connected(others, 30.0)
        cls.subs.append(rospy.Subscriber('/robot1/ground_truth', Odometry, cls._on_truth,
                                         callback_args='robot1', queue_size=5))
        timeout = float(param('wall_timeout_s'))
        deadline = time.monotonic() + timeout
        cls.state = None
        while time.monotonic() < deadline and not rospy.is_shutdown():
            with cls.lock:
                all_up = len(cls.first_xy) == cls.n
                ended = cls.fleet is not None
            if all_up and cls.state is None:
                time.sleep(1.0)             # every node has subscribed by now
                cls.state = rosgraph.Master('/sim_fleet_check').getSystemState()
            if ended:
                break
            time.sleep(0.1)

    @classmethod
    def _on_truth(cls, msg, name):
        p = msg.pose.pose.position
        with cls.lock:
            cls.first_xy.setdefault(name, (p.x, p.y))

    @classmethod
    def _on_tf(cls, msg):
        with cls.lock:
            cls.frames.update((t.header.frame_id, t.child_frame_id) for t in msg.transforms)

    @classmethod
    def _on_fleet(cls, msg):
        with cls.lock:
            cls.fleet = yaml.safe_load(msg.data)

    def test_1_every_robot_finishes_its_track(self):
        s = self.fleet
        self.assertIsNotNone(s, 'fleet_monitor published no fleet_summary: the run did '
                                'not end')
        self.assertEqual([r['robot'] for r in s['rows']], self.names)
        print(f'MEASURED fleet: real-time factor {s["real_time_factor"]}, max '
              f'{s["max_m_range"]} m, RMS {s["rms_m_range"]} m', flush=True)
        for r in s['rows']:
            self.assertTrue(r['finished'], f'{r["robot"]} did not finish: {r}')
            self.assertEqual(r['reason'], 'complete', r)
            # against its OWN reference_path: a robot on a neighbour's track would be
            # spacing_m off
            self.assertLessEqual(r['max_m'], float(param('max_error_m')), r)
            self.assertLessEqual(r['rms_m'], float(param('max_rms_m')), r)
        self.assertTrue(s['all_finished'])
        self.assertGreater(s['real_time_factor'], 0.0)

    def test_2_parallel_tracks(self):
        self.assertTrue(self.connected, 'the other robots\' ground_truth never connected')
        spacing = float(param('spacing_m'))
        tol = float(param('max_spacing_error_m'))
        with self.lock:
            xy = dict(self.first_xy)
        self.assertEqual(sorted(xy), sorted(self.names), 'not every robot sent ground_truth')
        x1, y1 = xy['robot1']
        for k, name in enumerate(self.names[1:], start=1):
            d = math.hypot(xy[name][0] - x1, xy[name][1] - y1)
            print(f'MEASURED {name} starts {d:.3f} m from robot1', flush=True)
            self.assertAlmostEqual(d, k * spacing, delta=tol, msg=name)

    def test_3_no_topic_leaks_into_another_namespace(self):
        self.assertIsNotNone(self.state, 'never saw every robot running')
        pubs, subs, srvs = self.state
        # the check has something to check: every robot's nodes are in the state
        for name in self.names:
            self.assertIn(f'/{name}/fake_robot', dict(pubs).get(f'/{name}/ground_truth', []))
            self.assertIn(f'/{name}/reach_rs_driver', dict(pubs).get(f'/{name}/fix', []))
        bad = leaks(self.state)
        self.assertEqual(bad, [], f'names used outside their robot\'s namespace: {bad[:10]}')
        # the clock: one publisher, robot 1's fake_robot
        self.assertEqual(dict(pubs).get('/clock'), [CLOCK_OWNER])

    def test_4_frames_do_not_collide(self):
        with self.lock:
            frames = set(self.frames)
        children = {c for _, c in frames}
        for name in self.names:
            self.assertIn(('map', f'{name}/base_link'), frames)
        self.assertNotIn('base_link', children, f'a bare base_link on /tf: {sorted(frames)}')

    def test_5_leaks_finds_a_leak(self):
        # the rule itself: a robot's node publishing into another robot's namespace, or
        # a global name, is reported; the clock owner's pacing subscriptions are not
        state = ([['/robot2/fix', ['/robot1/reach_rs_driver']], ['/fix', ['/robot1/x']]],
                 [['/robot2/fix', [CLOCK_OWNER]], ['/robot2/odom', [CLOCK_OWNER]]], [])
        self.assertEqual(leaks(state), [('publishes', '/robot1/reach_rs_driver', '/robot2/fix'),
                                        ('publishes', '/robot1/x', '/fix'),
                                        ('subscribes', CLOCK_OWNER, '/robot2/odom')])


if __name__ == '__main__':
    rostest.rosrun(PKG, 'sim_fleet', SimFleet, sys.argv)
