#!/usr/bin/env python3
"""rostest: the fault campaign (launch/faults.launch) in the running sim; every stop path of
issue 7 within its bound, as the worst of ~trials trials, no crash, no fix lost.

The bounds are <param>s of sim_faults.test (sim time, seconds):
  fix_lost_s         gps_no_fix, gps_empty_fields, gps_silent, gps_disconnect, gps_jump_long:
                     cmd_vel zero within 0.5 s (fix timeout) + one control period
  imu_s              imu_invalid: no valid IMU for 0.2 s + one control period + the service
  command_s          cmd_vel_nan, stop_topic: steering zero within one control period (plus
                     the two ROS hops of the measurement)
  kill_s             kill_odometry_source (steering zero), kill_drive_controller
                     (motor_driver safe): 0.5 s timeout + one period
  resume_s           gps_disconnect: fixes within 5 s of the server returning
  jump_error_m       gps_jump_short: the estimate never follows a 1 m jump
"""
import time
import unittest

import rospy
import rostest
import yaml
from std_msgs.msg import String

BOUNDS = {'gps_no_fix': 'fix_lost_s', 'gps_empty_fields': 'fix_lost_s',
          'gps_silent': 'fix_lost_s', 'gps_disconnect': 'fix_lost_s',
          'gps_jump_long': 'fix_lost_s', 'imu_invalid': 'imu_s', 'cmd_vel_nan': 'command_s',
          'stop_topic': 'command_s', 'kill_odometry_source': 'kill_s',
          'kill_drive_controller': 'kill_s'}


class SimFaults(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('rt_sim_faults')
        cls.results = None
        sub = rospy.Subscriber('fault_campaign/results', String, cls._on_results)
        # wall time: the campaign's length in sim time is what it measures, not a limit
        t_end = time.monotonic() + float(rospy.get_param('~wall_timeout_s'))
        while cls.results is None and time.monotonic() < t_end and not rospy.is_shutdown():
            time.sleep(0.5)
        sub.unregister()

    @classmethod
    def _on_results(cls, msg):
        cls.results = yaml.safe_load(msg.data)

    def setUp(self):
        self.assertIsNotNone(self.results, 'fault_campaign published no results in time')
        self.trials = int(rospy.get_param('~trials'))
        self.trials_of = dict(rospy.get_param('~trials_of', {}))

    def test_every_fault_ran_every_trial_without_crash_or_loss(self):
        for fault in rospy.get_param('~faults'):
            r = self.results.get(fault)
            self.assertIsNotNone(r, f'{fault}: not in the results')
            n = int(self.trials_of.get(fault, self.trials))
            if r['failures']:       # one line, the fault first (test.sh prints the first)
                self.fail(f"{fault}: failed trials: {r['failures']}")
            self.assertEqual(r['trials'], n, f'{fault}: trials run')
            self.assertEqual(r['crashes'], 0, f'{fault}: crashes')
            self.assertEqual(r['fixes_lost'], 0, f'{fault}: GPS fixes lost outside the fault')

    def test_stop_latencies(self):
        lines = []
        for fault, bound_name in BOUNDS.items():
            if fault not in self.results:
                continue
            r = self.results[fault]
            bound = float(rospy.get_param('~' + bound_name))
            worst = r['worst_latency_s']
            lines.append(f'{fault}: worst {worst} s of {len(r["latencies_s"])} (bound {bound})')
            self.assertIsNotNone(worst, f'{fault}: no stop measured')
            self.assertEqual(len(r['latencies_s']), r['trials'])
            self.assertLessEqual(worst, bound, f'{fault}: worst stop latency {worst} s '
                                               f'> {bound} s; all: {r["latencies_s"]}')
        print('\n'.join(lines))

    def test_fault_specific_behaviour(self):
        res = self.results
        extras = {}
        for fault, r in res.items():
            for d in r['details']:
                for k, v in d.items():
                    if isinstance(v, (int, float)) and not isinstance(v, bool) \
                            and k != 'latency_s':
                        key = f'{fault}.{k}'
                        extras[key] = (min(extras.get(key, (v, v))[0], v),
                                       max(extras.get(key, (v, v))[1], v))
        print('per-trial figures (min, max): ' + ', '.join(
            f'{k} {lo:g}..{hi:g}' for k, (lo, hi) in sorted(extras.items())))
        if 'gps_jump_short' in res:
            for d in res['gps_jump_short']['details']:
                # a 1 m jump for 0.15 s: rejected, the robot keeps driving on the prediction
                self.assertEqual(d['zero_commands'], 0, f'short jump stopped the robot: {d}')
                self.assertLess(d['max_estimate_error_m'],
                                float(rospy.get_param('~jump_error_m')), d)
        if 'gps_jump_long' in res:
            for d in res['gps_jump_long']['details']:
                # stopped until the filter re-initialised (max_rejected_s 1.0 after the
                # first rejected fix, 0.5 s before the stop) and 3 fixes agreed
                self.assertGreaterEqual(d['held_zero_s'],
                                        float(rospy.get_param('~min_jump_hold_s')), d)
                # the jump back (the filter had re-initialised on the displaced fixes)
                self.assertLessEqual(d['back_latency_s'],
                                     float(rospy.get_param('~fix_lost_s')), d)
        if 'gps_disconnect' in res:
            for d in res['gps_disconnect']['details']:
                self.assertLessEqual(d['resume_s'], float(rospy.get_param('~resume_s')), d)
        if 'stop_topic' in res:
            for d in res['stop_topic']['details']:
                self.assertEqual(d['nonzero_while_stopped'], 0, d)
                self.assertGreater(d['steering_while_stopped'], 3, d)   # it kept publishing
                self.assertEqual(d['cmd_vel_nonzero_while_stopped'], 0, d)   # odometry too
        if 'imu_invalid' in res:
            kinds = {d['imu_kind'] for d in res['imu_invalid']['details']}
            self.assertEqual(len(kinds), min(5, res['imu_invalid']['trials']), kinds)


if __name__ == '__main__':
    rostest.rosrun('p2p_nav', 'sim_faults', SimFaults)
