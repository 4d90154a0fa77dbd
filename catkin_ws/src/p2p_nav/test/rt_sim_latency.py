#!/usr/bin/env python3
"""Fixes fused at their stamps: a receiver latency costs no accuracy.

Two runs of the same sim (p2p_nav_testing.sim_runs): fake_robot's gps_latency_s at 0 and at
~latency_s, everything else as config/sim.yaml; reach_rs_driver stamps each fix with its
GNSS time (sim.launch), odometry_source fuses it at that stamp. The error against ground
truth with the latency must be no larger than without it, beyond the noise of one run
(~tol_max_error_m, ~tol_rms_m).
"""
import os
import shutil
import sys
import tempfile
import unittest

import rospy
import rostest
import yaml

from p2p_nav_testing.sim_check import param
from p2p_nav_testing.sim_runs import run_sim

PKG = 'p2p_nav'


class SimLatency(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('sim_latency_check')
        cls.workdir = tempfile.mkdtemp(prefix='p2p_sim_latency_')
        with open(param('sim_config')) as f:
            sim = yaml.safe_load(f)
        base = [f'track:={param("track")}', f'seed:={param("seed")}',
                f'speedup:={param("speedup")}']
        cls.latencies = (0.0, float(param('latency_s')))
        cls.runs = {}
        for lat in cls.latencies:
            path = os.path.join(cls.workdir, f'sim_{lat:g}.yaml')
            with open(path, 'w') as f:
                yaml.safe_dump(dict(sim, gps_latency_s=lat), f)
            cls.runs[lat] = run_sim(base + [f'sim_config:={path}'], cls.workdir,
                                    f'latency_{lat:g}', float(param('run_wall_timeout_s')))

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.workdir, ignore_errors=True)

    def summary(self, lat):
        s, log = self.runs[lat]
        if s is None:
            with open(log) as f:
                self.fail(f'latency {lat} s: no summary; end of its log:\n{f.read()[-3000:]}')
        self.assertTrue(s['finished'] and s['stopped_after_end'], f'latency {lat} s: {s}')
        return s['cross_track']

    def test_latency_costs_no_accuracy(self):
        a, b = (self.summary(lat) for lat in self.latencies)
        print(f'MEASURED gps_latency_s 0: max {a["max_abs_error_m"]:.4f} m RMS '
              f'{a["rms_error_m"]:.4f} m; gps_latency_s {self.latencies[1]:g}: max '
              f'{b["max_abs_error_m"]:.4f} m RMS {b["rms_error_m"]:.4f} m', flush=True)
        self.assertLessEqual(b['max_abs_error_m'],
                             a['max_abs_error_m'] + float(param('tol_max_error_m')))
        self.assertLessEqual(b['rms_error_m'], a['rms_error_m'] + float(param('tol_rms_m')))


if __name__ == '__main__':
    rostest.rosrun(PKG, 'sim_latency_check', SimLatency, sys.argv)
