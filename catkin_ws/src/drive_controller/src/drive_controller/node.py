"""drive_controller node: cmd_vel (geometry_msgs/Twist) -> std_msgs/Int16MultiArray
[left, right] DAC values on steering_topic, at ~rate_hz.

Parameters: :mod:`drive_controller.config` (wheel track, DAC fit and cap, reverse, command
timeout, rate; defaults = config/robot.yaml, docs/interfaces.md).

Safety: stop_topic true latches zero until false (published at once); a non-finite command
gives zero at once; no cmd_vel gives zero at the last tick before the command is
~cmd_timeout_s old (stale when age + 1/~rate_hz > ~cmd_timeout_s, since a published value
is held until the next tick); the shutdown's zero is latched for good.
"""
import dataclasses
import math
import threading

import rospy
from geometry_msgs.msg import Twist
from std_msgs.msg import Bool, Int16MultiArray

from drive_controller.cfg import DriveControllerConfig
from drive_controller.config import read_config, read_live
from drive_controller.mapping import ZERO, dac_pair, select_command
from p2p_nav_core.control.kinematics import DacFit
from p2p_nav_runtime import diagnostics
from p2p_nav_runtime.params import ParamError, Params
from p2p_nav_runtime.reconfigure import StrictServer

TIMEOUT_REASON = 'cmd_vel would be older'   # drive_controller.mapping.select_command's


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
        self._config = None         # the dynamic_reconfigure configuration in force
        self._timeouts = 0
        self._last_age_s = float('inf')
        self.diagnostics = diagnostics.start(runtime, 'steering_topic',
                                             [('command', self._diagnose)])
        self.timer = runtime.timer(self.period_s, self._on_timer)
        # live: rosrun dynamic_reconfigure dynparam set /drive_controller dac_max 250
        self.reconfigure = StrictServer(DriveControllerConfig, self._on_reconfigure, rospy)
        fit = cfg.fit
        rospy.loginfo('drive_controller: track %.3f m, DAC = %.4g*v %+.4g capped at %d, '
                      'reverse %s, cmd timeout %.2f s, %.1f Hz', cfg.wheel_track_m,
                      fit.gain_per_mps, fit.offset, fit.dac_max,
                      'allowed' if cfg.allow_reverse else 'off', cfg.cmd_timeout_s,
                      cfg.rate_hz)

    def _on_reconfigure(self, config, _level):
        """dynamic_reconfigure: dac_max (the speed limit), allow_reverse, cmd_timeout_s,
        from the next tick on (the server refused values out of range)."""
        try:
            live = read_live(Params(lambda n, d: config.get(n, d)))
            if not live['cmd_timeout_s'] > self.period_s:
                raise ParamError(f'~cmd_timeout_s ({live["cmd_timeout_s"]:g} s) must be longer '
                                 f'than one period ({self.period_s:g} s)')
        except ParamError as e:
            rospy.logwarn(f'drive_controller: refused: {e}')
            return self._config if self._config is not None else config
        with self._lock:
            fit = self.cfg.fit
            new = dataclasses.replace(
                self.cfg, fit=DacFit(fit.gain_per_mps, fit.offset, live['dac_max']),
                allow_reverse=live['allow_reverse'], cmd_timeout_s=live['cmd_timeout_s'])
            changed = new != self.cfg
            self.cfg = new
        if changed and self._config is not None:
            rospy.loginfo('drive_controller: now DAC cap %d, reverse %s, cmd timeout %.2f s',
                          live['dac_max'], 'allowed' if live['allow_reverse'] else 'off',
                          live['cmd_timeout_s'])
        self._config = config
        return config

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
            if reason.startswith(TIMEOUT_REASON):
                self._timeouts += 1
        changed = reason != self._last_reason
        self._last_reason = reason
        self._last_age_s = age
        if changed:
            self.diagnostics.force_update()     # a stop shows at once, not at the period

    def _diagnose(self, stat):
        """command: ERROR while stop_topic latches zero or cmd_vel timed out, WARN before
        the first cmd_vel; the command's age, the timeouts so far."""
        reason, age = self._last_reason, self._last_age_s
        if reason is None:
            stat.summary(diagnostics.WARN, 'starting')
        elif reason == 'no cmd_vel received yet':
            stat.summary(diagnostics.WARN, reason)
        elif reason:
            stat.summary(diagnostics.ERROR, reason)
        else:
            stat.summary(diagnostics.OK, 'driving on cmd_vel')
        stat.add('cmd_vel age (s)', f'{age:.3f}')
        stat.add('cmd_vel timeout (s)', f'{self.cfg.cmd_timeout_s:g}')
        stat.add('timeouts', self._timeouts)
        stat.add('stop latched', self._stopped or self._closing)
        stat.add('DAC cap', self.cfg.fit.dac_max)
        return stat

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
