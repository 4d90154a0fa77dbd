"""The two things motor_driver touches, behind small interfaces (ROS-free).

- an SPI port: ``transfer(data: bytes)`` clocks the bytes out (MSB first), ``close()``;
- a bank of output pins addressed by role: ``write(role, level)`` with level 0/1, ``close()``.

Real implementations use ``spidev`` (mode 0, 8-bit words) and ``gpiozero``; the dry-run ones
only report what they would write. Unit tests use their own fakes with the same two methods.
"""
import os


class HardwareError(RuntimeError):
    """The SPI bus or a GPIO line is missing or cannot be opened (message says which)."""


def spi_device_path(bus, device):
    return f'/dev/spidev{int(bus)}.{int(device)}'


class SpidevPort:
    """SPI via the kernel spidev driver (``/dev/spidev<bus>.<device>``), mode 0.

    The LTC1661's chip select is a GPIO driven by :class:`motor_driver.driver.MotorDriver`
    around each frame (the authors used wiringPi pin 25 = BCM 26); the kernel's own CE line of
    this device toggles too, which is harmless when it is not wired to the DAC.
    """

    def __init__(self, bus, device, speed_hz):
        path = spi_device_path(bus, device)
        if not os.path.exists(path):
            raise HardwareError(f'SPI device {path} not found (enable SPI, e.g. dtparam=spi=on '
                                f'in /boot/config.txt, or set ~dry_run:=true)')
        try:
            import spidev  # Debian python3-spidev
        except ImportError as exc:
            raise HardwareError(f'cannot use {path}: python module spidev missing ({exc}); '
                                f'install python3-spidev') from exc
        self._spi = spidev.SpiDev()
        try:
            self._spi.open(int(bus), int(device))
            self._spi.mode = 0
            self._spi.bits_per_word = 8
            self._spi.max_speed_hz = int(speed_hz)
        except (OSError, ValueError, TypeError) as exc:
            self._spi.close()
            raise HardwareError(f'cannot open SPI device {path}: {exc}') from exc
        self.path = path

    def transfer(self, data):
        self._spi.writebytes(list(data))

    def close(self):
        self._spi.close()


class GpiozeroPins:
    """Output pins via gpiozero, BCM numbering; each line starts at the given level."""

    def __init__(self, pin_of_role, initial_level_of_role):
        try:
            from gpiozero import DigitalOutputDevice
            from gpiozero.exc import GPIOZeroError
        except ImportError as exc:
            raise HardwareError(f'python module gpiozero missing ({exc}); '
                                f'install python3-gpiozero') from exc
        self._devices = {}
        for role, pin in pin_of_role.items():
            try:
                self._devices[role] = DigitalOutputDevice(
                    pin, active_high=True, initial_value=bool(initial_level_of_role[role]))
            except (GPIOZeroError, OSError, RuntimeError, ValueError) as exc:
                self.close()
                raise HardwareError(f'cannot open GPIO BCM {pin} (~{role}_pin) as an output: '
                                    f'{type(exc).__name__}: {exc}') from exc

    def write(self, role, level):
        self._devices[role].value = bool(level)

    def close(self):
        # Closing releases the lines (they become inputs): only done at process exit.
        for dev in self._devices.values():
            dev.close()
        self._devices = {}


class DryRunSpi:
    """Reports each frame to ``report(text)`` instead of writing it."""

    def __init__(self, report):
        self._report = report

    def transfer(self, data):
        self._report('SPI ' + ' '.join(f'0x{b:02X}' for b in data))

    def close(self):
        pass


class DryRunPins:
    """Keeps the level of every role and reports each change to ``report(text)``."""

    def __init__(self, pin_of_role, report):
        self._pin_of_role = dict(pin_of_role)
        self._report = report
        self.levels = {}

    def write(self, role, level):
        level = 1 if level else 0
        if self.levels.get(role) != level:
            self._report(f'GPIO BCM {self._pin_of_role[role]} ({role}) -> '
                         f'{"HIGH" if level else "LOW"}')
        self.levels[role] = level

    def close(self):
        pass
