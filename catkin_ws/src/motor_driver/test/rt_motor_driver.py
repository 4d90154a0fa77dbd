#!/usr/bin/env python3
"""rostest: motor_driver (dry run) seen through its latched ~output (motor_driver/MotorOutput).

steering_topic [left, right] -> those DAC codes, not safe; steering_topic silent -> safe
(both codes 0, all four stop lines asserted) before the bound, worst of N trials, ROS time
from this test's last publish to the write of the first safe output (its header.stamp); a
message without exactly two values -> safe at once; out-of-range values clamped to the
DAC's full scale with the sign as direction; the safe state written at shutdown (SIGINT);
invalid parameters refused naming the parameter.

The test owns the ROS clock (/use_sim_time true) and runs it at ~clock_rate of real time
(a quarter), so the bounds are the node's rule in ROS time while the transport and
scheduling delays of a loaded machine shrink four times against them."""
import signal
import subprocess
import threading
import time

import rospy
import rostest
from std_msgs.msg import Int16MultiArray

from motor_driver.msg import MotorOutput
from p2p_nav_testing.harness import ClockedNodeTest

STOPS = ('stop_front_left', 'stop_front_right', 'stop_rear_left', 'stop_rear_right')
ROLES = sorted(('enable', 'dir_front_left', 'dir_front_right', 'dir_rear_left',
                'dir_rear_right') + STOPS)


def levels(msg):
    return dict(zip(msg.pin_roles, list(msg.pin_levels)))


def is_safe(msg):
    return msg.safe and msg.dac_left == 0 and msg.dac_right == 0


class Rig:
    """A steering_topic publisher (repeating at a rate) and an ~output recorder."""

    def __init__(self, steering_topic, output_topic, rate_hz, clock):
        self.lock = threading.Lock()
        self.clock = clock
        # (write time, MotorOutput): the write time is the output's header.stamp, the ROS
        # time at which motor_driver wrote it, so the latencies below end when the DAC was
        # written, not when this test happened to receive the report of it. Publish times
        # are ROS time too, read on the test's clock.
        self.outputs = []
        self.data = None                  # list to keep publishing, or None
        self.last_pub = None
        self.period_s = 1.0 / rate_hz
        self.pub = rospy.Publisher(steering_topic, Int16MultiArray, queue_size=1)
        self.sub = rospy.Subscriber(output_topic, MotorOutput, self._on_output)
        self._running = True
        self.thread = threading.Thread(target=self._loop, daemon=True)
        self.thread.start()

    def close(self):
        self._running = False
        self.thread.join()
        self.sub.unregister()
        self.pub.unregister()

    def _on_output(self, msg):
        t = msg.header.stamp.to_sec()
        with self.lock:
            self.outputs.append((t, msg))

    def _loop(self):
        while self._running and not rospy.is_shutdown():
            with self.lock:
                if self.data is not None:
                    self.last_pub = self.clock.now_s()
                    self.pub.publish(Int16MultiArray(data=self.data))
            time.sleep(self.clock.wall_for(self.period_s))

    def send(self, data, repeat=True):
        """Publish ``data`` now (and keep publishing it if ``repeat``); None: stop. Returns
        the time of this publish, or of the last one (None)."""
        with self.lock:
            self.data = list(data) if (data is not None and repeat) else None
            if data is not None:
                self.last_pub = self.clock.now_s()
                self.pub.publish(Int16MultiArray(data=list(data)))
            return self.last_pub

    def since(self, t0):
        with self.lock:
            return [(t, m) for t, m in self.outputs if t >= t0]

    def mark(self):
        """The number of outputs received so far, for :meth:`arrived_after`."""
        with self.lock:
            return len(self.outputs)

    def arrived_after(self, mark):
        with self.lock:
            return list(self.outputs[mark:])

    def latest(self):
        with self.lock:
            return self.outputs[-1][1] if self.outputs else None


class MotorDriverTest(ClockedNodeTest):
    TEST_NODE = 'rt_motor_driver'
    SUBJECT = 'motor_driver'
    PARAMS = ('output_topic', 'command', 'rate_hz', 'trials', 'timeout_bound_s', 'timeout_min_s',
              'bad_input_bound_s', 'zero_hold_s', 'wait_s', 'out_of_range', 'bad_params',
              'clock_rate')

    def setUp(self):
        self.rig = Rig('steering_topic', self.p['output_topic'], self.p['rate_hz'], self.clock)
        self.wait_for(lambda: self.rig.pub.get_num_connections() > 0
                       and self.rig.sub.get_num_connections() > 0, 'connections')

    def tearDown(self):
        self.rig.send(None)
        self.rig.close()

    def _first(self, rig, t0, pred, what, mark=None):
        """(stamp, msg) of the first output stamped at or after ``t0`` (or, with ``mark``,
        received after Rig.mark() gave it) with ``pred(msg)`` (waits for it)."""
        found = []

        def seen():
            for t, m in (rig.since(t0) if mark is None else rig.arrived_after(mark)):
                if pred(m):
                    found.append((t, m))
                    return True
            return False
        def describe():
            last = rig.latest()
            shown = None if last is None else (last.dac_left, last.dac_right, last.safe)
            return f'{what} (last output: {shown})'
        self.wait_for(seen, describe)
        return found[0]

    def _drive(self, rig, data, what):
        t = rig.send(data)
        return self._first(rig, t, lambda m: (m.dac_left, m.dac_right) == (data[0], data[1])
                           and not m.safe, what)

    # -- tests ------------------------------------------------------------------------------
    def test_1_starts_safe_and_drives(self):
        # latched: the write at start (or the latest one) is there on subscription
        self.wait_for(lambda: self.rig.latest() is not None, 'latched ~output')
        first = self.rig.since(0.0)[0][1]
        self.assertTrue(is_safe(first), first)
        self.assertEqual(list(first.pin_roles), ROLES)
        self.assertEqual({levels(first)[r] for r in STOPS}, {1})
        self.assertEqual(levels(first)['enable'], 1)
        left, right = self.p['command']
        _, m = self._drive(self.rig, [left, right], 'the command on ~output')
        # stamped in ROS time: the test's clock started at 1000 s
        self.assertGreaterEqual(m.header.stamp.to_sec(), 1000.0)
        lv = levels(m)
        self.assertEqual({lv[r] for r in STOPS}, {0}, lv)
        self.assertEqual((lv['dir_front_left'], lv['dir_rear_left']), (1, 1))    # forward
        self.assertEqual((lv['dir_front_right'], lv['dir_rear_right']), (0, 0))  # forward

    def test_2_silent_steering_worst_of_n(self):
        p = self.p
        lat = []
        for k in range(p['trials']):
            t_seen, _ = self._drive(self.rig, p['command'], f'trial {k}: command')
            t_last = self.rig.send(None)
            t_safe, _ = self._first(self.rig, max(t_last, t_seen), is_safe,
                                    f'trial {k}: safe after silence')
            lat.append(t_safe - t_last)
            self.assertGreater(lat[-1], p['timeout_min_s'],
                               f'trial {k}: stopped {lat[-1]:.3f} s after the last command')
            # before the safe state, only the command itself may have been written
            before = [m for t, m in self.rig.since(t_last) if t < t_safe]
            self.assertTrue(all((m.dac_left, m.dac_right) == tuple(p['command'])
                                for m in before), before)
        self.record_latencies('steering_topic silent', lat)
        self.assertLess(max(lat), p['timeout_bound_s'],
                        f'silence -> safe: worst {max(lat):.3f} s of {lat}')

    def test_3_wrong_length_is_safe_at_once_worst_of_n(self):
        p = self.p
        bad_inputs = ([100, 120, 5], [100], [])
        lat = []
        for k in range(p['trials']):
            self._drive(self.rig, p['command'], f'trial {k}: command')
            bad = bad_inputs[k % len(bad_inputs)]
            # the first safe output received after the send (the robot was driving): its
            # stamp is the node's clock, which follows this test's by up to a /clock
            # period, so it can be a little before t_bad
            mark = self.rig.mark()
            t_bad = self.rig.send(bad)               # and keep sending it
            t_safe, _ = self._first(self.rig, None, is_safe, f'trial {k}: safe on {bad}',
                                    mark=mark)
            lat.append(max(0.0, t_safe - t_bad))
            self.clock.sleep_at_rate(p['zero_hold_s'], 1.0)
            after = [m for _, m in self.rig.since(t_safe)]
            self.assertTrue(all(is_safe(m) for m in after),
                            f'trial {k}: driven again while {bad} arrives')
        self.record_latencies('steering_topic with 3/1/0 values', lat)
        self.assertLess(max(lat), p['bad_input_bound_s'],
                        f'wrong length -> safe: worst {max(lat):.4f} s of {lat}')

    def test_4_out_of_range_clamped_sign_is_direction(self):
        for case in self.p['out_of_range']:
            t = self.rig.send(case['data'])
            _, m = self._first(self.rig, t, lambda m, d=case['dac']: (
                m.dac_left, m.dac_right) == tuple(d), f'{case["data"]} -> DAC {case["dac"]}')
            lv = levels(m)
            self.assertEqual(lv['dir_front_left'], case['dir_left'], case)
            self.assertEqual(lv['dir_rear_left'], case['dir_left'], case)
            self.assertEqual(lv['dir_front_right'], case['dir_right'], case)
            self.assertEqual(lv['dir_rear_right'], case['dir_right'], case)
            self.assertEqual({lv[r] for r in STOPS}, {0}, case)
            self.assertFalse(m.safe, case)
        self.rig.send(None)

    def test_5_bad_parameters_exit_non_zero(self):
        for k, case in enumerate(self.p['bad_params']):
            name, value, words = case['param'], case['value'], case['expect']
            proc = subprocess.run(['rosrun', 'motor_driver', 'motor_driver',
                                   f'__name:=md_bad_{k}_{name}', '_dry_run:=true',
                                   f'_{name}:={value}'],
                                  capture_output=True, text=True, timeout=30)
            out = proc.stdout + proc.stderr
            self.assertNotEqual(proc.returncode, 0, f'~{name}:={value} accepted: {out}')
            self.assertIn(words, out, f'~{name}:={value}: message does not name it')

    def test_6_safe_state_written_at_shutdown(self):
        name = 'md_shutdown'
        proc = subprocess.Popen(['rosrun', 'motor_driver', 'motor_driver', f'__name:={name}',
                                 '_dry_run:=true', f'steering_topic:={name}_steering'],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        rig = Rig(f'{name}_steering', f'{name}/output', self.p['rate_hz'], self.clock)
        try:
            self.wait_for(lambda: rig.pub.get_num_connections() > 0
                           and rig.sub.get_num_connections() > 0, 'second motor_driver',
                           wait_s=30.0)
            t_cmd, _ = self._drive(rig, self.p['command'], 'second motor_driver: command')
            # the node stamps with its own view of the clock, a little behind this test's
            t_int = rospy.get_rostime().to_sec()
            proc.send_signal(signal.SIGINT)          # rosrun passes it on to the node
            t_safe, m = self._first(rig, t_cmd, is_safe, 'safe state at shutdown')
            self.record_latencies('SIGINT -> safe (not bounded)', [t_safe - t_int])
            self.assertEqual(proc.wait(timeout=15), 0)
        finally:
            rig.close()
            if proc.poll() is None:
                proc.kill()
                proc.wait()


if __name__ == '__main__':
    rostest.rosrun('motor_driver', 'motor_driver', MotorDriverTest)
