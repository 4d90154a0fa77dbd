"""drive_controller node: cmd_vel (geometry_msgs/Twist) -> std_msgs/Int16MultiArray
[left, right] DAC values on steering_topic, at ~rate_hz.

Parameters: :mod:`drive_controller.config` (wheel track, DAC fit and cap, reverse, command
timeout, rate; defaults = config/robot.yaml, docs/interfaces.md).

Safety: stop_topic true latches zero until false (published at once); a non-finite command
gives zero at once; no cmd_vel gives zero at the last tick before the command is
~cmd_timeout_s old (stale when age + 1/~rate_hz > ~cmd_timeout_s, since a published value
is held until the next tick); the shutdown's zero is latched for good.
"""
import math
import threading

import rospy
from geometry_msgs.msg import Twist
from std_msgs.msg import Bool, Int16MultiArray

from drive_controller.config import read_config
from drive_controller.mapping import ZERO, dac_pair, select_command


class DriveControllerNode:
    """cmd_vel in, [left, right] DAC values out at ~rate_hz; zero when unsure."""

    def __init__(self, runtime):
        self.cfg = cfg = read_config(runtime.params)
        self.period_s = cfg.period_s

        self._lock = threading.Lock()
        self._cmd = None            # latest (v, omega)
        self._cmd_stamp = None      # its receipt time (ROS time)
        self._stopped = False
        self._closing = False       # set by safe_output: zero until the process ends
        self._last_reason = None

        self.pub = rospy.Publisher('steering_topic', Int16MultiArray, queue_size=1)
        # tcp_nodelay: a command is not held back by Nagle's algorithm (the stop path)
        rospy.Subscriber('cmd_vel', Twist, self._on_cmd, queue_size=1, tcp_nodelay=True)
        rospy.Subscriber('stop_topic', Bool, self._on_stop, queue_size=10, tcp_nodelay=True)
        self._publish(ZERO)
        self.timer = runtime.timer(self.period_s, self._on_timer)
        fit = cfg.fit
        rospy.loginfo('drive_controller: track %.3f m, DAC = %.4g*v %+.4g capped at %d, '
                      'reverse %s, cmd timeout %.2f s, %.1f Hz', cfg.wheel_track_m,
                      fit.gain_per_mps, fit.offset, fit.dac_max,
                      'allowed' if cfg.allow_reverse else 'off', cfg.cmd_timeout_s,
                      cfg.rate_hz)

    # Every publication happens under the lock, so a stop or a bad command can never be
    # overtaken by a timer tick computed just before it.
    def _on_cmd(self, msg):
        cmd = (msg.linear.x, msg.angular.z)
        finite = all(math.isfinite(c) for c in cmd)
        with self._lock:
            self._cmd = cmd
            self._cmd_stamp = rospy.get_rostime()
            if not finite:
                self._publish(ZERO)         # at once, not at the next tick
        if not finite:
            rospy.logwarn_throttle(2.0, f'drive_controller: non-finite cmd_vel {cmd}: '
                                        'output zero')

    def _on_stop(self, msg):
        stop = bool(msg.data)
        with self._lock:
            changed = self._stopped != stop
            self._stopped = stop
            if stop:
                self._publish(ZERO)
        if changed:
            rospy.loginfo('drive_controller: stop_topic %s',
                          'true: output latched at zero' if stop else 'false: released')

    def _on_timer(self, _event):
        now = rospy.get_rostime()
        with self._lock:
            stamp = self._cmd_stamp
            age = (now - stamp).to_sec() if stamp is not None else float('inf')
            cmd, reason = select_command(self._cmd, age, self.cfg.cmd_timeout_s,
                                         self._stopped or self._closing, self.period_s)
            if cmd is None:
                self._publish(ZERO)
            else:
                self._publish(dac_pair(cmd[0], cmd[1], self.cfg.fit, self.cfg.wheel_track_m,
                                       self.cfg.allow_reverse))
        if reason != self._last_reason and reason:
            rospy.loginfo('drive_controller: zero output: %s', reason)
        self._last_reason = reason

    def _publish(self, pair):
        self.pub.publish(Int16MultiArray(data=[int(pair[0]), int(pair[1])]))

    def safe_output(self):
        """Zero on steering_topic, latched until the process ends (the runner calls it on
        shutdown and on an unexpected error)."""
        with self._lock:
            self._closing = True            # stop_topic false cannot release this one
            try:
                self._publish(ZERO)
            except rospy.ROSException:      # publisher already closed by the shutdown
                pass
