"""drive_controller node: cmd_vel (geometry_msgs/Twist) -> std_msgs/Int16MultiArray
[left, right] DAC values on steering_topic, at ~rate_hz.

Parameters (docs/interfaces.md): ~wheel_track_m (0.46), ~dac_gain_per_mps (421.3),
~dac_offset (-71.43), ~dac_max (300), ~allow_reverse (false), ~cmd_timeout_s (0.5),
~rate_hz (20). Safety: stop_topic true latches zero until false (published at once);
a non-finite command gives zero at once; no cmd_vel gives zero at the last tick before
the command is ~cmd_timeout_s old (stale when age + 1/~rate_hz > ~cmd_timeout_s, since a
published value is held until the next tick).
"""
import math
import sys
import threading

import rosgraph
import rospy
from geometry_msgs.msg import Twist
from std_msgs.msg import Bool, Int16MultiArray

from p2p_nav_core.control.kinematics import DAC_FULL_SCALE, DacFit
from p2p_nav_runtime.master_watch import watch_node
from p2p_nav_runtime.params import ParamError, Params

from drive_controller.mapping import ZERO, dac_pair, select_command


class DriveControllerNode:
    def __init__(self):
        params = Params(lambda n, d: rospy.get_param('~' + n, d))
        self.wheel_track_m = params.number('wheel_track_m', 0.46, positive=True)
        gain = params.number('dac_gain_per_mps', 421.3, positive=True)
        offset = params.number('dac_offset', -71.43)
        dac_max = params.integer('dac_max', 300, 1, DAC_FULL_SCALE)
        self.fit = DacFit(gain, offset, dac_max)
        self.allow_reverse = params.boolean('allow_reverse', False)
        self.cmd_timeout_s = params.number('cmd_timeout_s', 0.5, positive=True)
        self.rate_hz = params.number('rate_hz', 20.0, positive=True)
        self.period_s = 1.0 / self.rate_hz
        params.timeout_longer_than_period('cmd_timeout_s', self.cmd_timeout_s, 'rate_hz',
                                          self.period_s)

        self._lock = threading.Lock()
        self._cmd = None            # latest (v, omega)
        self._cmd_stamp = None      # its receipt time (ROS time)
        self._stopped = False
        self._last_reason = None

        self.pub = rospy.Publisher('steering_topic', Int16MultiArray, queue_size=1)
        # tcp_nodelay: a command is not held back by Nagle's algorithm (the stop path)
        rospy.Subscriber('cmd_vel', Twist, self._on_cmd, queue_size=1, tcp_nodelay=True)
        rospy.Subscriber('stop_topic', Bool, self._on_stop, queue_size=10, tcp_nodelay=True)
        rospy.on_shutdown(self._on_shutdown)
        self._publish(ZERO)
        self.timer = rospy.Timer(rospy.Duration(self.period_s), self._on_timer)
        rospy.loginfo('drive_controller: track %.3f m, DAC = %.4g*v %+.4g capped at %d, '
                      'reverse %s, cmd timeout %.2f s, %.1f Hz', self.wheel_track_m, gain,
                      offset, dac_max, 'allowed' if self.allow_reverse else 'off',
                      self.cmd_timeout_s, self.rate_hz)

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
            cmd, reason = select_command(self._cmd, age, self.cmd_timeout_s, self._stopped,
                                         self.period_s)
            if cmd is None:
                self._publish(ZERO)
            else:
                self._publish(dac_pair(cmd[0], cmd[1], self.fit, self.wheel_track_m,
                                       self.allow_reverse))
        if reason != self._last_reason and reason:
            rospy.loginfo('drive_controller: zero output: %s', reason)
        self._last_reason = reason

    def _publish(self, pair):
        self.pub.publish(Int16MultiArray(data=[int(pair[0]), int(pair[1])]))

    def _on_shutdown(self):
        with self._lock:
            self._stopped = True
            try:
                self._publish(ZERO)
            except rospy.ROSException:
                pass


def main():
    rospy.init_node('drive_controller')
    try:
        DriveControllerNode()
        watch_node(rospy, rosgraph.get_master_uri())
    except (ParamError, ValueError) as e:
        rospy.logfatal(f'drive_controller: {e}')
        sys.exit(1)
    rospy.spin()
