#!/usr/bin/env python3
"""Checker of sim_teleop.test: keyboard_steering overrides the autopilot.

The real keyboard_steering runs on a pseudo-terminal this checker types into. While the
autopilot drives the field line, ``s`` must take control and stop the robot: the wheels'
command (steering_topic) zero within ~max_stop_s and the robot standing still soon after
(the plant's own deceleration). For ~hold_s the robot must stay where it stopped: the
autopilot, still running, must not win it back. After ``h`` (hand back) the autopilot must
drive again within ~max_resume_s, along the track.

Times are ROS (sim) time; the key's time is taken just after it was written to the
terminal. Params: wall_timeout_s, drive_s (autopilot driving before the key), max_stop_s,
hold_s, max_resume_s, resume_m (the progress along the track that counts as driving again).
"""
import sys
import time
import unittest

import numpy as np
import rospy
import rostest
from std_msgs.msg import Bool, Int16MultiArray

from p2p_nav_core.geo.polyline import Polyline
from p2p_nav_testing.sim_check import SimRecorder, param
from p2p_nav_testing.terminal import NoTerminal, Terminal

PKG = 'p2p_nav'
STILL_MPS = 0.02


class SimTeleop(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('sim_teleop_check')
        cls.rec = SimRecorder()
        cls.steering = []           # (ROS time s, left, right)
        cls.locks = []              # (ROS time s, data)
        rospy.Subscriber('steering_topic', Int16MultiArray, cls._on_steering,
                         queue_size=100, tcp_nodelay=True)
        rospy.Subscriber('teleop_lock', Bool, cls._on_lock, queue_size=10)
        cls.term, cls.no_terminal = None, None
        try:
            cls.term = Terminal()
        except NoTerminal as e:
            # the fresh-machine chroot mounts /dev but not /dev/pts; every real machine has it
            cls.no_terminal = str(e)

    @classmethod
    def tearDownClass(cls):
        if getattr(cls, 'term', None) is not None:
            cls.term.close()

    @classmethod
    def _on_steering(cls, msg):
        cls.steering.append((rospy.get_rostime().to_sec(), msg.data[0], msg.data[1]))

    @classmethod
    def _on_lock(cls, msg):
        cls.locks.append((rospy.get_rostime().to_sec(), msg.data))

    def _wait(self, predicate, wall_s, what):
        end = time.monotonic() + wall_s
        while time.monotonic() < end and not rospy.is_shutdown():
            value = predicate()
            if value:
                return value
            time.sleep(0.02)
        self.fail(f'{what} (waited {wall_s:g} s wall); keyboard_steering said: '
                  f'{self.term.output.decode(errors="replace")[-600:]}')

    def _truth(self, t0, t1=None):
        t = self.rec.truth_array()
        keep = t[:, 0] >= t0
        if t1 is not None:
            keep &= t[:, 0] <= t1
        return t[keep]

    def _station(self, x, y):
        return Polyline(self.rec.path_xy).project(x, y).along_track_m

    def test_stop_key_overrides_and_hand_back_returns_control(self):
        if self.no_terminal:
            print(f'SKIPPED: {self.no_terminal}', flush=True)     # scripts/test.sh shows it
            self.skipTest(self.no_terminal)
        wall = float(param('wall_timeout_s'))
        drive_s = float(param('drive_s'))
        # the autopilot drives the line
        t_motion = self._wait(lambda: self.rec.first_motion_t(0.1), wall,
                              'the autopilot never drove')
        self._wait(lambda: rospy.get_rostime().to_sec() > t_motion + drive_s, wall,
                   'sim time stalled')
        self.assertIsNone(self.term.proc.poll(), 'keyboard_steering ended early')
        self.assertTrue(self.term.wait_ready(), 'keyboard_steering did not start: '
                        + self.term.output.decode(errors='replace')[-600:])

        # s: teleop takes control and stops
        self.term.type('s')
        t_key = rospy.get_rostime().to_sec()
        self._wait(lambda: any(d for t, d in self.locks if t >= t_key - 0.5), 5.0,
                   'teleop_lock never turned true')
        t_zero = self._wait(lambda: next((t for t, a, b in self.steering
                                          if t >= t_key and a == 0 and b == 0), None),
                            5.0, 'steering_topic never went to zero after s')
        hold_s = float(param('hold_s'))
        t_still = self._wait(
            lambda: next((t for t, _, _, v in self._truth(t_key) if abs(v) < STILL_MPS),
                         None), 5.0, 'the robot never stood still after s')
        self._wait(lambda: rospy.get_rostime().to_sec() > t_still + hold_s, 30.0,
                   'sim time stalled during the hold')
        held = self._truth(t_still, t_still + hold_s)
        moved = float(np.hypot(held[-1, 1] - held[0, 1], held[-1, 2] - held[0, 2]))
        # in arrival order from the first zero on: the sim clock ticks every 50 ms, so the last
        # autopilot pair before the zero can carry the zero's receipt time
        steering = list(self.steering)
        first = next(i for i, (t, a, b) in enumerate(steering)
                     if t >= t_key and a == 0 and b == 0)
        wheels = [(a, b) for t, a, b in steering[first:] if t <= t_still + hold_s]
        print(f'MEASURED s: steering_topic zero {t_zero - t_key:.3f} s after the key, robot '
              f'still (< {STILL_MPS} m/s) {t_still - t_key:.3f} s after; over the '
              f'{hold_s:g} s hold it moved {moved:.4f} m, max |v| '
              f'{float(np.max(np.abs(held[:, 3]))):.4f} m/s, non-zero wheel commands '
              f'{sum(1 for w in wheels if w != (0, 0))} of {len(wheels)}', flush=True)
        self.assertLessEqual(t_zero - t_key, float(param('max_stop_s')))
        around = [(round(t - t_key, 3), a, b) for t, a, b in self.steering
                  if t_key - 0.1 <= t <= t_still + hold_s]
        self.assertTrue(all(w == (0, 0) for w in wheels),
                        f'the autopilot won the wheels back: {around[:40]}')
        self.assertLess(moved, 0.02, 'the robot crept during the hold')

        # h: the autopilot drives again, along the track
        x0, y0 = held[-1, 1], held[-1, 2]
        self.term.type('h')
        t_hand = rospy.get_rostime().to_sec()
        max_resume_s = float(param('max_resume_s'))
        resume_m = float(param('resume_m'))

        def progressed():
            t = self._truth(t_hand)
            if not len(t):
                return None
            ahead = self._station(t[-1, 1], t[-1, 2]) - self._station(x0, y0)
            return t[-1, 0] if ahead >= resume_m else None
        t_on = self._wait(progressed, 60.0, f'the autopilot did not drive {resume_m:g} m '
                                            'along the track after h')
        t_move = next(t for t, _, _, v in self._truth(t_hand) if v > 0.05)
        print(f'MEASURED h: moving {t_move - t_hand:.3f} s after the key, {resume_m:g} m '
              f'further along the track {t_on - t_hand:.3f} s after', flush=True)
        self.assertLessEqual(t_move - t_hand, max_resume_s)
        self.assertFalse(self.locks[-1][1], 'teleop_lock still true after h')


if __name__ == '__main__':
    rostest.rosrun(PKG, 'sim_teleop_check', SimTeleop, sys.argv)
