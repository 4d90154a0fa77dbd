#!/usr/bin/env python3
"""Checker of a sim run started mid-track (sim_start_nearest.test): fake_robot places the
robot ``start_station_m`` along the track, point_creator (``start_at: nearest``) locks on
ahead of it, and the robot drives on to the end instead of back to point 0.

Asserted, on ground truth and point_creator's own outputs:

* the run finishes (track_complete, the monitor's stop check) within ``max_time_s``;
* the first ground-truth station is ``expected_start_station_m`` (+- ``start_tol_m``);
* the first target_point lies ahead of the start, at most ``max_first_target_ahead_m``;
* the station never goes back by more than ``max_back_m`` (running maximum minus station);
* the max / RMS cross-track error from the first motion to the end stay within
  ``max_error_m`` / ``max_rms_m``, and the scored part reaches ``end_slack_m`` from the end.

Params (<param> in the .test): those above and ``wall_timeout_s``.
"""
import sys
import threading
import unittest

import numpy as np
import rospy
import rostest
from geometry_msgs.msg import PointStamped

from p2p_nav_core.geo.polyline import Polyline
from p2p_nav_testing.sim_check import SimRecorder, param, wait_connected

PKG = 'p2p_nav'


class SimStartNearest(unittest.TestCase):
    rec = None

    @classmethod
    def setUpClass(cls):
        rospy.init_node('sim_start_nearest_check')
        cls.lock = threading.Lock()
        cls.targets = []        # (t, x, y) of target_point, in the order received
        sub = rospy.Subscriber('target_point', PointStamped, cls._on_target, queue_size=100)
        # before SimRecorder: the clock starts once it is connected, and the first target
        # is what test_2 checks
        cls.connected = wait_connected([sub])
        cls.rec = SimRecorder()
        cls.ended = cls.rec.wait_summary(float(param('wall_timeout_s')))

    @classmethod
    def _on_target(cls, m):
        with cls.lock:
            cls.targets.append((m.header.stamp.to_sec(), m.point.x, m.point.y))

    def stations(self, t1=None):
        """(t, station, cross-track) of every ground-truth sample up to ``t1``."""
        a = self.rec.truth_array()
        if t1 is not None:
            a = a[a[:, 0] <= t1]
        r = Polyline(self.rec.path_xy).project_many(a[:, 1:3])
        return a[:, 0], r['along_track_m'], r['cross_track_m']

    def test_1_finishes(self):
        self.assertTrue(self.ended, 'sim_monitor published no summary: the run did not end')
        s = self.rec.summary
        self.assertTrue(s['finished'], f'track not finished: {s}')
        self.assertEqual(s['reason'], 'complete')
        self.assertTrue(s['stopped_after_end'], 'the robot did not stop after the end')
        self.assertLessEqual(s['time_s'], float(param('max_time_s')))
        print(f"MEASURED time {s['time_s']} s, monitor start_station_m "
              f"{s.get('start_station_m')} m", flush=True)

    def test_2_starts_mid_track_and_never_goes_back(self):
        self.assertTrue(self.ended)
        self.assertTrue(self.connected, 'target_point never connected: the first '
                        'targets may be lost')
        self.assertIsNotNone(self.rec.path_xy, 'no reference_path received')
        t, s, _ = self.stations(self.rec.complete_t)
        start = float(param('expected_start_station_m'))
        self.assertAlmostEqual(s[0], start, delta=float(param('start_tol_m', 0.05)))
        back = float(np.max(np.maximum.accumulate(s) - s))
        print(f'MEASURED first station {s[0]:.3f} m, last {s[-1]:.3f} m, largest step '
              f'back {back:.4f} m', flush=True)
        self.assertLessEqual(back, float(param('max_back_m')))
        with self.lock:
            targets = list(self.targets)
        self.assertTrue(targets, 'no target_point received')
        line = Polyline(self.rec.path_xy)
        first = line.project(targets[0][1], targets[0][2]).along_track_m
        print(f'MEASURED first target {first:.3f} m along the track', flush=True)
        self.assertGreater(first, s[0], 'the first target is behind the start')
        self.assertLessEqual(first - s[0], float(param('max_first_target_ahead_m')))
        tg = np.array([line.project(x, y).along_track_m for _, x, y in targets])
        self.assertGreaterEqual(tg.min(), s[0], 'a target behind the start was sent')

    def test_3_cross_track_error(self):
        self.assertTrue(self.ended)
        r = self.rec
        st = r.error_stats(r.first_motion_t(), r.complete_t)
        print(f'MEASURED max {st.max_abs_error_m:.4f} m RMS {st.rms_error_m:.4f} m p95 '
              f'{st.p95_abs_error_m:.4f} m covered {st.covered_fraction:.3f}', flush=True)
        self.assertLessEqual(st.max_abs_error_m, float(param('max_error_m')))
        self.assertLessEqual(st.rms_error_m, float(param('max_rms_m')))
        _, s, _ = self.stations(r.complete_t)
        self.assertGreaterEqual(s[-1], st.track_length_m - float(param('end_slack_m', 1.0)))


if __name__ == '__main__':
    rostest.rosrun(PKG, 'sim_start_nearest_check', SimStartNearest, sys.argv)
