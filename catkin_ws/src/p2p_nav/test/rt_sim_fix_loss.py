#!/usr/bin/env python3
"""Checker of a sim run with a scheduled GPS fix loss (fake_robot ~gps_events no_fix):
cmd_vel is zero within max_zero_delay_s of sim time after the fix is lost and stays zero
while it is lost; the robot stops (ground truth) within stop_time_s more; when the fix
returns the robot resumes and still finishes the track within the error tolerance.

The loss and return times are fake_robot's (sim_gps_event: the stamp of the first
sentence without / with a fix).

Params: wall_timeout_s, max_zero_delay_s (0.5), stop_time_s, stopped_speed_mps,
min_speed_before_mps (the robot must be driving when the fix goes), min_resume_m,
max_error_m, max_rms_m.
"""
import sys
import unittest

import numpy as np
import rospy
import rostest

from p2p_nav_testing.sim_check import SimRecorder, param

PKG = 'p2p_nav'


class SimFixLoss(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('sim_fix_loss_check')
        cls.rec = SimRecorder()
        cls.ended = cls.rec.wait_summary(float(param('wall_timeout_s')))
        ev = cls.rec.events
        cls.t_loss = next((t for t, k in ev if k == 'no_fix'), None)
        cls.t_back = next((t for t, k in ev if k == 'fix' and cls.t_loss is not None
                           and t > cls.t_loss), None)

    def test_0_the_loss_happened_mid_run(self):
        self.assertTrue(self.ended, 'the run did not end')
        self.assertIsNotNone(self.t_loss, f'no no_fix event seen: {self.rec.events}')
        self.assertIsNotNone(self.t_back, f'the fix never came back: {self.rec.events}')
        v = self.rec.max_speed(self.t_loss - 1.0, self.t_loss)
        self.assertGreater(v, float(param('min_speed_before_mps')),
                           'the robot was not driving when the fix was lost')

    def test_1_cmd_vel_zero_at_once_and_while_lost(self):
        self.assertIsNotNone(self.t_loss)
        # in the order received (a CI run counted the command before the zero, which had
        # the zero's receipt time, as "while lost")
        lost = self.rec.cmds_from_first_zero(self.t_loss)
        self.assertGreater(len(lost), 0, 'cmd_vel never became zero after the fix loss')
        delay = lost[0, 0] - self.t_loss
        print(f'MEASURED cmd_vel zero {delay:.3f} s (sim) after the fix loss', flush=True)
        self.assertLessEqual(delay, float(param('max_zero_delay_s', 0.5)))
        lost = lost[lost[:, 0] < self.t_back]
        self.assertGreater(len(lost), 0)
        bad = lost[(np.abs(lost[:, 1]) >= 1e-9) | (np.abs(lost[:, 2]) >= 1e-9)]
        where = [(round(t - self.t_loss, 3), v, w) for t, v, w in bad[:3]]
        self.assertEqual(len(bad), 0, f'{len(bad)} non-zero cmd_vel of {len(lost)} while the '
                         f'fix was lost, first (s after the loss, v, omega): {where}')

    def test_2_robot_stops(self):
        self.assertIsNotNone(self.t_loss)
        t0 = self.t_loss + float(param('max_zero_delay_s', 0.5)) + float(param('stop_time_s'))
        self.assertLess(t0, self.t_back, 'the loss window is too short for this check')
        v = self.rec.max_speed(t0, self.t_back)
        print(f'MEASURED max speed {v:.5f} m/s from {t0 - self.t_loss:.2f} s after the loss '
              f'to the return', flush=True)
        self.assertLess(v, float(param('stopped_speed_mps')))

    def test_3_resumes_and_finishes(self):
        r = self.rec
        self.assertTrue(self.ended)
        self.assertIsNotNone(self.t_back)
        s = r.summary
        self.assertTrue(s['finished'], f'track not finished after the fix came back: {s}')
        self.assertTrue(s['stopped_after_end'])
        resumed = r.distance_driven(self.t_back, r.complete_t)
        self.assertGreater(resumed, float(param('min_resume_m')))
        st = r.error_stats(r.first_motion_t(), r.complete_t)
        print(f'MEASURED max {st.max_abs_error_m:.4f} m RMS {st.rms_error_m:.4f} m, '
              f'{resumed:.2f} m driven after the fix returned', flush=True)
        self.assertLessEqual(st.max_abs_error_m, float(param('max_error_m')))
        self.assertLessEqual(st.rms_error_m, float(param('max_rms_m')))


if __name__ == '__main__':
    rostest.rosrun(PKG, 'sim_fix_loss_check', SimFixLoss, sys.argv)
