#!/usr/bin/env python3
"""Checker of sim_float_flicker.test: RTK fixed flickering to float (a 0.3 s float every
1-2 s, fake_robot's ``flicker`` window) with odometry_source's ``on_float: slow``.

The robot slows to ``float_speed_mps`` at the first float and stays slow through the
flicker (the debounce: back to full speed only after ``fix_type_hold_s`` of RTK fixed), it
never stops in the window, the command's speed changes from capped to full at most once per
hold time, and the run finishes.

Params: wall_timeout_s, float_speed_mps (the cap), hold_s, settle_s (sim s after the
window starts by which the command must be capped: a cycle plus the fix's latency),
min_full_speed_mps (the command's speed outside the window, to tell full from capped),
max_error_m.
"""
import sys
import unittest

import numpy as np
import rospy
import rostest

from p2p_nav_testing.sim_check import SimRecorder, param

PKG = 'p2p_nav'


class SimFlicker(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('sim_float_flicker')
        cls.rec = SimRecorder()
        cls.ended = cls.rec.wait_summary(float(param('wall_timeout_s')))

    def window(self):
        """(first float, last return to fix) in sim time, from fake_robot's sim_gps_event
        (it announces each change of the GPS status)."""
        ev = self.rec.events
        floats = [t for t, kind in ev if kind == 'float']
        self.assertGreaterEqual(len(floats), 3, f'no flicker seen: {ev}')
        back = [t for t, kind in ev if kind == 'fix' and t > floats[-1]]
        self.assertTrue(back, f'the flicker did not end: {ev}')
        return floats[0], back[0]

    def test_1_finishes(self):
        self.assertTrue(self.ended, 'sim_monitor published no summary: the run did not end')
        s = self.rec.summary
        self.assertTrue(s['finished'], f'not finished: {s.get("reason")}')
        self.assertLessEqual(s['cross_track']['max_abs_error_m'], float(param('max_error_m')))

    def test_2_slow_never_stopped_no_jerks(self):
        t0, t1 = self.window()
        cap = float(param('float_speed_mps'))
        hold = float(param('hold_s'))
        cmds = self.rec.cmd_array()
        sel = (cmds[:, 0] >= t0 + float(param('settle_s'))) & (cmds[:, 0] < t1)
        v = cmds[sel, 1]
        self.assertGreater(len(v), 20, 'too few commands in the window')
        full = float(param('min_full_speed_mps'))
        before = cmds[(cmds[:, 0] < t0) & (cmds[:, 0] > t0 - 3.0), 1]
        # a capped command with the same curvature: |v| <= cap
        print(f'MEASURED flicker window {t0:.2f}-{t1:.2f} s: command v {v.min():.3f}-'
              f'{v.max():.3f} m/s in it (cap {cap}), {np.median(before):.3f} m/s before it',
              flush=True)
        self.assertGreater(np.median(before), full, 'not at full speed before the window')
        self.assertLessEqual(v.max(), cap + 1e-6, 'not slowed during the flicker')
        self.assertGreater(v.min(), 0.0, 'the robot was stopped during the flicker')
        # from the window's start to hold_s after its end: changes from capped to full
        # speed at least hold_s apart, the first one not before hold_s of RTK fixed
        sel = (cmds[:, 0] >= t0) & (cmds[:, 0] < t1 + hold + 1.0)
        t, capped = cmds[sel, 0], cmds[sel, 1] <= cap + 1e-6
        ups = t[1:][capped[:-1] & ~capped[1:]]
        stops = int(np.sum(cmds[sel, 1] <= 0.0))
        print(f'MEASURED changes from capped to full speed at {np.round(ups - t0, 2)} s after '
              f'the first float (the last float ended at {t1 - t0:.2f} s), {stops} zero '
              f'commands', flush=True)
        self.assertGreaterEqual(len(ups), 1, 'never back to full speed')
        self.assertTrue(np.all(np.diff(ups) >= hold - 0.05), f'jerky: {ups - t0}')
        self.assertGreaterEqual(ups[0] - t1, hold - 0.1, 'full speed before the hold')
        self.assertEqual(stops, 0)
        # back to full speed after the hold
        later = cmds[(cmds[:, 0] > t1 + hold + 0.5) & (cmds[:, 0] < t1 + hold + 3.0), 1]
        if len(later):
            self.assertGreater(np.median(later), cap, 'not back to full speed after the hold')


if __name__ == '__main__':
    rostest.rosrun(PKG, 'sim_float_flicker', SimFlicker, sys.argv)
