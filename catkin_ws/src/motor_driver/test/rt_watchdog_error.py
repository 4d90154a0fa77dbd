#!/usr/bin/env python3
"""rostest: an unexpected exception in motor_driver's watchdog timer writes the safe state
(DAC 0, stop pins asserted) and shuts the node down (roslaunch then respawns it)."""
import time
import unittest

import rospy
import rostest

from motor_driver.node import MotorDriverNode
from p2p_nav_runtime.node import Runtime


class WatchdogErrorTest(unittest.TestCase):
    def test_error_in_the_timer_stops_the_motors_and_the_node(self):
        rospy.init_node('rt_motor_driver_watchdog_error')
        bound_s = float(rospy.get_param('~max_shutdown_s'))
        runtime = Runtime('rt_motor_driver_watchdog_error', rospy)
        node = MotorDriverNode(runtime)          # reads ~dry_run true from the .test
        runtime.bind(node)
        runtime.start()                          # its timers, as the node runner does
        writes = []
        report = node.driver._on_output

        def record(out):
            writes.append((out.dac_a, out.dac_b, node.driver.is_safe))
            report(out)

        node.driver._on_output = record
        # driving: a command the watchdog would keep for 100 s
        node.driver.command(200, 180, rospy.get_rostime().to_sec() + 100.0)
        self.assertEqual(writes[-1][:2], (200, 180))
        self.assertFalse(node.driver.is_safe)

        def bug(_now_s):
            raise TypeError('injected bug')

        node.driver.tick = bug
        t0 = time.monotonic()
        while not rospy.is_shutdown() and time.monotonic() - t0 < 5.0:
            time.sleep(0.005)
        elapsed = time.monotonic() - t0
        self.assertTrue(rospy.is_shutdown(), 'the node kept running without its watchdog')
        self.assertLess(elapsed, bound_s)
        self.assertEqual(writes[-1], (0, 0, True), f'last write {writes[-1]}')


if __name__ == '__main__':
    rostest.rosrun('motor_driver', 'watchdog_error', WatchdogErrorTest)
