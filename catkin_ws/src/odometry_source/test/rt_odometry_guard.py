#!/usr/bin/env python3
"""rostest: an injected exception in odometry_source's cycle -> zero on cmd_vel, a fatal log
with the traceback, and exit code 1 (the node runner's internal error)."""
import os
import signal
import subprocess
import tempfile
import time

import rospy
import rostest
from std_msgs.msg import String

from rt_odometry_source import OdometrySourceTest
from sensor_msgs.msg import NavSatFix


class OdometryGuardTest(OdometrySourceTest):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('rt_odometry_guard')
        cls.p = {k: rospy.get_param('~' + k) for k in (
            'datum_lat', 'datum_lon', 'pos_x', 'pos_y', 'angle', 'omega', 'x_e', 'y_e',
            'theta_e', 'expected_v', 'expected_omega', 'cmd_tol', 'wait_s',
            'max_zero_after_s', 'expected_exit_code')}
        cls.p['angle_delay_s'] = 0.0

    # the parent's tests are not run here
    test_eq5_command_and_zero_cases = None
    test_bad_parameters_exit_non_zero = None

    def test_injected_fault_stops_and_exits_with_the_internal_error_code(self):
        p = self.p
        log = tempfile.TemporaryFile(mode='w+')
        proc = subprocess.Popen(['rosrun', 'odometry_source', 'odometry_source',
                                 '__name:=odometry_source', '_fault_injection:=true'],
                                stdout=log, stderr=subprocess.STDOUT, text=True,
                                start_new_session=True)
        try:
            self._start_fakes()         # waits for the node's fix subscriber
            inject = rospy.Publisher('/odometry_source/inject_fault', String, queue_size=1,
                                     latch=True)
            datum = NavSatFix()
            datum.latitude, datum.longitude = p['datum_lat'], p['datum_lon']
            self.datum_pub.publish(datum)
            self._expect_eq5('driving before the fault')
            self._wait_for(lambda: inject.get_num_connections() > 0, 'the inject subscriber')
            t_inject = time.monotonic()
            inject.publish(String(data='test'))
            rc = proc.wait(timeout=p['wait_s'])
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        log.seek(0)
        out = log.read()
        print(out[-3000:], flush=True)
        self.assertEqual(rc, p['expected_exit_code'], f'exit code {rc}:\n{out[-2000:]}')
        self.assertIn('InjectedFault', out)
        self.assertIn('Traceback', out)
        self.assertIn('exiting with code 1', out)
        with self.lock:
            after = [(t, c) for t, c in self.cmds if t >= t_inject]
        self.assertTrue(after, 'no cmd_vel after the injection')
        zeros = [t for t, c in after if c == (0.0, 0.0)]
        self.assertTrue(zeros, f'no zero after the fault: {after[-3:]}')
        first_zero = zeros[0]
        late = [c for t, c in after if t > first_zero and c != (0.0, 0.0)]
        self.assertEqual(late, [], 'driven again after the zero')
        self.assertEqual(after[-1][1], (0.0, 0.0), 'the last command was not zero')
        print(f'MEASURED zero {first_zero - t_inject:.3f} s (wall) after the injection, '
              f'exit code {rc}', flush=True)
        self.assertLess(first_zero - t_inject, p['max_zero_after_s'])


if __name__ == '__main__':
    rostest.rosrun('odometry_source', 'odometry_guard', OdometryGuardTest)
