#!/usr/bin/env python3
"""rostest: robot.launch (dry run, no hardware) brings up the whole graph, wired in its namespace.

Checks: every expected node registers and answers a ping; the `point` and `Angle` services
exist; the expected publisher -> subscriber links exist; while no GPS fix or IMU exists the
motors are commanded zero (steering_topic all [0, 0]); `Angle` fails (no IMU) and `point`
answers for a pose on the track; no node logs ERROR/FATAL and all are still alive at the end.
"""
import math
import os
import threading
import unittest

import rosgraph
import rosnode
import rospy
import rostest
from rosgraph_msgs.msg import Log
from std_msgs.msg import Int16MultiArray

from imu_driver.srv import Angle
from point_creator.srv import GetPoint

PKG = 'p2p_nav'


class RobotLaunchTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('rt_robot_launch')
        ns = rospy.get_param('~ns').strip('/')
        cls.prefix = '/' + ns + '/' if ns else '/'
        cls.nodes = [cls.prefix + n for n in rospy.get_param('~expected_nodes')]
        cls.services = [cls.prefix + s for s in rospy.get_param('~expected_services')]
        cls.links = {cls.prefix + t: [cls.prefix + n for n in names]
                     for t, names in rospy.get_param('~expected_links').items()}
        cls.startup_timeout_s = float(rospy.get_param('~startup_timeout_s'))
        cls.observe_s = float(rospy.get_param('~observe_s'))
        cls.probe = (rospy.get_param('~probe_x'), rospy.get_param('~probe_y'),
                     rospy.get_param('~probe_theta'))
        cls.log_file = rospy.get_param('~gps_log_file', '')
        cls.master = rosgraph.Master(rospy.get_name())
        cls.lock = threading.Lock()
        cls.bad_logs = []
        cls.steering = []
        cls.log_sub = rospy.Subscriber('/rosout_agg', Log, cls._on_log, queue_size=100)
        cls.steer_sub = rospy.Subscriber(cls.prefix + 'steering_topic', Int16MultiArray,
                                         cls._on_steering, queue_size=100)
        cls.up = cls._wait_for_graph()
        # Observe the running graph (ROS time; no sim time here, so this is wall time).
        rospy.sleep(cls.observe_s)

    @classmethod
    def tearDownClass(cls):
        if cls.log_file and os.path.isfile(cls.log_file):
            os.remove(cls.log_file)

    @classmethod
    def _on_log(cls, msg):
        if msg.level >= Log.ERROR and msg.name.startswith(cls.prefix):
            with cls.lock:
                cls.bad_logs.append(f'{msg.name}: {msg.msg}')

    @classmethod
    def _on_steering(cls, msg):
        with cls.lock:
            cls.steering.append(tuple(msg.data))

    @classmethod
    def _missing(cls):
        names = set(rosnode.get_node_names())
        services = {s for s, _ in cls.master.getSystemState()[2]}
        return ([n for n in cls.nodes if n not in names]
                + [s for s in cls.services if s not in services])

    @classmethod
    def _wait_for_graph(cls):
        deadline = rospy.get_rostime() + rospy.Duration(cls.startup_timeout_s)
        while not rospy.is_shutdown() and rospy.get_rostime() < deadline:
            if not cls._missing():
                return True
            rospy.sleep(0.25)
        return False

    def test_1_nodes_and_services_up(self):
        self.assertTrue(self.up, f'not up after {self.startup_timeout_s} s: {self._missing()}')

    def test_2_nodes_alive(self):
        dead = [n for n in self.nodes if not rosnode.rosnode_ping(n, max_count=1)]
        self.assertEqual(dead, [], 'nodes not answering (died?)')

    def test_3_topic_links(self):
        pubs, subs, _ = self.master.getSystemState()
        pubs, subs = dict(pubs), dict(subs)
        for topic, (publisher, *subscribers) in self.links.items():
            self.assertIn(publisher, pubs.get(topic, []), f'{publisher} does not publish {topic}')
            for s in subscribers:
                self.assertIn(s, subs.get(topic, []), f'{s} does not subscribe {topic}')

    def test_4_motors_commanded_zero_without_sensors(self):
        with self.lock:
            steering = list(self.steering)
        self.assertGreater(len(steering), 0, 'no steering_topic message during the run')
        self.assertEqual(set(steering), {(0, 0)})

    def test_5_angle_fails_without_imu(self):
        angle = rospy.ServiceProxy(self.prefix + 'Angle', Angle)
        with self.assertRaises(rospy.ServiceException):
            angle()

    def test_6_point_answers_on_the_track(self):
        point = rospy.ServiceProxy(self.prefix + 'point', GetPoint)
        resp = point(*self.probe)
        for v in (resp.x_e, resp.y_e, resp.theta_e):
            self.assertTrue(math.isfinite(v), resp)
        self.assertLessEqual(abs(resp.theta_e), math.pi)

    def test_7_no_errors_logged(self):
        with self.lock:
            bad = list(self.bad_logs)
        self.assertEqual(bad, [], 'ERROR/FATAL messages in the log')


if __name__ == '__main__':
    rostest.rosrun(PKG, 'robot_launch', RobotLaunchTest)
