"""motor_driver node: steering_topic (std_msgs/Int16MultiArray [left, right]) -> LTC1661 + GPIO.

Parameters: :mod:`motor_driver.config` (SPI bus, device and clock; the ten GPIO pins in BCM
numbering, the authors' wiringPi numbers beside them; ~timeout_s of silence on steering_topic
before the safe state; ~dry_run; ~rate_hz of the watchdog; ~dac_max, the largest code
written whoever publishes steering_topic, the same cap as drive_controller's). Defaults =
config/robot.yaml (docs/interfaces.md).

Publishes motor_driver/MotorOutput, latched, on ~output at every write (start, command, stop,
watchdog, shutdown): the DAC codes, the GPIO levels, and whether it is the safe state.
The watchdog stops at the last tick before the deadline: stale when
age + 1/~rate_hz > ~timeout_s (the output written now is held until the next tick).
"""
import threading

import rospy
from std_msgs.msg import Int16MultiArray

from motor_driver.config import read_config
from motor_driver.driver import CS_ROLE, MotorDriver, initial_levels, is_safe_output
from motor_driver.hardware import (DryRunPins, DryRunSpi, GpiozeroPins, HardwareError,
                                   SpidevPort)
from motor_driver.msg import MotorOutput
from p2p_nav_runtime import diagnostics

ERROR_HOLD_S = 2.0      # a failed write keeps the diagnostics at ERROR this long (s)


class MotorDriverNode:
    """steering_topic in, LTC1661 frames and GPIO levels out, with a watchdog."""

    HARDWARE_ERRORS = (HardwareError,)

    def __init__(self, runtime):
        self.cfg = cfg = read_config(runtime.params)
        self.timeout_s = cfg.timeout_s
        self.period_s = cfg.period_s
        self.dry_run = cfg.dry_run
        self.dac_max = cfg.dac_max
        self.pins = cfg.pins

        if self.dry_run:
            spi = DryRunSpi(self._report)
            pins = DryRunPins(self.pins, self._report)
            rospy.loginfo('motor_driver: dry run, no SPI/GPIO is touched; frames and pin '
                          'changes are logged at debug level')
        else:
            spi = SpidevPort(cfg.spi_bus, cfg.spi_device, cfg.spi_speed_hz)  # HardwareError
            try:
                pins = GpiozeroPins(self.pins, initial_levels())
            except HardwareError:
                spi.close()
                raise
            rospy.loginfo('motor_driver: %s at %d Hz, CS on BCM %d', spi.path,
                          cfg.spi_speed_hz, self.pins[CS_ROLE])

        self._lock = threading.Lock()
        self._latest = None           # (msg, receipt ROS time in s)
        self._applied = None          # the msg last written
        self.output_pub = rospy.Publisher('~output', MotorOutput, queue_size=10, latch=True)
        self.driver = MotorDriver(spi, pins, self.timeout_s, self.period_s,
                                  on_output=self._publish_output, dac_max=self.dac_max)
        self.driver.start()
        # tcp_nodelay: a command is not held back by Nagle's algorithm (the stop path)
        self.sub = rospy.Subscriber('steering_topic', Int16MultiArray, self._on_steering,
                                    queue_size=1, tcp_nodelay=True)
        # Guarded: an unexpected error in the watchdog writes the safe state and ends the
        # node (rospy.Timer would end the watchdog silently while the DAC holds the last
        # speed); roslaunch respawns it.
        self.timer = runtime.timer(self.period_s, self._tick)
        self._write_errors = 0
        self._last_error = None     # (ROS time s, text) of the last failed write
        self._silence = None        # (ROS time s, age s or None) while the watchdog holds
        self.diagnostics = diagnostics.start(
            runtime, 'dry run' if self.dry_run else f'spidev{cfg.spi_bus}.{cfg.spi_device}',
            [('motors', self._diagnose)])

    def _publish_output(self, out):
        """~output: what was just written (called by the driver after every write)."""
        msg = MotorOutput()
        msg.header.stamp = rospy.get_rostime()
        msg.dac_left = out.dac_a
        msg.dac_right = out.dac_b
        msg.safe = is_safe_output(out)
        roles = sorted(out.pins)
        msg.pin_roles = roles
        msg.pin_levels = [int(out.pins[r]) for r in roles]
        try:
            self.output_pub.publish(msg)
        except rospy.ROSException as exc:       # publisher closed during shutdown
            rospy.logdebug('motor_driver: ~output not published: %s', exc)

    def _report(self, text):
        rospy.logdebug('motor_driver dry run: %s', text)

    def _on_steering(self, msg):
        self._latest = (msg, rospy.get_rostime().to_sec())

    def _tick(self, _event):
        latest = self._latest
        now_s = rospy.get_rostime().to_sec()      # after reading latest: never older than it
        with self._lock:
            if self.driver.closed:
                return
            try:
                if latest is not None and latest[0] is not self._applied:
                    self._applied = latest[0]
                    data = list(latest[0].data)
                    if len(data) != 2:
                        rospy.logwarn_throttle(
                            5.0, 'motor_driver: steering_topic needs data = [left, right], got '
                                 '%d values; stopping', len(data))
                        self.driver.stop()
                    else:
                        if max(abs(data[0]), abs(data[1])) > self.dac_max:
                            rospy.logwarn_throttle(
                                5.0, 'motor_driver: steering_topic %s above ~dac_max %d: '
                                     'written as %d', data, self.dac_max, self.dac_max)
                        self.driver.command(data[0], data[1], latest[1])
                stale = self.driver.tick(now_s)
                self._silence = ((now_s, None if latest is None else now_s - latest[1])
                                 if stale else None)
                if stale and latest is not None:
                    rospy.logwarn_throttle(
                        5.0, 'motor_driver: no steering_topic for %.2f s (> ~timeout_s %.2f): '
                             'motors stopped', now_s - latest[1], self.timeout_s)
            except (OSError, HardwareError) as exc:
                rospy.logerr_throttle(2.0, 'motor_driver: hardware write failed: %s', exc)
                self._write_errors += 1
                self._last_error = (now_s, str(exc))
                self._try_stop()
        out = self.driver.output
        if self.dry_run and out is not None:
            # what it would write: /diagnostics (motors) shows it; the log only at debug
            rospy.logdebug_throttle(
                5.0, 'motor_driver dry run: DAC A (left) %d, B (right) %d, frames %s, pins %s',
                out.dac_a, out.dac_b, ' '.join(f.hex() for f in out.frames()),
                ' '.join(f'{r}={v}' for r, v in sorted(out.pins.items())))

    def _diagnose(self, stat):
        """motors: ERROR when a write to the DAC or GPIO failed in the last
        ERROR_HOLD_S, WARN while the watchdog holds the safe state for want of
        steering_topic; the output state (safe or driving, the DAC codes), dry run."""
        now = rospy.get_rostime().to_sec()
        out = self.driver.output
        safe = self.driver.is_safe
        state = 'safe state' if safe else 'driving'
        silence = self._silence
        if self._last_error is not None and now - self._last_error[0] <= ERROR_HOLD_S:
            stat.summary(diagnostics.ERROR, f'hardware write failed: {self._last_error[1]}')
        elif silence is not None:
            stat.summary(diagnostics.WARN, 'safe state: ' + (
                'no steering_topic yet' if silence[1] is None else
                f'no steering_topic for {silence[1]:.2f} s (~timeout_s {self.timeout_s:g})'))
        else:
            stat.summary(diagnostics.OK, state + (' (dry run)' if self.dry_run else ''))
        stat.add('output', state)
        stat.add('DAC left, right', f'{out.dac_a}, {out.dac_b}' if out is not None else '')
        stat.add('SPI frames', ' '.join(f.hex() for f in out.frames()) if out is not None else '')
        stat.add('GPIO levels', ' '.join(f'{r}={int(v)}' for r, v in sorted(out.pins.items()))
                 if out is not None else '')
        stat.add('dry run', self.dry_run)
        stat.add('write errors', self._write_errors)
        return stat

    def _try_stop(self):
        try:
            self.driver.stop()
        except (OSError, HardwareError) as exc:
            rospy.logerr_throttle(2.0, 'motor_driver: cannot write the safe state: %s', exc)

    def safe_output(self):
        """The safe state (both DACs 0, every stop line HIGH), held until the process ends:
        on shutdown, and on an unexpected error (the runner calls it)."""
        with self._lock:
            try:
                self.driver.shutdown()
            except (OSError, HardwareError) as exc:
                rospy.logerr('motor_driver: cannot write the safe state: %s', exc)
