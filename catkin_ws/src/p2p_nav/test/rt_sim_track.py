#!/usr/bin/env python3
"""Checker of a whole sim run (launch/sim.launch): the robot finishes the track, its
ground-truth cross-track error stays within the tolerances of the .test file, and at the
end it stops and stays stopped.

Params (<param> in the .test): wall_timeout_s (limit to wait for the run, wall s),
max_error_m, max_rms_m (after settle_distance_m along the track, default 0),
min_covered_fraction (0.9), max_time_s (sim s from the first motion to track_complete;
0 = no check), stop_hold_s (sim s to watch after track_complete; 0 = only the monitor's
check), stop_settle_s (sim s allowed to come to rest, 1.5), stopped_speed_mps (0.01),
max_drift_m (0.02), max_zero_delay_s (sim s from track_complete to the first zero cmd_vel,
0.5); the clean end of line, when max_end_offset_m is set: where the robot stands at the
end against the last point along the track (|offset| <= max_end_offset_m), its speed over
the last 0.2 s before track_complete (<= max_end_speed_mps: it slowed down) and how far it
went back along the track after track_complete (<= max_reversal_m, 0.005); turning in
place, when min_pivots or max_pivots is set: the number of pivots (runs of cmd_vel with
v = 0 and |omega| >= 0.5 rad/s) lies within them; a field (a track made by make_track
--field), when field_track_file is set: the coverage of the inner field by the ground-truth
path swept at the implement width (p2p_nav_core.geo.field.coverage, the same as
evaluate_run --field) is at least min_coverage, every swath and turn was driven (the
path's sections reach the last one), and every swath's cross-track error after 1 m of
settling is at most max_swath_error_m; the closed loop, when loop_agreement_rel and
loop_agreement_abs_m are set: the ROS-free loop on the same parameters and seed gives the
same max and RMS within that share of the graph's or that many metres; with loop_band_seeds
N as well, the graph's max and RMS lie instead inside the band of the loop's over seeds
1..N, widened by that share and those metres (for a plant so sensitive that a fix reaching
odometry_source a cycle later makes the graph's run another draw: the calibrated twin).
"""
import math
import sys
import unittest

import numpy as np

import rospy
import rostest

from sensor_msgs.msg import NavSatFix

from p2p_nav_core.geo.field import coverage, parse_field_header, track_sections
from p2p_nav_core.geo.geodesy import LocalFrame
from p2p_nav_testing.sim_check import SimRecorder, param

PKG = 'p2p_nav'


class SimTrack(unittest.TestCase):
    rec = None

    @classmethod
    def setUpClass(cls):
        rospy.init_node('sim_track_check')
        cls.rec = SimRecorder()
        cls.ended = cls.rec.wait_summary(float(param('wall_timeout_s')))
        cls.hold = float(param('stop_hold_s', 0.0))
        if cls.ended and cls.hold > 0 and cls.rec.complete_t is not None:
            cls.rec.wait_sim_time(cls.rec.complete_t + cls.hold, float(param('wall_timeout_s')))

    def test_1_finishes(self):
        r = self.rec
        self.assertTrue(self.ended, 'sim_monitor published no summary: the run did not end')
        s = r.summary
        self.assertTrue(s['finished'], f'track not finished: {s}')
        self.assertEqual(s['reason'], 'complete')
        self.assertIsNotNone(r.complete_t, 'track_complete never became true')
        self.assertTrue(s['stopped_after_end'], 'sim_monitor saw the robot still moving '
                                                'after the end of the track')
        max_time = float(param('max_time_s', 0.0))
        if max_time > 0:
            self.assertLessEqual(s['time_s'], max_time)

    def test_2_cross_track_error(self):
        r = self.rec
        self.assertTrue(self.ended)
        self.assertIsNotNone(r.path_xy, 'no reference_path received')
        settle = float(param('settle_distance_m', 0.0))
        st = r.error_stats(r.first_motion_t(), r.complete_t, min_along_m=settle)
        rospy.loginfo('sim_track_check: after %.1f m: max %.4f m, RMS %.4f m, p95 %.4f m, '
                      'covered %.3f', settle, st.max_abs_error_m, st.rms_error_m,
                      st.p95_abs_error_m, st.covered_fraction)
        print(f'MEASURED after {settle} m: max {st.max_abs_error_m:.4f} m RMS '
              f'{st.rms_error_m:.4f} m p95 {st.p95_abs_error_m:.4f} m '
              f'time {r.summary.get("time_s")} s', flush=True)
        self.assertLessEqual(st.max_abs_error_m, float(param('max_error_m')))
        self.assertLessEqual(st.rms_error_m, float(param('max_rms_m')))
        self.assertGreaterEqual(st.covered_fraction,
                                float(param('min_covered_fraction', 0.9)) - settle / st.track_length_m)
        if settle == 0.0:
            # sim_monitor computed the same statistics from the same ground truth
            m = r.summary['cross_track']
            self.assertAlmostEqual(m['max_abs_error_m'], st.max_abs_error_m, delta=0.005)
            self.assertAlmostEqual(m['rms_error_m'], st.rms_error_m, delta=0.005)

    def test_3_stays_stopped(self):
        if self.hold <= 0:
            self.skipTest('stop_hold_s is 0: only the monitor\'s stop check')
        r = self.rec
        self.assertTrue(self.ended)
        tc = r.complete_t
        settle = float(param('stop_settle_s', 1.5))
        t_end = r.truth_array()[-1, 0]
        self.assertGreaterEqual(t_end, tc + self.hold - 0.1, 'did not watch long enough')
        v = r.max_speed(tc + settle, tc + self.hold)
        drift = r.displacement(tc + settle, tc + self.hold)
        print(f'MEASURED after the end: max speed {v:.5f} m/s, drift {drift:.5f} m over '
              f'{self.hold - settle:.1f} s', flush=True)
        self.assertLess(v, float(param('stopped_speed_mps', 0.01)))
        self.assertLess(drift, float(param('max_drift_m', 0.02)))
        # in the order received: from the first zero received after track_complete on,
        # every command is zero (cmd_vel and track_complete come on two connections, so
        # the receipt times of the last commands before the zero can pass tc)
        late = r.cmds_from_first_zero(tc)
        self.assertGreater(len(late), 0, 'no zero cmd_vel after the end')
        t_zero = late[0, 0] - tc
        print(f'MEASURED first zero cmd_vel {t_zero:.3f} s (sim) after track_complete',
              flush=True)
        self.assertLessEqual(t_zero, float(param('max_zero_delay_s', 0.5)))
        self.assertGreater(len(late), 10, 'cmd_vel not kept up after the end (zero expected)')
        bad = late[(abs(late[:, 1]) >= 1e-9) | (abs(late[:, 2]) >= 1e-9)]
        self.assertEqual(len(bad), 0, f'{len(bad)} non-zero cmd_vel after the end, first '
                                      f'(s after the end, v, omega): '
                                      f'{[(round(t - tc, 3), v, w) for t, v, w in bad[:3]]}')

    def test_4_end_of_line(self):
        if not rospy.has_param('~max_end_offset_m'):
            self.skipTest('max_end_offset_m not set')
        limit = param('max_end_offset_m')
        r = self.rec
        self.assertTrue(self.ended)
        tc = r.complete_t
        a, b = r.path_xy[-2], r.path_xy[-1]
        u = (b - a) / math.hypot(*(b - a))
        truth = r.truth_array()
        along = (truth[:, 1] - b[0]) * u[0] + (truth[:, 2] - b[1]) * u[1]
        after = along[truth[:, 0] >= tc]
        offset = float(along[-1])
        back = float(np.max(np.maximum.accumulate(after) - after)) if len(after) else 0.0
        v_end = r.max_speed(tc - 0.2, tc)
        v_before = r.max_speed(tc - 3.0, tc - 2.0)
        print(f'MEASURED end of line: stopped {offset:+.4f} m from the last point along the '
              f'track, {v_end:.3f} m/s over the last 0.2 s before the end ({v_before:.3f} '
              f'm/s 2-3 s before), {back:.4f} m back after it', flush=True)
        self.assertLessEqual(abs(offset), float(limit))
        self.assertLessEqual(v_end, float(param('max_end_speed_mps', 0.3)))
        self.assertLessEqual(back, float(param('max_reversal_m', 0.005)))

    def test_5_pivots(self):
        if not (rospy.has_param('~min_pivots') or rospy.has_param('~max_pivots')):
            self.skipTest('min_pivots / max_pivots not set')
        c = self.rec.cmd_array()
        pivot = (c[:, 1] == 0.0) & (np.abs(c[:, 2]) >= 0.5)
        starts = np.nonzero(pivot & ~np.concatenate([[False], pivot[:-1]]))[0]
        lengths = []
        for i in starts:
            j = i
            while j + 1 < len(c) and pivot[j + 1]:
                j += 1
            lengths.append(c[j, 0] - c[i, 0])
        print(f'MEASURED pivots: {len(starts)}, durations (sim s) '
              f'{[round(x, 2) for x in lengths]}', flush=True)
        lo = int(param('min_pivots', 0)) if rospy.has_param('~min_pivots') else 0
        hi = int(param('max_pivots')) if rospy.has_param('~max_pivots') else len(starts)
        self.assertGreaterEqual(len(starts), lo)
        self.assertLessEqual(len(starts), hi)

    def test_6_field(self):
        if not rospy.has_param('~field_track_file'):
            self.skipTest('field_track_file not set')
        self.assertTrue(self.ended)
        with open(param('field_track_file'), encoding='utf-8') as f:
            text = f.read()
        boundary, headland_m, width_m = parse_field_header(text)
        self.assertIsNotNone(boundary, 'the track has no # field header')
        sections = track_sections(text)
        datum = rospy.wait_for_message('map_datum', NavSatFix, timeout=10.0)
        frame = LocalFrame(datum.latitude, datum.longitude)
        bx, by = frame.to_local(boundary[:, 0], boundary[:, 1])
        truth = self.rec.truth_array()
        moving = np.nonzero(np.abs(truth[:, 3]) > 0.01)[0]
        driven = truth[moving[0]:, 1:3] if len(moving) else truth[:, 1:3]
        track = self.rec.path_xy
        self.assertEqual(len(track), sections[-1].stop, 'reference_path is not the file')
        cov = coverage(np.column_stack([bx, by]), headland_m, width_m, driven, sections, track)
        reached = int(np.max(cov.assigned)) if len(cov.assigned) else -1
        worst = max(s.max_abs_error_m for s in cov.swaths)
        print(f'MEASURED field: covered {100 * cov.covered_fraction:.2f} % of the inner '
              f'field ({cov.skipped_area_m2:.3f} m2 skipped, {cov.overlap_area_m2:.3f} m2 '
              f'overlap), {len(cov.swaths)} swaths, {cov.n_turns} turns, last section '
              f'reached {reached + 1} of {len(sections)}; swath max after settling '
              + ', '.join(f'{s.max_abs_error_m:.3f}' for s in cov.swaths)
              + ' m (RMS ' + ', '.join(f'{s.rms_error_m:.3f}' for s in cov.swaths) + ')',
              flush=True)
        self.assertEqual(reached, len(sections) - 1, 'not every swath and turn was driven')
        self.assertGreaterEqual(cov.covered_fraction, float(param('min_coverage')))
        self.assertLessEqual(worst, float(param('max_swath_error_m')))

    def test_7_agrees_with_the_closed_loop(self):
        """The ROS-free closed loop (p2p_nav_core.sim.closed_loop) on this run's own
        parameters (read back from the parameter server) and seed gives the same max and
        RMS as the graph, within loop_agreement_rel of the graph's or loop_agreement_abs_m,
        whichever is larger; with loop_band_seeds, the graph's lie inside the loop's band
        over those seeds, widened the same way."""
        if not rospy.has_param('~loop_agreement_rel'):
            self.skipTest('loop_agreement_rel not set')
        self.assertTrue(self.ended)
        from p2p_nav import loop_setup
        nodes = ('fake_robot', 'point_creator', 'odometry_source', 'drive_controller',
                 'imu_driver', 'reach_rs_driver')
        over = {n: rospy.get_param(n, {}) for n in nodes}
        track, seed = over['fake_robot']['track_file'], int(over['fake_robot'].get('seed', 0))
        band_seeds = int(param('loop_band_seeds', 0))
        band = list(range(1, band_seeds + 1))
        seeds = sorted(set(band) | {seed})      # the run's own seed, for the comparison
        loops = {}
        for s in seeds:
            summary, _ = loop_setup.run(track, s, over)
            self.assertTrue(summary['finished'], f'the closed loop (seed {s}) did not finish: '
                                                 f'{summary}')
            loops[s] = dict(summary['cross_track'], time_s=summary['time_s'])
        rel, abs_m = float(param('loop_agreement_rel')), float(param('loop_agreement_abs_m'))
        graph, loop = self.rec.summary['cross_track'], loops[seed]
        print('MEASURED graph / closed loop (seed %d): max %.4f / %.4f m, RMS %.4f / %.4f m, '
              'time %s / %s s' % (seed, graph['max_abs_error_m'], loop['max_abs_error_m'],
                                  graph['rms_error_m'], loop['rms_error_m'],
                                  self.rec.summary['time_s'], loop['time_s']), flush=True)
        for key in ('max_abs_error_m', 'rms_error_m'):
            if not band_seeds:
                self.assertLessEqual(abs(loop[key] - graph[key]),
                                     max(rel * graph[key], abs_m),
                                     f'{key}: graph {graph[key]}, closed loop {loop[key]}')
                continue
            values = [loops[s][key] for s in band]
            low = min(min(values) * (1 - rel), min(values) - abs_m)
            high = max(max(values) * (1 + rel), max(values) + abs_m)
            print(f'MEASURED {key}: graph {graph[key]:.4f}, the loop over seeds 1-{band_seeds} '
                  f'{min(values):.4f}-{max(values):.4f} (median {np.median(values):.4f}), '
                  f'band {low:.4f}-{high:.4f}', flush=True)
            self.assertTrue(low <= graph[key] <= high,
                            f'{key}: graph {graph[key]:.4f} outside {low:.4f}-{high:.4f}, the '
                            f'closed loop over seeds 1-{band_seeds} ({min(values):.4f}-'
                            f'{max(values):.4f}) widened by {rel:.0%} or {abs_m} m')


if __name__ == '__main__':
    rostest.rosrun(PKG, 'sim_track_check', SimTrack, sys.argv)
