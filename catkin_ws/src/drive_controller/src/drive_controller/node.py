"""drive_controller node: cmd_vel (geometry_msgs/Twist) -> std_msgs/Int16MultiArray
[left, right] DAC values on steering_topic, at ~rate_hz.

Parameters: :mod:`drive_controller.config` (wheel track, DAC fit and cap, reverse, command
timeout, rate; defaults = config/robot.yaml, docs/interfaces.md).

Sources (drive_controller.mapping): stop_topic above everything; teleop_cmd_vel while
teleop_lock is true (keyboard_steering takes it with a key and hands it back with another);
else cmd_vel, the autopilot's. The lock's change and a zero teleop command act at once.

Safety: stop_topic true latches zero until false (published at once); a non-finite command
gives zero at once; no cmd_vel gives zero at the last tick before the command is
~cmd_timeout_s old (stale when age + 1/~rate_hz > ~cmd_timeout_s, since a published value
is held until the next tick); a command received after now (ROS time went back: a sim
restarted, a bag looped) gives zero and counts as timed out until a new one comes; the
shutdown's zero is latched for good.
"""
import dataclasses
import math
import threading

import rospy
from geometry_msgs.msg import Twist
from std_msgs.msg import Bool, Int16MultiArray

from drive_controller.cfg import DriveControllerConfig
from drive_controller.config import read_config, read_live
from drive_controller.mapping import (TELEOP, ZERO, dac_pair, is_pivot, select_command,
                                      select_source)
from p2p_nav_core.control.kinematics import DacFit
from p2p_nav_runtime import diagnostics
from p2p_nav_runtime.params import ParamError, Params
from p2p_nav_runtime.reconfigure import StrictServer

TIMEOUT_REASON = ' would be older than'    # drive_controller.mapping.select_command's


class DriveControllerNode:
    """cmd_vel in, [left, right] DAC values out at ~rate_hz; zero when unsure."""

    def __init__(self, runtime):
        self.cfg = cfg = read_config(runtime.params)
        self.period_s = cfg.period_s

        self._lock = threading.Lock()
        self._cmd = None            # latest (v, omega)
        self._cmd_stamp = None      # its receipt time (ROS time)
        self._stopped = False
        self._teleop = None         # latest teleop (v, omega)
        self._teleop_stamp = None
        self._locked = False        # teleop_lock: teleop drives, the autopilot is not heard
        self._closing = False       # set by safe_output: zero until the process ends
        self._last_reason = None

        self.pub = rospy.Publisher('steering_topic', Int16MultiArray, queue_size=1)
        # tcp_nodelay: a command is not held back by Nagle's algorithm (the stop path)
        self._cmd_sub = rospy.Subscriber('cmd_vel', Twist, self._on_cmd, queue_size=1,
                                         tcp_nodelay=True)
        self._cmd_publishers = 0    # connected cmd_vel publishers at the last diagnostics
        rospy.Subscriber('stop_topic', Bool, self._on_stop, queue_size=10, tcp_nodelay=True)
        rospy.Subscriber('teleop_cmd_vel', Twist, self._on_teleop, queue_size=1,
                         tcp_nodelay=True)
        rospy.Subscriber('teleop_lock', Bool, self._on_lock, queue_size=10, tcp_nodelay=True)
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
        """dynamic_reconfigure: dac_max (the speed limit), allow_reverse, allow_pivot,
        cmd_timeout_s, from the next tick on (the server refused values out of range)."""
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
                allow_reverse=live['allow_reverse'], cmd_timeout_s=live['cmd_timeout_s'],
                allow_pivot=live['allow_pivot'])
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

    def _on_teleop(self, msg):
        cmd = (msg.linear.x, msg.angular.z)
        with self._lock:
            self._teleop = cmd
            self._teleop_stamp = rospy.get_rostime()
            if self._locked and not any(cmd):
                self._publish(ZERO)         # teleop's stop key: at once, not at the tick
            elif self._locked and not all(math.isfinite(c) for c in cmd):
                self._publish(ZERO)

    def _on_lock(self, msg):
        locked = bool(msg.data)
        with self._lock:
            changed = self._locked != locked
            self._locked = locked
            if changed:
                self._drive(rospy.get_rostime())    # the new source at once
        if changed:
            rospy.loginfo('drive_controller: %s', 'teleop has control (teleop_lock true)'
                          if locked else 'control handed back to the autopilot (cmd_vel)')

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

    def _drive(self, now):
        """Select the source and its command, publish; (reason, age). Under the lock."""
        # allow_pivot is the autopilot's turn in place; teleop keeps allow_reverse alone,
        # which keyboard_steering shows on its wheel display
        if select_source(self._locked) == TELEOP:
            latest, stamp, topic = self._teleop, self._teleop_stamp, 'teleop_cmd_vel'
            pivot = False
        else:
            latest, stamp, topic = self._cmd, self._cmd_stamp, 'cmd_vel'
            pivot = self.cfg.allow_pivot
        age = (now - stamp).to_sec() if stamp is not None else float('inf')
        cmd, reason = select_command(latest, age, self.cfg.cmd_timeout_s,
                                     self._stopped or self._closing, self.period_s, topic)
        if age < 0.0:
            # ROS time went back past its receipt: from now on as old as can be (a timeout,
            # as diagnostics show it), so that it cannot drive again once the clock has
            # caught up with its stamp (its sender may be dead)
            if topic == 'cmd_vel':
                self._cmd_stamp = None
            else:
                self._teleop_stamp = None
        if cmd is None:
            self._publish(ZERO)
        else:
            pair = dac_pair(cmd[0], cmd[1], self.cfg.fit, self.cfg.wheel_track_m,
                            self.cfg.allow_reverse, pivot)
            if pair == ZERO and pivot and is_pivot(cmd[0], cmd[1]):
                rospy.logwarn_throttle(
                    10.0, f'drive_controller: a turn in place at {cmd[1]:+.2f} rad/s gives '
                          f'both wheels a speed in the DAC dead band: '
                          f'the robot does not turn')
            self._publish(pair)
        return reason, age

    def _on_timer(self, _event):
        with self._lock:
            # the time under the lock: a command stored just before is never younger than
            # now (a negative age means that ROS time went back, select_command)
            reason, age = self._drive(rospy.get_rostime())
        if reason != self._last_reason and reason:
            rospy.loginfo('drive_controller: zero output: %s', reason)
            if TIMEOUT_REASON in reason:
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
        publishers = self._cmd_sub.get_num_connections()
        if publishers > 1 and publishers != self._cmd_publishers:
            rospy.logwarn(f'drive_controller: {publishers} publishers on '
                          f'{rospy.resolve_name("cmd_vel")}: they fight over the robot; '
                          'teleop belongs on teleop_cmd_vel (keyboard_steering does that)')
        self._cmd_publishers = publishers
        if reason is None:
            stat.summary(diagnostics.WARN, 'starting')
        elif reason.startswith('no ') and reason.endswith(' received yet'):
            stat.summary(diagnostics.WARN, reason)
        elif reason and self._locked and not reason.startswith('stop_topic'):
            stat.summary(diagnostics.ERROR, reason + ' (teleop holds the lock: restart '
                         'keyboard_steering and press h to give control back)')
        elif reason:
            stat.summary(diagnostics.ERROR, reason)
        elif publishers > 1 and not self._locked:
            stat.summary(diagnostics.WARN, f'driving on cmd_vel, which has {publishers} '
                         'publishers')
        else:
            stat.summary(diagnostics.OK, 'driving on teleop_cmd_vel (teleop has control)'
                         if self._locked else 'driving on cmd_vel')
        topic = 'teleop_cmd_vel' if self._locked else 'cmd_vel'
        stat.add(f'{topic} age (s)', f'{age:.3f}')
        stat.add('command timeout (s)', f'{self.cfg.cmd_timeout_s:g}')
        stat.add('timeouts', self._timeouts)
        stat.add('stop latched', self._stopped or self._closing)
        stat.add('source', 'teleop' if self._locked else 'autopilot')
        stat.add('cmd_vel publishers', publishers)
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
