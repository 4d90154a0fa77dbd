#!/usr/bin/env python3
"""rostest: drive_controller cmd_vel -> DAC pair, and its three stop paths timed as the worst
of N trials (ROS time from this test's publish of the last / bad / stop message to the
receipt of the first [0, 0] on steering_topic): cmd_vel silent, non-finite cmd_vel,
stop_topic latch (stays zero while commands keep coming, resumes on false). Then invalid
parameters: the real node started with each must exit non-zero naming the parameter.

The test owns the ROS clock (/use_sim_time true) and runs it at ~clock_rate of real time
(a quarter), so the bounds are the node's rule in ROS time while the transport and
scheduling delays of a loaded machine shrink four times against them. Times are read on
this test's clock, which is ahead of the node's, so a delay only ever counts against it."""
import subprocess
import threading
import time

import rospy
import rostest
from geometry_msgs.msg import Twist
from std_msgs.msg import Bool, Int16MultiArray

from p2p_nav_testing.harness import ClockedNodeTest

ZERO = (0, 0)


class DriveControllerTest(ClockedNodeTest):
    TEST_NODE = 'rt_drive_controller'
    SUBJECT = 'drive_controller'
    PARAMS = ('cmd_v', 'cmd_omega', 'expected_left', 'expected_right', 'cap_v', 'expected_cap',
              'wait_s', 'trials', 'cmd_rate_hz', 'node_rate_hz', 'timeout_bound_s',
              'timeout_min_s', 'nonfinite_bound_s', 'stop_bound_s', 'stop_hold_s',
              'stop_long_hold_s', 'zero_hold_s', 'bad_params', 'clock_rate')

    def setUp(self):
        self.lock = threading.Lock()
        self.msgs = []                    # (receipt time on self.clock, (left, right))
        self.cmd = None                   # Twist to keep publishing, or None
        self.last_pub = None              # self.clock time of the last cmd_vel publish
        self.teleop = None                # teleop Twist to keep publishing, or None
        self.cmd_pub = rospy.Publisher('cmd_vel', Twist, queue_size=1)
        self.teleop_pub = rospy.Publisher('teleop_cmd_vel', Twist, queue_size=1)
        self.lock_pub = rospy.Publisher('teleop_lock', Bool, queue_size=1, latch=True)
        self.stop_pub = rospy.Publisher('stop_topic', Bool, queue_size=1, latch=True)
        self.sub = rospy.Subscriber('steering_topic', Int16MultiArray, self._on_steer)
        self._running = True
        self.thread = threading.Thread(target=self._publish_loop, daemon=True)
        self.thread.start()
        self.wait_for(lambda: self.sub.get_num_connections() > 0
                       and self.cmd_pub.get_num_connections() > 0
                       and self.stop_pub.get_num_connections() > 0
                       and self.teleop_pub.get_num_connections() > 0
                       and self.lock_pub.get_num_connections() > 0, 'connections')
        self.stop_pub.publish(Bool(False))

    def tearDown(self):
        self._running = False
        self.thread.join()
        self.sub.unregister()

    # -- plumbing ---------------------------------------------------------------------------
    def _on_steer(self, msg):
        t = self.clock.now_s()
        with self.lock:
            self.msgs.append((t, tuple(msg.data)))

    def _publish_loop(self):
        period = 1.0 / self.p['cmd_rate_hz']
        while self._running and not rospy.is_shutdown():
            with self.lock:
                if self.cmd is not None:
                    self.last_pub = self.clock.now_s()
                    self.cmd_pub.publish(self.cmd)
                if self.teleop is not None:
                    self.teleop_pub.publish(self.teleop)
            time.sleep(self.clock.wall_for(period))

    def _set_cmd(self, twist):
        """Publish ``twist`` now and keep publishing it; None: stop publishing. Returns the
        time of this publish (a Twist) or of the last one (None)."""
        with self.lock:
            self.cmd = twist
            if twist is not None:
                self.last_pub = self.clock.now_s()
                self.cmd_pub.publish(twist)
            return self.last_pub

    def _set_teleop(self, twist):
        """Publish the teleop ``twist`` now and keep publishing it (None: stop); its time."""
        with self.lock:
            self.teleop = twist
            if twist is not None:
                self.teleop_pub.publish(twist)
            return self.clock.now_s()

    def _lock(self, value):
        with self.lock:
            self.lock_pub.publish(Bool(value))
            return self.clock.now_s()

    def _stop(self, value):
        with self.lock:
            t = self.clock.now_s()
            self.stop_pub.publish(Bool(value))
            return t

    def _latest(self):
        with self.lock:
            return self.msgs[-1][1] if self.msgs else None

    def _since(self, t0, t1=float('inf')):
        with self.lock:
            return [m for t, m in self.msgs if t0 <= t < t1]

    def _first(self, t0, pair, what):
        """Receipt time of the first ``pair`` received at or after ``t0`` (waits for it)."""
        found = []

        def seen():
            with self.lock:
                for t, m in self.msgs:
                    if t >= t0 and m == pair:
                        found.append(t)
                        return True
            return False
        self.wait_for(seen, lambda: f'{what}: {pair} (last {self._latest()})')
        return found[0]

    @staticmethod
    def _twist(v, w):
        t = Twist()
        t.linear.x = v
        t.angular.z = w
        return t

    def _expected(self):
        return (self.p['expected_left'], self.p['expected_right'])

    def _drive(self, what):
        """Command the test twist and wait until its DAC pair comes back."""
        t = self._set_cmd(self._twist(self.p['cmd_v'], self.p['cmd_omega']))
        return self._first(t, self._expected(), what)

    # -- tests ------------------------------------------------------------------------------
    def test_1_mapping_and_cap(self):
        p = self.p
        self.wait_for(lambda: self._latest() == ZERO, 'zero before any cmd_vel')
        self._drive('DAC pair of the command')
        t = self._set_cmd(self._twist(p['cap_v'], 0.0))
        self._first(t, (p['expected_cap'], p['expected_cap']), 'capped DAC pair')
        self._set_cmd(None)

    def test_2_silent_cmd_vel_worst_of_n(self):
        p = self.p
        lat = []
        for k in range(p['trials']):
            t_seen = self._drive(f'trial {k}: DAC pair')
            t_last = self._set_cmd(None)
            # zeros of the previous trial may still arrive until the pair is seen
            t_zero = self._first(max(t_last, t_seen), ZERO, f'trial {k}: zero after silence')
            lat.append(t_zero - t_last)
            # a gap in cmd_vel shorter than the timeout must not zero the output
            self.assertGreater(lat[-1], p['timeout_min_s'],
                               f'trial {k}: zeroed {lat[-1]:.3f} s after the last cmd_vel')
            self.clock.sleep_at_rate(p['zero_hold_s'], 1.0)
            self.assertEqual(set(self._since(t_zero)), {ZERO},
                             f'trial {k}: not zero after the timeout')
        self.record_latencies('cmd_vel silent', lat)
        self.assertLess(max(lat), p['timeout_bound_s'],
                        f'silence -> zero: worst {max(lat):.3f} s of {lat}')

    def test_3_non_finite_cmd_vel_worst_of_n(self):
        p = self.p
        lat = []
        for k in range(p['trials']):
            self._drive(f'trial {k}: DAC pair')
            bad = (self._twist(float('nan'), p['cmd_omega']) if k % 2 == 0
                   else self._twist(p['cmd_v'], float('inf')))
            t_bad = self._set_cmd(bad)            # and keep sending it
            t_zero = self._first(t_bad, ZERO, f'trial {k}: zero on a non-finite cmd_vel')
            lat.append(t_zero - t_bad)
            self.clock.sleep_at_rate(p['zero_hold_s'], 1.0)
            self.assertEqual(set(self._since(t_zero)), {ZERO},
                             f'trial {k}: output while non-finite commands arrive')
        self._set_cmd(None)
        self.record_latencies('non-finite cmd_vel', lat)
        self.assertLess(max(lat), p['nonfinite_bound_s'],
                        f'non-finite -> zero: worst {max(lat):.4f} s of {lat}')

    def test_4_stop_latch_worst_of_n(self):
        p = self.p
        lat, release = [], []
        for k in range(p['trials']):
            self._drive(f'trial {k}: DAC pair before stop')
            t_stop = self._stop(True)
            t_zero = self._first(t_stop, ZERO, f'trial {k}: zero on stop_topic')
            lat.append(t_zero - t_stop)
            # longer than cmd_timeout_s once, so the latch is not mistaken for the timeout
            hold = p['stop_long_hold_s'] if k == 0 else p['stop_hold_s']
            self.clock.sleep_at_rate(hold, 1.0)   # non-zero cmd_vel keeps arriving
            t_rel = self._stop(False)
            held = self._since(t_zero, t_rel)
            self.assertGreaterEqual(len(held), int(0.5 * hold * p['node_rate_hz']),
                                    f'trial {k}: steering_topic went silent while stopped')
            self.assertEqual(set(held), {ZERO},
                             f'trial {k}: non-zero output while stop_topic is true')
            t_resume = self._first(t_rel, self._expected(),
                                   f'trial {k}: DAC pair after releasing stop')
            release.append(t_resume - t_rel)
        self._set_cmd(None)
        self.record_latencies('stop_topic true', lat)
        self.record_latencies('stop_topic false -> resumed (not bounded)', release)
        self.assertLess(max(lat), p['stop_bound_s'],
                        f'stop -> zero: worst {max(lat):.4f} s of {lat}')

    def test_6_teleop_over_the_autopilot(self):
        """While teleop_lock is true the autopilot's non-zero cmd_vel is not heard: no
        teleop command yet, a teleop zero, a silent teleop all give zero (never the
        autopilot's pair), a teleop command drives, stop_topic beats it; unlocked, the
        autopilot drives again. Each switch at once (within stop_bound_s)."""
        p = self.p
        autopilot = self._expected()                      # cmd_vel keeps arriving
        teleop = (p['expected_cap'], p['expected_cap'])  # a pair the autopilot never gives
        self._drive('the autopilot drives')
        t = self._lock(True)                              # locked, no teleop command yet
        t_zero = self._first(t, ZERO, 'zero once teleop holds the lock')
        at_once = {'lock, no teleop command': t_zero - t}
        self.clock.sleep_at_rate(p['zero_hold_s'], 1.0)
        self.assertEqual(set(self._since(t_zero)), {ZERO}, 'the autopilot drove while locked')
        t = self._set_teleop(self._twist(p['cap_v'], 0.0))
        self._first(t, teleop, 'the teleop command drives')
        t = self._set_teleop(self._twist(0.0, 0.0))
        at_once['teleop zero'] = self._first(t, ZERO, 'teleop zero') - t
        t = self._set_teleop(self._twist(p['cap_v'], 0.0))
        self._first(t, teleop, 'teleop drives again')
        t = self._stop(True)
        at_once['stop_topic over teleop'] = self._first(t, ZERO, 'stop over teleop') - t
        t = self._stop(False)
        self._first(t, teleop, 'teleop after the stop is released')
        t_last = self._set_teleop(None)                   # teleop goes silent, still locked
        t_zero = self._first(t_last, ZERO, 'zero when teleop goes silent')
        self.clock.sleep_at_rate(p['zero_hold_s'], 1.0)
        self.assertEqual(set(self._since(t_zero)), {ZERO},
                         'a silent teleop gave control to the autopilot')
        t = self._lock(False)
        t_back = self._first(t, autopilot, 'the autopilot drives again after the hand-back')
        at_once['hand-back'] = t_back - t
        self._set_cmd(None)
        print('MEASURED teleop: ' + ', '.join(f'{k} {v:.4f} s' for k, v in at_once.items())
              + f'; silent teleop -> zero {t_zero - t_last:.3f} s', flush=True)
        for what, dt in at_once.items():
            self.assertLess(dt, p['stop_bound_s'], f'{what}: {dt:.4f} s')
        self.assertGreater(t_zero - t_last, p['timeout_min_s'])
        self.assertLess(t_zero - t_last, p['timeout_bound_s'])

    def test_5_bad_parameters_exit_non_zero(self):
        for k, case in enumerate(self.p['bad_params']):
            name, value, words = case['param'], case['value'], case['expect']
            args = [f'_{name}:={value}'] + [f'_{n}:={v}' for n, v in
                                            case.get('with', {}).items()]
            proc = subprocess.run(['rosrun', 'drive_controller', 'drive_controller',
                                   f'__name:=dc_bad_{k}_{name}', *args],
                                  capture_output=True, text=True, timeout=30)
            out = proc.stdout + proc.stderr
            self.assertNotEqual(proc.returncode, 0, f'~{name}:={value} accepted: {out}')
            self.assertIn(words, out, f'~{name}:={value}: message does not name it')


if __name__ == '__main__':
    rostest.rosrun('drive_controller', 'drive_controller_dac', DriveControllerTest)
