#!/usr/bin/env python3
"""Checker of sim_respawn.test: an injected error in odometry_source's cycle gives a zero
cmd_vel at once and a stop; the respawned node drives again and the track is finished."""
import sys
import time
import unittest

import numpy as np
import rospy
import rostest
from std_msgs.msg import String

from p2p_nav_testing.sim_check import SimRecorder, param

PKG = 'p2p_nav'


class SimRespawn(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('sim_respawn')
        cls.rec = SimRecorder()
        cls.inject = rospy.Publisher('odometry_source/inject_fault', String, queue_size=1)
        wall = float(param('wall_timeout_s'))
        cls.t_inject = None
        # (the predicate runs under the recorder's lock: read its list, call no method)
        if cls.rec.wait_for(lambda: any(abs(s[3]) > 0.01 for s in cls.rec.truth), wall):
            t0 = cls.rec.first_motion_t()
            cls.rec.wait_sim_time(t0 + float(param('drive_before_s')), wall)
            deadline = time.monotonic() + 10.0
            while cls.inject.get_num_connections() == 0 and time.monotonic() < deadline:
                time.sleep(0.01)
            cls.t_inject = rospy.get_rostime().to_sec()
            cls.inject.publish(String(data='sim_respawn'))
        cls.ended = cls.rec.wait_summary(wall)

    def test_0_fault_injected_while_driving(self):
        self.assertIsNotNone(self.t_inject, 'the robot never drove')
        self.assertGreater(self.rec.max_speed(self.t_inject - 1.0, self.t_inject), 0.15)

    def test_1_zero_at_once_and_the_robot_stops(self):
        c = self.rec.cmds_from_first_zero(self.t_inject)
        self.assertGreater(len(c), 0, 'no zero cmd_vel after the fault')
        delay = c[0, 0] - self.t_inject
        moving = np.nonzero((np.abs(c[:, 1]) > 1e-9) | (np.abs(c[:, 2]) > 1e-9))[0]
        back = c[moving[0], 0] if len(moving) else float('inf')
        print(f'MEASURED cmd_vel zero {delay:.3f} s (sim) after the injection; commands '
              f'again {back - self.t_inject:.2f} s after it (the respawned node)', flush=True)
        self.assertLessEqual(delay, float(param('max_zero_delay_s')))
        t0 = c[0, 0] + float(param('stop_time_s'))
        self.assertLess(t0, back, 'the node came back before the robot could stop')
        v = self.rec.max_speed(t0, back)
        self.assertLess(v, float(param('stopped_speed_mps')), f'not stopped: {v} m/s')

    def test_2_the_respawned_node_finishes_the_track(self):
        self.assertTrue(self.ended, 'the run did not end')
        s = self.rec.summary
        self.assertTrue(s['finished'], f'not finished after the respawn: {s}')
        self.assertTrue(s['stopped_after_end'], s)
        resumed = self.rec.distance_driven(self.t_inject, self.rec.complete_t)
        self.assertGreater(resumed, float(param('min_resume_m')))


if __name__ == '__main__':
    rostest.rosrun(PKG, 'sim_respawn', SimRespawn, sys.argv)
