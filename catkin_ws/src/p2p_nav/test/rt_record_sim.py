#!/usr/bin/env python3
"""A recorded sim run evaluates, from its bag, to the sim's own summary (record_sim.test)."""
import glob
import os
import shutil
import time
import unittest

import rosnode
import rospy
import rostest
import yaml
from std_msgs.msg import String

from p2p_nav_core.runs.bagio import read_bag_run
from p2p_nav_core.runs.run import evaluate_run, make_run

PKG = 'p2p_nav'


class RecordSim(unittest.TestCase):

    def test_bag_reproduces_the_sim_summary(self):
        rospy.init_node('record_sim_check')
        wall = float(rospy.get_param('~wall_timeout_s', 100.0))
        tol = float(rospy.get_param('~tolerance_m', 0.001))
        same_tol = float(rospy.get_param('~same_window_tolerance_m', 1e-4))
        msg = rospy.wait_for_message('sim_summary', String, timeout=wall)
        summary = yaml.safe_load(msg.data)
        self.assertTrue(summary['finished'], summary)
        sim = summary['cross_track']
        time.sleep(1.0)                       # the last messages into the bag
        recorder = rospy.resolve_name('record_run')
        bag_dir = rospy.get_param(recorder + '/bag_dir')
        self.addCleanup(shutil.rmtree, bag_dir, True)
        rosnode.kill_nodes([recorder])
        end = time.monotonic() + 30.0
        while time.monotonic() < end and (glob.glob(os.path.join(bag_dir, '*.active'))
                                          or not glob.glob(os.path.join(bag_dir, '*.bag'))):
            time.sleep(0.2)
        time.sleep(1.0)
        self.assertEqual(glob.glob(os.path.join(bag_dir, '*.active')), [])
        bags = sorted(glob.glob(os.path.join(bag_dir, '*_track_18mm_line_*.bag')))
        self.assertGreaterEqual(len(bags), 2, bags)       # ~50 sim s, split every 20 s
        prefix = bags[0][:-len('_0.bag')]
        self.assertTrue(os.path.isfile(prefix + '_params.yaml'))
        with open(prefix + '_params.yaml') as f:
            params = yaml.safe_load(f)
        self.assertIn('k1', params['odometry_source'])    # the run's parameters are there

        # 1. The same samples: the bag, untrimmed, cut to the ground_truth stamps that
        #    sim_monitor scored, has every one of them and gives its figures (the summary
        #    rounds to 0.01 mm; the bag goes through lat/lon and back).
        raw = read_bag_run(prefix, trim_at_complete=False)
        self.assertEqual(raw.topic, rospy.resolve_name('ground_truth'))
        self.assertIsNotNone(raw.track_latlon, 'no reference_path in the bag')
        t0, t1 = summary['scored_from_s'], summary['scored_to_s']
        # fake_robot held the clock until the recorder was connected: it saw the standstill
        self.assertLess(raw.stamps_s[0], t0, 'the bag begins after the first motion')
        keep = (raw.stamps_s >= t0) & (raw.stamps_s <= t1)
        window = make_run('scored window', raw.latlon[keep], raw.stamps_s[keep], raw.source,
                          raw.topic, raw.track_latlon)
        w = evaluate_run(window.track_latlon, window).stats
        print(f'MEASURED bag on the scored window [{t0:.3f}, {t1:.3f}] s: max '
              f'{w.max_abs_error_m:.5f} RMS {w.rms_error_m:.5f} n {w.n_samples}; sim_monitor: '
              f'max {sim["max_abs_error_m"]} RMS {sim["rms_error_m"]} n {sim["n_samples"]}',
              flush=True)
        self.assertEqual(w.n_samples, sim['n_samples'],
                         'the bag and sim_monitor do not hold the same ground_truth samples')
        for key in ('max_abs_error_m', 'rms_error_m', 'mean_abs_error_m', 'track_length_m'):
            self.assertAlmostEqual(getattr(w, key), sim[key], delta=same_tol, msg=key)

        # 2. What a user gets from the bag alone (scripts/evaluate_run): trimmed at the
        #    bag's own receipt times, which differ from sim_monitor's by the two
        #    subscribers' delays, so the last samples may differ.
        run = read_bag_run(prefix)                        # the whole split set
        ev = evaluate_run(run.track_latlon, run)
        s = ev.stats
        print(f'MEASURED bag, trimmed by itself: max {s.max_abs_error_m:.5f} RMS '
              f'{s.rms_error_m:.5f} n {s.n_samples}', flush=True)
        self.assertAlmostEqual(s.max_abs_error_m, sim['max_abs_error_m'], delta=tol)
        self.assertAlmostEqual(s.rms_error_m, sim['rms_error_m'], delta=tol)
        self.assertAlmostEqual(s.mean_abs_error_m, sim['mean_abs_error_m'], delta=tol)
        self.assertAlmostEqual(s.track_length_m, sim['track_length_m'], delta=tol)
        self.assertAlmostEqual(ev.duration_s, summary['time_s'], delta=0.5)


if __name__ == '__main__':
    rostest.rosrun(PKG, 'record_sim', RecordSim)
