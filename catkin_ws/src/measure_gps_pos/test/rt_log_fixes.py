#!/usr/bin/env python3
"""rostest: measure_gps_pos writes every published fix to ~log_file, skips NO_FIX / NaN.

The script starts the node itself (rosrun, with a fresh temporary ~log_file), once with
~with_stamp false and once true, publishes fixes on `fix` and checks the file content."""
import math
import os
import shutil
import signal
import subprocess
import tempfile
import time
import unittest

import rospy
import rostest
from sensor_msgs.msg import NavSatFix, NavSatStatus

from p2p_nav_core.geo.waypoints import load_waypoints

PKG = 'measure_gps_pos'


def make_fix(lat, lon, status, stamp):
    msg = NavSatFix()
    msg.header.stamp = stamp
    msg.header.frame_id = 'gps'
    msg.status.status = status
    msg.status.service = NavSatStatus.SERVICE_GPS
    msg.latitude, msg.longitude, msg.altitude = lat, lon, 60.0
    return msg


class TestLogFixes(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('rt_log_fixes')
        cls.wait_s = rospy.get_param('~wait_s')
        cls.n = rospy.get_param('~fixes')
        cls.pub = rospy.Publisher('fix', NavSatFix, queue_size=100)
        cls.tmp = tempfile.mkdtemp(prefix='measure_gps_pos_')

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def wait_for(self, pred, what):
        deadline = time.monotonic() + self.wait_s
        while time.monotonic() < deadline:
            if pred():
                return
            time.sleep(0.05)
        self.fail(f'timed out waiting for {what}')

    def run_logger(self, name, with_stamp):
        path = os.path.join(self.tmp, f'{name}.log')
        proc = subprocess.Popen(['rosrun', PKG, PKG, f'__name:={name}', f'_log_file:={path}',
                                 f'_with_stamp:={"true" if with_stamp else "false"}'])
        try:
            self.wait_for(lambda: self.pub.get_num_connections() > 0, 'the logger subscribing')
            sent = []
            for i in range(self.n):
                stamp = rospy.Time(1534241730 + i, 250_000_000)
                lat, lon = 50.982449595 + 1e-6 * i, 3.77793531333 + 2e-6 * i
                self.pub.publish(make_fix(lat, lon, NavSatStatus.STATUS_GBAS_FIX, stamp))
                sent.append((lat, lon, stamp))
                if i == 2:   # a no-fix and a NaN fix in between: no line for either
                    self.pub.publish(make_fix(math.nan, math.nan, NavSatStatus.STATUS_NO_FIX,
                                              stamp))
                    self.pub.publish(make_fix(math.nan, 3.7, NavSatStatus.STATUS_FIX, stamp))
                time.sleep(0.05)
            # flushed per line: the file is complete while the node is still running
            self.wait_for(lambda: os.path.exists(path) and
                          open(path).read().count('\n') >= self.n, f'{self.n} lines')
            time.sleep(0.3)
            self.assertIsNone(proc.poll(), 'the logger exited')
            lines = open(path).read().splitlines()
        finally:
            proc.send_signal(signal.SIGINT)
            proc.wait(self.wait_s)
        self.assertEqual(len(lines), self.n, 'a NO_FIX / NaN fix was written')
        for line, (lat, lon, stamp) in zip(lines, sent):
            cols = line.split(',')
            self.assertEqual(float(cols[0]), lat)
            self.assertEqual(float(cols[1]), lon)
            if with_stamp:
                self.assertEqual(len(cols), 3)
                self.assertEqual(cols[2], f'{stamp.secs}.{stamp.nsecs:09d}')
            else:
                self.assertEqual(len(cols), 2)
        track = load_waypoints(path, extra_columns=1)
        self.assertEqual(len(track), self.n)
        return path

    def test_lat_lon(self):
        self.run_logger('logger_plain', with_stamp=False)

    def test_with_stamp(self):
        self.run_logger('logger_stamped', with_stamp=True)

    def test_missing_log_file_exits_nonzero(self):
        proc = subprocess.run(['rosrun', PKG, PKG, '__name:=logger_no_file'],
                              capture_output=True, text=True, timeout=self.wait_s)
        self.assertEqual(proc.returncode, 2)
        self.assertIn('~log_file', proc.stdout + proc.stderr)


if __name__ == '__main__':
    rostest.rosrun(PKG, 'rt_log_fixes', TestLogFixes)
