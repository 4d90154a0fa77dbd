"""keyboard_steering node: drive the robot from a terminal, over the autopilot.

    rosrun keyboard_steering keyboard_steering [_speed_step_mps:=0.1 ...]

Publishes ``teleop_cmd_vel`` (geometry_msgs/Twist) at ~rate_hz while it has control, and at
once on every key, and ``teleop_lock`` (std_msgs/Bool, latched): true from the first drive
key on, false after h. drive_controller drives on teleop_cmd_vel while the lock is true and
does not hear the autopilot's cmd_vel; odometry_source holds its command at zero meanwhile.
stop_topic stays above both.

Parameters: ~speed_step_mps (0.1), ~max_speed_mps (0.8), ~omega_step_radps (0.2),
~max_omega_radps (1.0), ~rate_hz (10), ~drive_controller (the node whose DAC fit, wheel
track and ~allow_reverse set the slowest speed, the wheel display and whether b acts:
/drive_controller; its defaults when it has none). Keys: see keyboard_steering.keys. Needs
an interactive terminal on stdin; the terminal is put in cbreak mode (keys arrive one by
one, no echo; Ctrl-C still interrupts) and restored however the node ends.
"""
import os
import select
import sys
import termios
import threading
import time
import tty

import rospy
from geometry_msgs.msg import Twist
from std_msgs.msg import Bool

from keyboard_steering.keys import KeyDecoder, Teleop, min_moving_speed
from p2p_nav_core.control.kinematics import (DAC_GAIN_PER_MPS, DAC_MAX, DAC_OFFSET,
                                             WHEEL_TRACK_M, DacFit)
from p2p_nav_runtime.params import ParamError

INSTRUCTIONS = """Drive the robot (teleop_cmd_vel, through drive_controller, over the autopilot)
--------------------------------------------------------------------------------
f / Up     forward, straight    b / Down   backward, straight (needs allow_reverse)
l / Left   turn more left       r / Right  turn more right (the turn keys add up)
s          stop / s again to resume
a          faster (wraps to the slowest after the maximum)
h          hand control back to the autopilot
q          quit (publishes zero; the autopilot stays off until h)
Any key but h and q takes control from the autopilot at once.
"""
__doc__ += '\n' + INSTRUCTIONS       # --help (p2p_nav_runtime.node.usage) shows the keys


class Terminal:
    """cbreak mode on a TTY file descriptor; :meth:`restore` is idempotent."""

    def __init__(self, fd):
        self.fd = fd
        self._saved = termios.tcgetattr(fd)
        self._lock = threading.Lock()
        self._restored = False
        tty.setcbreak(fd)

    def restore(self):
        with self._lock:
            if not self._restored:
                termios.tcsetattr(self.fd, termios.TCSADRAIN, self._saved)
                self._restored = True


class KeyboardSteeringNode:
    """Keys from the terminal in, cmd_vel out at ~rate_hz; zero on quit and on shutdown."""

    def __init__(self, runtime):
        if not sys.stdin.isatty():
            raise ParamError('stdin is not a terminal (TTY); run it interactively, e.g. '
                             '`rosrun keyboard_steering keyboard_steering` in a shell')
        params = runtime.params
        speed_step = params.number('speed_step_mps', 0.1, positive=True)
        max_speed = params.number('max_speed_mps', 0.8, positive=True)
        omega_step = params.number('omega_step_radps', 0.2, positive=True)
        max_omega = params.number('max_omega_radps', 1.0, positive=True)
        self.rate_hz = params.number('rate_hz', 10.0, positive=True)
        drive = rospy.resolve_name(params.string('drive_controller', 'drive_controller'))
        fit = DacFit(rospy.get_param(drive + '/dac_gain_per_mps', DAC_GAIN_PER_MPS),
                     rospy.get_param(drive + '/dac_offset', DAC_OFFSET),
                     rospy.get_param(drive + '/dac_max', DAC_MAX))
        reverse = bool(rospy.get_param(drive + '/allow_reverse', False))
        try:
            self.teleop = Teleop(speed_step, max_speed, omega_step, max_omega,
                                 min_speed_mps=min_moving_speed(fit), allow_reverse=reverse,
                                 fit=fit, wheel_track_m=rospy.get_param(
                                     drive + '/wheel_track_m', WHEEL_TRACK_M))
        except ValueError as exc:
            raise ParamError(f'~{exc}') from exc
        terminal = Terminal(sys.stdin.fileno())
        self.terminal = terminal
        self.decoder = KeyDecoder()
        self._lock = threading.Lock()
        self._closing = False       # set by the shutdown hook: its zero is the last command
        self.pub = rospy.Publisher('teleop_cmd_vel', Twist, queue_size=1)
        self.lock_pub = rospy.Publisher('teleop_lock', Bool, queue_size=1, latch=True)
        self._locked = False        # whether this node published teleop_lock true last
        self._hand_backs = 0        # the h presses already published
        self.timer = runtime.timer(1.0 / self.rate_hz, self._on_timer)

    def _publish_lock(self):
        """teleop_lock: true when a drive key took control, false on every h and on nothing
        else (a q, or any key, of a new instance must not free a lock an ended one left
        held: only h hands back). Under the lock."""
        if self.teleop.hand_backs != self._hand_backs:
            self._hand_backs = self.teleop.hand_backs
            self._locked = False
            self.lock_pub.publish(Bool(data=False))
        if self.teleop.in_control and not self._locked:
            self._locked = True
            self.lock_pub.publish(Bool(data=True))

    def _publish(self, v, omega):
        msg = Twist()
        msg.linear.x = v
        msg.angular.z = omega
        self.pub.publish(msg)

    def _on_timer(self, _event):
        # Publishes under the lock: a tick can never overtake the shutdown's zero (rospy runs
        # the hooks before is_shutdown() turns true, and timers keep firing meanwhile).
        with self._lock:
            if self._closing or rospy.is_shutdown() or not self.teleop.in_control:
                return
            v, omega = self.teleop.command()
            self._publish(v, omega)

    def safe_output(self):
        """Zero, as the last command (the runner calls it on shutdown and on an error). Not
        guaranteed to be delivered this late (rospy), so quit also publishes zero first."""
        with self._lock:
            self._closing = True
            try:
                self._publish(0.0, 0.0)
            except rospy.ROSException:      # publisher already closed by the shutdown
                pass

    def close(self):
        self.terminal.restore()

    def _show(self):
        sys.stdout.write('\r' + self.teleop.status() + '\x1b[K')
        sys.stdout.flush()

    def run(self):
        sys.stdout.write(INSTRUCTIONS + '\n')
        self._show()
        fd = self.terminal.fd
        while not rospy.is_shutdown():
            readable, _, _ = select.select([fd], [], [], 0.1)
            if not readable:
                continue
            data = os.read(fd, 64)
            tokens = self.decoder.feed(data.decode('utf-8', errors='ignore')) if data else ['q']
            with self._lock:
                for tok in tokens:
                    self.teleop.handle(tok)
                quit_now = self.teleop.quit
                if not self._closing:
                    # the command, then the lock (two connections: their order at
                    # drive_controller is not guaranteed; at worst one zero tick more)
                    if self.teleop.in_control:
                        self._publish(*self.teleop.command())
                    self._publish_lock()
            self._show()
            if quit_now:
                sys.stdout.write('\n')
                self._publish(0.0, 0.0)
                time.sleep(0.2)     # wall time: only to let the zero command leave the socket
                rospy.signal_shutdown('q pressed')

