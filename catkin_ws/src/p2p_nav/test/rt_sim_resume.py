#!/usr/bin/env python3
"""Checker of a sim run with GPS faults that stop the robot (a fix jump, a fix loss): from
every resume to the end of the run, |cmd_vel.angular.z| stays within the controller's normal
range on that track, ~max_ratio times ~normal_max_omega_radps (the largest |omega| of
fault-free runs of the same controller and track, seeds 1-5), and the run finishes. The
commands of the first ~first_s after each resume, where a state kept from before the stop
acts, are held to ~max_ratio_first times it (default: ~max_ratio), which may be tighter.

A controller with state (PID, Fuzzy PID: integral, previous error, filtered derivative)
that is not reset at the stop resumes with the state of before the stop: the derivative of
the jump between the old and the new heading error alone commanded 21-24 rad/s (pid) and
20.7 rad/s (fuzzy_pid) after the GPS jump scenario, against 2.2 and 4.2 before the stop.

Resumes are read in the order the commands arrived: the first non-zero cmd_vel after a zero
one, from the first fault on. Params: wall_timeout_s, normal_max_omega_radps, max_ratio,
max_ratio_first, first_s (default 0.5 s), min_stops (the scenario must really have stopped
the robot this many times).
"""
import sys
import unittest

import numpy as np
import rospy
import rostest

from p2p_nav_testing.sim_check import SimRecorder, param

PKG = 'p2p_nav'
FAULTS = ('jump', 'no_fix', 'outage', 'empty', 'disconnect', 'float')


def resumes(cmds, t0):
    """Indices (into cmds) of the first non-zero command after each run of zeros, from the
    first command at or after t0 on, in arrival order."""
    zero = (np.abs(cmds[:, 1]) < 1e-9) & (np.abs(cmds[:, 2]) < 1e-9)
    out = []
    start = int(np.searchsorted(cmds[:, 0], t0))
    for i in range(max(start, 1), len(cmds)):
        if zero[i - 1] and not zero[i]:
            out.append(i)
    return out


class SimResume(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('sim_resume_check')
        cls.rec = SimRecorder()
        cls.ended = cls.rec.wait_summary(float(param('wall_timeout_s')))
        cls.faults = [(t, k) for t, k in cls.rec.events if k in FAULTS]

    def test_0_finishes(self):
        self.assertTrue(self.ended, 'the run did not end')
        s = self.rec.summary
        self.assertTrue(s['finished'], f'track not finished: {s}')
        self.assertTrue(s['stopped_after_end'], s)

    def test_1_turn_rate_after_each_resume_within_the_range_before(self):
        self.assertTrue(self.faults, f'no fault happened: {self.rec.events}')
        r = self.rec
        t_fault = self.faults[0][0]
        c = r.cmd_array()
        t_motion = r.first_motion_t()
        before = c[(c[:, 0] >= t_motion) & (c[:, 0] < t_fault)]
        self.assertGreater(len(before), 20, 'too little driving before the first fault')
        w_before = float(np.max(np.abs(before[:, 2])))
        idx = resumes(c, t_fault)
        self.assertGreaterEqual(len(idx), int(param('min_stops')),
                                f'only {len(idx)} resumes after the faults {self.faults}')
        end = r.complete_t if r.complete_t is not None else c[-1, 0]
        normal = float(param('normal_max_omega_radps'))
        bound = float(param('max_ratio')) * normal
        bound_first = float(param('max_ratio_first', param('max_ratio'))) * normal
        first_s = float(param('first_s', 0.5))
        lines = []
        worst = worst_first = 0.0
        for k, i in enumerate(idx):
            t_next = c[idx[k + 1], 0] if k + 1 < len(idx) else end
            seg = c[i:][c[i:, 0] <= end]
            w = float(np.max(np.abs(seg[:, 2]))) if len(seg) else 0.0
            w5 = c[i:][(c[i:, 0] <= c[i, 0] + 5.0)]
            k5 = int(np.argmax(np.abs(w5[:, 2])))
            first = c[i:i + 10, 2]
            w_first = c[i:][c[i:, 0] <= c[i, 0] + first_s]
            worst_first = max(worst_first, float(np.max(np.abs(w_first[:, 2]))))
            lines.append(f'resume at {c[i, 0] - t_fault:.2f} s after the first fault: '
                         f'max |omega| {float(np.max(np.abs(w5[:, 2]))):.3f} rad/s in the 5 s '
                         f'after (at +{w5[k5, 0] - c[i, 0]:.2f} s), {w:.3f} to the end (next resume '
                         f'{t_next - t_fault:.2f} s); first commands {np.round(first, 2).tolist()}')
            worst = max(worst, w)
        print(f'MEASURED max |omega| before the first fault {w_before:.3f} rad/s; '
              f'{len(idx)} resumes; worst in the first {first_s:g} s after a resume '
              f'{worst_first:.3f} rad/s ({worst_first / normal:.2f} x the normal {normal:g}; '
              f'bound {bound_first:.3f}), from a resume to the end {worst:.3f} rad/s '
              f'({worst / normal:.2f} x; bound {bound:.3f})', flush=True)
        for line in lines:
            print('MEASURED ' + line, flush=True)
        self.assertLessEqual(worst_first, bound_first, '\n'.join(lines))
        self.assertLessEqual(worst, bound, '\n'.join(lines))


if __name__ == '__main__':
    rostest.rosrun(PKG, 'sim_resume_check', SimResume, sys.argv)
