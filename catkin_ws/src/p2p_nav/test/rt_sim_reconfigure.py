#!/usr/bin/env python3
"""Two live gain changes in a recorded sim run, found again by evaluate_run.

sim_reconfigure.test: dynparam set at two stations, then evaluate_run --plot on the bag.
"""
import glob
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import unittest

import rosnode
import rospy
import rostest
import yaml
from std_msgs.msg import String

from odometry_source.msg import RunStatus

PKG = 'p2p_nav'
REPO = pathlib.Path(__file__).resolve().parents[4]
EVALUATE = REPO / 'scripts' / 'evaluate_run'
#: evaluate_run's line per change:
#: "<run>: at 5.83 m along the track (t 21.4 s into the run) node: k2 ..."
CHANGE_LINE = re.compile(r': at (?P<station>[-0-9.]+) m along the track '
                         r'\(t [-0-9.]+ s into the run\) '
                         r'(?P<node>\S+): (?P<text>.*)$')


class SimReconfigure(unittest.TestCase):

    def setUp(self):
        rospy.init_node('sim_reconfigure_check')
        self.status = None
        self.cond = threading.Condition()
        rospy.Subscriber('run_status', RunStatus, self._on_status, queue_size=10)

    def _on_status(self, msg):
        with self.cond:
            self.status = msg
            self.cond.notify_all()

    def _wait_fraction(self, fraction, deadline):
        """The run_status once the robot is driving past ``fraction`` of the track."""
        with self.cond:
            while True:
                s = self.status
                if s is not None and s.state == 'driving' and s.fraction >= fraction:
                    return s
                left = deadline - time.monotonic()
                if left <= 0 or rospy.is_shutdown():
                    self.fail(f'the robot never drove past {fraction:.0%} of the track; last '
                              f'run_status: {s}')
                self.cond.wait(min(left, 0.5))

    def _status_after(self, stamp, deadline):
        """The first run_status stamped at or after ``stamp`` (rospy.Time)."""
        with self.cond:
            while True:
                s = self.status
                if s is not None and s.header.stamp >= stamp:
                    return s
                left = deadline - time.monotonic()
                if left <= 0 or rospy.is_shutdown():
                    self.fail(f'no run_status after {stamp.to_sec():.2f}; last: {s}')
                self.cond.wait(min(left, 0.5))

    def _dynparam(self, setting):
        name, value = setting.split()
        node = rospy.resolve_name('odometry_source')
        out = subprocess.run(['rosrun', 'dynamic_reconfigure', 'dynparam', 'set', node, name,
                              value], capture_output=True, text=True, timeout=30)
        self.assertEqual(out.returncode, 0, f'dynparam set {node} {name} {value}: '
                                             f'{out.stdout}{out.stderr}')
        return name, float(value)

    def test_two_live_changes_are_placed_along_the_track(self):
        wall = float(rospy.get_param('~wall_timeout_s', 120.0))
        tol = float(rospy.get_param('~tol_station_m', 0.3))
        deadline = time.monotonic() + wall
        typed = []
        for which in ('first', 'second'):
            status = self._wait_fraction(float(rospy.get_param(f'~{which}_fraction')), deadline)
            name, value = self._dynparam(rospy.get_param(f'~{which}'))
            # the change took effect before dynparam returned: before the next status
            after = self._status_after(rospy.get_rostime(), deadline)
            typed.append((status.station_m, after.station_m, name, value))
        summary = rospy.wait_for_message('sim_summary', String,
                                         timeout=max(1.0, deadline - time.monotonic()))
        summary = yaml.safe_load(summary.data)
        self.assertTrue(summary['finished'], summary)

        time.sleep(1.0)                                   # the last messages into the bag
        recorder = rospy.resolve_name('record_run')
        bag_dir = rospy.get_param(recorder + '/bag_dir')
        self.addCleanup(shutil.rmtree, bag_dir, True)
        rosnode.kill_nodes([recorder])                    # closes the bag
        end = time.monotonic() + 30.0
        while time.monotonic() < end and (glob.glob(os.path.join(bag_dir, '*.active'))
                                          or not glob.glob(os.path.join(bag_dir, '*.bag'))):
            time.sleep(0.2)
        bags = sorted(glob.glob(os.path.join(bag_dir, '*.bag')))
        self.assertEqual(len(bags), 1, bags)

        plot_dir = tempfile.mkdtemp(prefix='p2p_sim_reconfigure_plot_')
        self.addCleanup(shutil.rmtree, plot_dir, True)
        plot = os.path.join(plot_dir, 'run.png')
        out = subprocess.run([sys.executable, str(EVALUATE), '--bag', bags[0], '--plot', plot],
                             capture_output=True, text=True, timeout=120)
        print(out.stdout, out.stderr, sep='\n', flush=True)
        self.assertEqual(out.returncode, 0, out.stderr)
        self.assertGreater(os.path.getsize(plot), 10000, 'no plot written')

        found = [m for m in map(CHANGE_LINE.search, out.stdout.splitlines()) if m]
        self.assertEqual(len(found), 2, f'evaluate_run listed {len(found)} changes, not 2:\n'
                                        f'{out.stdout}')
        stations = [float(m['station']) for m in found]
        self.assertLess(stations[0], stations[1], 'the changes are not in track order')
        for m, station, (typed_at, done_at, name, value) in zip(found, stations, typed):
            print(f'MEASURED {name} -> {value:g} typed at station {typed_at:.2f} m, dynparam '
                  f'done by {done_at:.2f} m, placed by evaluate_run at {station:.2f} m',
                  flush=True)
            self.assertTrue(m['node'].endswith('odometry_source'), m.group(0))
            self.assertRegex(m['text'], rf'^{name} [0-9.]+ -> {value:g}$')
            self.assertGreaterEqual(station, typed_at - 0.1)   # not before it was typed
            self.assertLessEqual(station, done_at + tol)       # nor after it was done


if __name__ == '__main__':
    rostest.rosrun(PKG, 'sim_reconfigure', SimReconfigure)
