"""motor_driver's parameters, each with its one code default (ROS-free).

The defaults equal config/robot.yaml's motor_driver section (a unit test compares them).
GPIO pins are BCM numbers; the authors' wiringPi numbers are kept beside them.
"""
from dataclasses import dataclass

from p2p_nav_core.control.kinematics import DAC_MAX
from p2p_nav_core.hw.ltc1661 import VALUE_MAX as DAC_FULL_SCALE
from p2p_nav_runtime.params import ParamError

from motor_driver.driver import CS_ROLE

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


@dataclass(frozen=True)
class MotorDriverConfig:
    """What motor_driver runs with."""

    spi_bus: int
    spi_device: int
    spi_speed_hz: int
    pins: dict                  # role -> BCM pin
    timeout_s: float            # steering_topic silent this long -> safe state (s)
    rate_hz: float              # apply/watchdog timer (Hz)
    dry_run: bool               # log frames and pin levels, touch no hardware
    dac_max: int                # largest DAC code written, whoever publishes

    @property
    def period_s(self):
        return 1.0 / self.rate_hz


def read_config(params):
    """Read and check the parameters with ``params`` (p2p_nav_runtime.params.Params);
    raises its ParamError naming the parameter. ``dac_max`` defaults to the authors' cap
    (p2p_nav_core.control.kinematics.DAC_MAX, the same as drive_controller's), so a node
    respawned on a master without robot.yaml still caps as on the robot."""
    spi_bus = params.integer('spi_bus', 0, 0, 255)
    spi_device = params.integer('spi_device', 0, 0, 255)
    spi_speed_hz = params.integer('spi_speed_hz', 1_000_000, 1, SPI_MAX_SPEED_HZ)
    pins = {role: params.integer(role + '_pin', bcm, 0, 27)
            for role, (bcm, _wpi) in PIN_DEFAULTS.items()}
    by_pin = {}
    for role, pin in pins.items():
        if pin in by_pin:
            raise ParamError(f'~{role}_pin and ~{by_pin[pin]}_pin are both BCM {pin}')
        by_pin[pin] = role
    timeout_s = params.number('timeout_s', 0.5, positive=True)
    rate_hz = params.number('rate_hz', 50.0, positive=True)
    params.timeout_longer_than_period('timeout_s', timeout_s, 'rate_hz', 1.0 / rate_hz,
                                      what='watchdog period')
    dry_run = params.boolean('dry_run', False)
    dac_max = params.integer('dac_max', DAC_MAX, 1, DAC_FULL_SCALE)
    return MotorDriverConfig(spi_bus, spi_device, spi_speed_hz, pins, timeout_s, rate_hz,
                             dry_run, dac_max)
