#!/usr/bin/env python3
"""scripts/heading_check recovers a sim run's known IMU heading bias (heading_check.test)."""
import glob
import json
import math
import os
import shutil
import subprocess
import sys
import time
import unittest

import numpy as np
import rosbag
import rosnode
import rospy
import rostest
import yaml
from std_msgs.msg import String

from p2p_nav_core.estimation import heading_check as hc
from p2p_nav_core.estimation.imu import yaw_from_quaternion
from p2p_nav_core.runs.heading_bag import read_heading_series

PKG = 'p2p_nav'


def _script():
    """scripts/heading_check of this checkout."""
    path = os.path.realpath(__file__)       # <repo>/catkin_ws/src/p2p_nav/test/...
    for _ in range(6):
        path = os.path.dirname(path)
        candidate = os.path.join(path, 'scripts', 'heading_check')
        if os.path.isfile(candidate):
            return candidate
    raise AssertionError('scripts/heading_check not found above ' + __file__)


def _truth_offset(bag, source):
    """The mean of IMU yaw - true heading (ground_truth) on the samples heading_check uses."""
    s = read_heading_series(bag)
    gt = []
    with rosbag.Bag(bag) as b:
        for _, m, _ in b.read_messages(topics=[rospy.resolve_name('ground_truth')]):
            q = m.pose.pose.orientation
            gt.append((m.header.stamp.to_sec(), yaw_from_quaternion(q.w, q.x, q.y, q.z)))
    gt = np.array(gt)
    if source == 'vel':
        course = hc.course_from_velocity(s.vel_t_s, s.vel_east_mps, s.vel_north_mps)
    else:
        from p2p_nav_core.geo.geodesy import LocalFrame
        f = LocalFrame(s.fix_lat_deg[0], s.fix_lon_deg[0])
        course = hc.course_from_positions(s.fix_t_s, *f.to_local(s.fix_lat_deg, s.fix_lon_deg))
    idx = np.concatenate(hc.straight_segments(course, (s.imu_t_s, s.imu_yaw_rad)))
    t = 0.5 * (course.t0_s[idx] + course.t1_s[idx])
    d = (np.interp(t, s.imu_t_s, np.unwrap(s.imu_yaw_rad))
         - np.interp(t, gt[:, 0], np.unwrap(gt[:, 1])))
    return float(np.mean(hc.wrap_angles(d)))


class HeadingCheck(unittest.TestCase):

    def test_the_known_bias_is_recovered(self):
        rospy.init_node('heading_check_check')
        wall = float(rospy.get_param('~wall_timeout_s', 90.0))
        bias = float(rospy.get_param('~bias_rad'))
        tol = math.radians(float(rospy.get_param('~tolerance_deg', 0.5)))
        sigmas = float(rospy.get_param('~sigmas', 3.0))
        self.assertAlmostEqual(rospy.get_param('fake_robot/imu_heading_bias_rad'), bias)
        msg = rospy.wait_for_message('sim_summary', String, timeout=wall)
        summary = yaml.safe_load(msg.data)
        self.assertTrue(summary['finished'], summary)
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
        bags = glob.glob(os.path.join(bag_dir, '*.bag'))
        self.assertEqual(len(bags), 1, bags)
        script = _script()
        for source in ('vel', 'fix'):
            r = subprocess.run([sys.executable, script, bags[0], '--source', source, '--json'],
                               capture_output=True, text=True, timeout=60)
            self.assertEqual(r.returncode, 0, r.stderr)
            d = json.loads(r.stdout)
            truth = _truth_offset(bags[0], source)
            print(f'MEASURED {source}: bias {d["bias_deg"]:+.3f} deg +- '
                  f'{d["std_error_deg"]:.3f} ({d["n_samples"]} samples, {d["n_blocks"]} '
                  f'blocks, {d["straight_s"]:.1f} s straight); IMU - ground truth on those '
                  f'samples {math.degrees(truth):+.3f} deg; yaw_offset_rad '
                  f'{d["yaw_offset_rad"]:+.5f}', flush=True)
            self.assertEqual(d['yaw_offset_used_rad'], 0.0)     # sim.launch's imu_driver
            self.assertLess(abs(d['bias_rad'] - bias), tol, d)
            self.assertLess(abs(d['bias_rad'] - truth), sigmas * d['std_error_rad'], d)
            # the offset to set cancels the bias: negative here, ENU = IMU yaw + offset
            self.assertLess(d['yaw_offset_rad'], 0.0)
            self.assertAlmostEqual(d['yaw_offset_rad'], -d['bias_rad'], places=9)
        # the text output carries the line to paste
        r = subprocess.run([sys.executable, script, bags[0]], capture_output=True, text=True,
                           timeout=60)
        self.assertEqual(r.returncode, 0, r.stderr)
        lines = [ln for ln in r.stdout.splitlines() if ln.startswith('  yaw_offset_rad: ')]
        self.assertEqual(len(lines), 1, r.stdout)
        self.assertLess(float(lines[0].split(':')[1]), 0.0)


if __name__ == '__main__':
    rostest.rosrun(PKG, 'heading_check', HeadingCheck)
