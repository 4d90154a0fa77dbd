#!/usr/bin/env python3
"""Checker of a live nudge (sim_nudge.test): mid-run the line is shifted sideways through
dynamic_reconfigure (point_creator ``line_offset_m``), as a user corrects a line recorded
a little off, and the robot moves over to the shifted line without a jump.

Once the ground-truth station passes ``nudge_at_m`` the checker sets ``line_offset_m`` to
``offset_m`` (dynamic_reconfigure.client, as rqt_reconfigure does). Asserted, against the
ORIGINAL track (the first reference_path):

* the republished reference_path is the original shifted by ``offset_m`` to the left, point
  for point (``path_tol_m``; the field line is straight);
* target_point: before the change it lies on the track, after it ``offset_m`` left of it
  (``target_tol_m``), no step between two targets is sideways by more than
  ``offset_m + target_tol_m``, and at the change the target is not searched again (its
  station moves by at most ``max_target_station_step_m``);
* the robot's ground-truth lateral offset, averaged from ``settle_m`` after the change to
  ``end_margin_m`` before the end, exceeds its mean over the ``before_m`` before the change
  (the plant's standing offset) by ``offset_m`` (``shift_tol_m``), is ``offset_m``
  (``settled_tol_m``), and never exceeds that mean + ``offset_m`` by more than
  ``max_overshoot_m`` after the change;
* the run finishes.

Params (<param> in the .test): those above and ``wall_timeout_s``.
"""
import sys
import threading
import time
import unittest

import dynamic_reconfigure.client
import numpy as np
import rospy
import rostest
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Path

from p2p_nav_core.geo.polyline import Polyline
from p2p_nav_testing.sim_check import SimRecorder, param, wait_connected

PKG = 'p2p_nav'


class SimNudge(unittest.TestCase):
    rec = None

    @classmethod
    def setUpClass(cls):
        rospy.init_node('sim_nudge_check')
        cls.lock = threading.Lock()
        cls.targets = []        # (receipt t, x, y), in the order received
        cls.paths = []          # every reference_path, as (N, 2)
        sub = rospy.Subscriber('target_point', PointStamped, cls._on_target, queue_size=200,
                               tcp_nodelay=True)
        rospy.Subscriber('reference_path', Path, cls._on_path, queue_size=5)    # latched
        cls.connected = wait_connected([sub])      # before the clock starts
        cls.rec = SimRecorder()
        cls.offset = float(param('offset_m'))
        wall = float(param('wall_timeout_s'))
        deadline = time.monotonic() + wall
        cls.n_targets_before = None
        cls.t_change = None
        cls.reply = None
        nudge_at = float(param('nudge_at_m'))
        if cls.rec.wait_for(lambda: cls._station() >= nudge_at, wall):
            client = dynamic_reconfigure.client.Client('point_creator', timeout=10.0)
            with cls.lock:
                cls.n_targets_before = len(cls.targets)
            cls.t_change = rospy.get_rostime().to_sec()
            cls.reply = client.update_configuration({'line_offset_m': cls.offset})
            client.close()
        cls.ended = cls.rec.wait_summary(max(1.0, deadline - time.monotonic()))

    @classmethod
    def _station(cls):
        """Ground-truth station of the latest sample (called under the recorder's lock)."""
        if cls.rec.path_xy is None or not cls.rec.truth or not cls.paths:
            return -1.0
        _t, x, y, _v = cls.rec.truth[-1]
        return Polyline(cls.paths[0]).project(x, y).along_track_m

    @classmethod
    def _on_target(cls, m):
        with cls.lock:
            cls.targets.append((rospy.get_rostime().to_sec(), m.point.x, m.point.y))

    @classmethod
    def _on_path(cls, m):
        pts = np.array([(p.pose.position.x, p.pose.position.y) for p in m.poses])
        with cls.lock:
            cls.paths.append(pts)

    def setUp(self):
        self.assertIsNotNone(self.t_change, 'the robot never reached nudge_at_m')
        self.line = Polyline(self.paths[0])

    def test_1_finishes(self):
        self.assertTrue(self.connected, 'target_point never connected')
        self.assertTrue(self.ended, 'sim_monitor published no summary: the run did not end')
        s = self.rec.summary
        self.assertTrue(s['finished'], f'track not finished: {s}')
        self.assertEqual(s['reason'], 'complete')
        self.assertAlmostEqual(self.reply['line_offset_m'], self.offset, delta=1e-9)

    def test_2_path_republished_shifted(self):
        with self.lock:
            paths = list(self.paths)
        self.assertGreaterEqual(len(paths), 2, 'reference_path was not republished')
        new = paths[-1]
        self.assertEqual(new.shape, paths[0].shape)
        lateral = self.line.project_many(new)['cross_track_m']
        moved = np.hypot(*(new - paths[0]).T)
        print(f'MEASURED republished path: lateral {lateral.min():+.5f} .. '
              f'{lateral.max():+.5f} m, moved {moved.min():.5f} .. {moved.max():.5f} m',
              flush=True)
        tol = float(param('path_tol_m'))
        self.assertLessEqual(np.max(np.abs(lateral - self.offset)), tol)
        self.assertLessEqual(np.max(np.abs(moved - self.offset)), tol)

    def test_3_target_moves_sideways_by_the_offset(self):
        with self.lock:
            targets = np.array(self.targets)
        k = self.n_targets_before
        self.assertGreater(k, 10, 'too few targets before the change')
        r = self.line.project_many(targets[:, 1:3])
        lat, station = r['cross_track_m'], r['along_track_m']
        shifted = np.nonzero(lat > self.offset / 2)[0]
        self.assertTrue(len(shifted), 'no target on the shifted line')
        j = int(shifted[0])             # the first target on the shifted line
        self.assertGreaterEqual(j, k, 'a shifted target before the change')
        self.assertGreater(len(targets) - j, 10, 'too few targets after the change')
        tol = float(param('target_tol_m'))
        steps = np.abs(np.diff(lat))
        print(f'MEASURED target lateral before {lat[:j].min():+.5f} .. {lat[:j].max():+.5f} '
              f'm, after {lat[j:].min():+.5f} .. {lat[j:].max():+.5f} m; largest sideways '
              f'step {steps.max():.5f} m; at the change (targets {j - 1} -> {j}, {j - k} '
              f'in flight) sideways {lat[j] - lat[j - 1]:+.5f} m, along '
              f'{station[j] - station[j - 1]:+.4f} m', flush=True)
        # a step function: on the track until the change, on the shifted line from then on
        self.assertLessEqual(np.max(np.abs(lat[:j])), tol)
        self.assertLessEqual(np.max(np.abs(lat[j:] - self.offset)), tol)
        self.assertLessEqual(steps.max(), self.offset + tol)
        # the same target, moved: not searched again (one cycle's advance at most)
        self.assertLessEqual(abs(station[j] - station[j - 1]),
                             float(param('max_target_station_step_m')))

    def test_4_robot_settles_on_the_shifted_line(self):
        a = self.rec.truth_array()
        r = self.line.project_many(a[:, 1:3])
        t, s, lat = a[:, 0], r['along_track_m'], r['cross_track_m']
        t_end = self.rec.complete_t if self.rec.complete_t is not None else t[-1]
        k_change = int(np.searchsorted(t, self.t_change))
        s_change = s[k_change]
        settle = float(param('settle_m'))
        before_m = float(param('before_m'))
        end = self.line.length_m - float(param('end_margin_m'))
        moving = t >= self.rec.first_motion_t()
        before = lat[moving & (t < self.t_change) & (s >= s_change - before_m)]
        after = lat[(t > self.t_change) & (t <= t_end) & (s >= s_change + settle) & (s <= end)]
        self.assertGreater(len(before), 50)
        self.assertGreater(len(after), 50)
        b, m = float(np.mean(before)), float(np.mean(after))
        peak = float(np.max(lat[(t > self.t_change) & (t <= t_end)]))
        print(f'MEASURED change at station {s_change:.2f} m; lateral before (last {before_m} '
              f'm) mean {b:+.4f} m; from {s_change + settle:.2f} to {end:.2f} m mean '
              f'{m:+.4f} m, range {after.min():+.4f} .. {after.max():+.4f} m; shift '
              f'{m - b:+.4f} m; peak after the change {peak:+.4f} m', flush=True)
        bins = np.arange(np.floor(s_change), np.ceil(end))
        per_m = [f'{x:.0f}:{np.mean(lat[(s >= x) & (s < x + 1) & moving]):+.3f}' for x in bins
                 if np.any((s >= x) & (s < x + 1) & moving)]
        print('MEASURED lateral per metre from the change: ' + ' '.join(per_m), flush=True)
        # moved over by the offset, from the standing offset it had (the plant's)
        self.assertLessEqual(abs(m - b - self.offset), float(param('shift_tol_m')))
        # near the shifted line, i.e. the standing offset again
        self.assertLessEqual(abs(m - self.offset), float(param('settled_tol_m')))
        # no large overshoot on the way
        self.assertLessEqual(peak, b + self.offset + float(param('max_overshoot_m')))


if __name__ == '__main__':
    rostest.rosrun(PKG, 'sim_nudge_check', SimNudge, sys.argv)
