"""motor_driver node: steering_topic (std_msgs/Int16MultiArray [left, right]) -> LTC1661 + GPIO.

Parameters (docs/interfaces.md): ~spi_bus (0), ~spi_device (0), ~spi_speed_hz (1000000, at most
16.7 MHz), GPIO pins in BCM numbering (the authors' wiringPi numbers in brackets):
~cs_pin 26 [25], ~enable_pin 4 [7], ~dir_front_left_pin 23 [4], ~dir_front_right_pin 24 [5],
~dir_rear_left_pin 6 [22], ~dir_rear_right_pin 13 [23], ~stop_front_left_pin 17 [0],
~stop_front_right_pin 27 [2], ~stop_rear_left_pin 22 [3], ~stop_rear_right_pin 5 [21];
~timeout_s (0.5, s of silence on steering_topic before the safe state), ~dry_run (false: log the
frames and pin levels instead of touching hardware), ~rate_hz (50, watchdog/apply timer),
~dac_max (1023 = the DAC's full scale; robot.yaml sets drive_controller's 300: a command above
it, from any publisher on steering_topic, is written as dac_max with a warning).

Publishes motor_driver/MotorOutput, latched, on ~output at every write (start, command, stop,
watchdog, shutdown): the DAC codes, the GPIO levels, and whether it is the safe state.
The watchdog stops at the last tick before the deadline: stale when
age + 1/~rate_hz > ~timeout_s (the output written now is held until the next tick).
"""
import sys
import threading

import rosgraph
import rospy
from std_msgs.msg import Int16MultiArray

from p2p_nav_core.hw.ltc1661 import VALUE_MAX as DAC_FULL_SCALE
from p2p_nav_runtime.master_watch import watch_node
from p2p_nav_runtime.params import ParamError, Params

from motor_driver.msg import MotorOutput

from motor_driver.driver import CS_ROLE, MotorDriver, initial_levels, is_safe_output
from motor_driver.hardware import (DryRunPins, DryRunSpi, GpiozeroPins, HardwareError,
                                   SpidevPort)

# role -> (default BCM pin, authors' wiringPi pin)
PIN_DEFAULTS = {
    CS_ROLE: (26, 25),
    'enable': (4, 7),
    'dir_front_left': (23, 4),
    'dir_front_right': (24, 5),
    'dir_rear_left': (6, 22),
    'dir_rear_right': (13, 23),
    'stop_front_left': (17, 0),
    'stop_front_right': (27, 2),
    'stop_rear_left': (22, 3),
    'stop_rear_right': (5, 21),
}
SPI_MAX_SPEED_HZ = 16_700_000   # LTC1661 at 4.5-5.5 V


class MotorDriverNode:
    def __init__(self):
        params = Params(lambda n, d: rospy.get_param('~' + n, d))
        self.spi_bus = params.integer('spi_bus', 0, 0, 255)
        self.spi_device = params.integer('spi_device', 0, 0, 255)
        self.spi_speed_hz = params.integer('spi_speed_hz', 1_000_000, 1, SPI_MAX_SPEED_HZ)
        self.pins = {role: params.integer(role + '_pin', bcm, 0, 27)
                     for role, (bcm, _wpi) in PIN_DEFAULTS.items()}
        by_pin = {}
        for role, pin in self.pins.items():
            if pin in by_pin:
                raise ParamError(f'~{role}_pin and ~{by_pin[pin]}_pin are both BCM {pin}')
            by_pin[pin] = role
        self.timeout_s = params.number('timeout_s', 0.5, positive=True)
        self.rate_hz = params.number('rate_hz', 50.0, positive=True)
        self.period_s = 1.0 / self.rate_hz
        params.timeout_longer_than_period('timeout_s', self.timeout_s, 'rate_hz',
                                          self.period_s, what='watchdog period')
        self.dry_run = params.boolean('dry_run', False)
        self.dac_max = params.integer('dac_max', DAC_FULL_SCALE, 1, DAC_FULL_SCALE)

        if self.dry_run:
            spi = DryRunSpi(self._report)
            pins = DryRunPins(self.pins, self._report)
            rospy.loginfo('motor_driver: dry run, no SPI/GPIO is touched; frames and pin '
                          'changes are logged at debug level')
        else:
            spi = SpidevPort(self.spi_bus, self.spi_device, self.spi_speed_hz)  # HardwareError
            try:
                pins = GpiozeroPins(self.pins, initial_levels())
            except HardwareError:
                spi.close()
                raise
            rospy.loginfo('motor_driver: %s at %d Hz, CS on BCM %d', spi.path,
                          self.spi_speed_hz, self.pins[CS_ROLE])

        self._lock = threading.Lock()
        self._latest = None           # (msg, receipt ROS time in s)
        self._applied = None          # the msg last written
        self.output_pub = rospy.Publisher('~output', MotorOutput, queue_size=10, latch=True)
        self.driver = MotorDriver(spi, pins, self.timeout_s, self.period_s,
                                  on_output=self._publish_output, dac_max=self.dac_max)
        self.driver.start()
        rospy.on_shutdown(self._on_shutdown)
        # tcp_nodelay: a command is not held back by Nagle's algorithm (the stop path)
        self.sub = rospy.Subscriber('steering_topic', Int16MultiArray, self._on_steering,
                                    queue_size=1, tcp_nodelay=True)
        self.timer = rospy.Timer(rospy.Duration(self.period_s), self._on_timer)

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

    def _on_timer(self, event):
        # rospy.Timer ends its thread on an exception, and with it the watchdog, while the
        # node lives on and the DAC holds its last value. So a bug here must not pass
        # silently: write the safe state and shut down (roslaunch respawns the node; the
        # shutdown hook writes the safe state once more).
        try:
            self._tick(event)
        except Exception as exc:  # noqa: BLE001 -- any error at all: stop, then exit
            rospy.logfatal('motor_driver: unexpected error in the watchdog timer (%s: %s); '
                           'safe state, shutting down', type(exc).__name__, exc)
            try:
                with self._lock:
                    self._try_stop()
            except Exception as stop_exc:  # noqa: BLE001 -- still shut down below
                rospy.logfatal('motor_driver: cannot write the safe state: %s', stop_exc)
            finally:
                rospy.signal_shutdown(f'motor_driver: watchdog error: {exc}')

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
                if self.driver.tick(now_s) and latest is not None:
                    rospy.logwarn_throttle(
                        5.0, 'motor_driver: no steering_topic for %.2f s (> ~timeout_s %.2f): '
                             'motors stopped', now_s - latest[1], self.timeout_s)
            except (OSError, HardwareError) as exc:
                rospy.logerr_throttle(2.0, 'motor_driver: hardware write failed: %s', exc)
                self._try_stop()
        out = self.driver.output
        if self.dry_run and out is not None:
            rospy.loginfo_throttle(
                5.0, 'motor_driver dry run: DAC A (left) %d, B (right) %d, frames %s, pins %s',
                out.dac_a, out.dac_b, ' '.join(f.hex() for f in out.frames()),
                ' '.join(f'{r}={v}' for r, v in sorted(out.pins.items())))

    def _try_stop(self):
        try:
            self.driver.stop()
        except (OSError, HardwareError) as exc:
            rospy.logerr_throttle(2.0, 'motor_driver: cannot write the safe state: %s', exc)

    def _on_shutdown(self):
        with self._lock:
            try:
                self.driver.shutdown()
            except (OSError, HardwareError) as exc:
                rospy.logerr('motor_driver: cannot write the safe state at shutdown: %s', exc)


def main():
    rospy.init_node('motor_driver')
    try:
        MotorDriverNode()
        watch_node(rospy, rosgraph.get_master_uri())
    except ParamError as exc:
        rospy.logfatal('motor_driver: invalid parameter: %s', exc)
        sys.exit(2)
    except HardwareError as exc:
        rospy.logfatal('motor_driver: %s', exc)
        sys.exit(1)
    rospy.spin()
