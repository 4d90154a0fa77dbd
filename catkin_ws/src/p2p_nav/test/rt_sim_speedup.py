#!/usr/bin/env python3
"""The same sim run at speedup 1 and at speedup N gives the same result within tolerance.

The checker starts both runs itself (p2p_nav_testing.sim_runs), one after the other, and
compares the two summaries that sim_monitor writes.

Params: track (file), seed, speedup_fast (5), run_wall_timeout_s (per run), tol_max_error_m,
tol_rms_m, tol_time_s (sim s), tol_start_s (first motion, sim s), max_error_m (both
runs), plus extra_args (more sim.launch arguments, space-separated).
"""
import shutil
import sys
import tempfile
import unittest

import rospy
import rostest

from p2p_nav_testing.sim_check import param
from p2p_nav_testing.sim_runs import run_sim

PKG = 'p2p_nav'


class SimSpeedup(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('sim_speedup_check')
        cls.p = staticmethod(param)
        p = param
        cls.workdir = tempfile.mkdtemp(prefix='p2p_sim_speedup_')
        base = [f'track:={p("track")}', f'seed:={p("seed")}', 'use_sim_time:=true']
        base += str(p('extra_args', '')).split()
        timeout = float(p('run_wall_timeout_s'))
        cls.runs = {}
        for sp in (1, p('speedup_fast', 5)):
            cls.runs[sp] = run_sim(base + [f'speedup:={sp}'], cls.workdir, f'speedup_{sp}',
                                   timeout)
        cls.fast = p('speedup_fast', 5)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.workdir, ignore_errors=True)

    def _summary(self, sp):
        s, log = self.runs[sp]
        if s is None:
            with open(log) as f:
                tail = f.read()[-3000:]
            self.fail(f'the run at speedup {sp} wrote no summary; end of its log:\n{tail}')
        return s

    def test_1_both_finish(self):
        for sp in (1, self.fast):
            s = self._summary(sp)
            self.assertTrue(s['finished'], f'speedup {sp}: {s}')
            self.assertTrue(s['stopped_after_end'], f'speedup {sp}: {s}')
            self.assertLessEqual(s['cross_track']['max_abs_error_m'],
                                 float(self.p('max_error_m')))

    def test_2_same_result(self):
        a, b = self._summary(1), self._summary(self.fast)
        ca, cb = a['cross_track'], b['cross_track']
        print(f'MEASURED speedup 1: max {ca["max_abs_error_m"]:.4f} m RMS '
              f'{ca["rms_error_m"]:.4f} m time {a["time_s"]} s; speedup {self.fast}: max '
              f'{cb["max_abs_error_m"]:.4f} m RMS {cb["rms_error_m"]:.4f} m time '
              f'{b["time_s"]} s; first motion {b["scored_from_s"] - a["scored_from_s"]:+.2f} s '
              f'later', flush=True)
        self.assertAlmostEqual(ca['max_abs_error_m'], cb['max_abs_error_m'],
                               delta=float(self.p('tol_max_error_m')))
        self.assertAlmostEqual(ca['rms_error_m'], cb['rms_error_m'],
                               delta=float(self.p('tol_rms_m')))
        self.assertAlmostEqual(a['time_s'], b['time_s'], delta=float(self.p('tol_time_s')))
        # the first motion's sim time (both clocks start at sim.yaml's start_time_unix_s):
        # the start gate (fake_robot ~wait_for_advertised) keeps it from growing with the
        # speedup
        self.assertAlmostEqual(a['scored_from_s'], b['scored_from_s'],
                               delta=float(self.p('tol_start_s')))
        self.assertAlmostEqual(a['distance_driven_m'], b['distance_driven_m'], delta=0.1)


if __name__ == '__main__':
    rostest.rosrun(PKG, 'sim_speedup_check', SimSpeedup, sys.argv)
