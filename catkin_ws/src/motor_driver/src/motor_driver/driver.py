"""Motor driver logic over an SPI port and a pin bank (see hardware.py); ROS-free.

Fail-safe rules: the safe state (both DACs 0, all four stop pins HIGH) is written at start,
on :meth:`MotorDriver.stop`, when the last command would be older than ``timeout_s`` by the
next watchdog tick (:meth:`tick`), and at :meth:`shutdown`. The LTC1661 keeps its last value
while powered, so after a clean exit the motors keep seeing 0 V; the part is deliberately not
put to sleep (its outputs would no longer be driven to 0 V). After a SIGKILL nothing is
written: the DAC keeps the last command.

Write order for every output: stop pins that become HIGH, direction pins, the two DAC frames
(A = left, B = right, each between CS low and CS high), then stop pins that become LOW. So a
wheel is never released before its direction and speed are set, and is stopped before its
speed changes.
"""
from p2p_nav_core.hw import ltc1661

CS_ROLE = 'cs'


class MotorDriver:
    """``timeout_s``: silence after which the safe state is written; ``period_s``: the
    interval between two :meth:`tick` calls; ``on_output``: called with every
    :class:`p2p_nav_core.hw.ltc1661.MotorOutput` completely written (start, command, stop,
    watchdog, shutdown), or None; ``dac_max``: the largest DAC code a command may write
    (|value| above it is written as ``dac_max``; 1023 = the full scale)."""

    def __init__(self, spi, pins, timeout_s, period_s, on_output=None,
                 dac_max=ltc1661.VALUE_MAX):
        if not timeout_s > 0:
            raise ValueError(f'timeout_s must be > 0, got {timeout_s}')
        if not 0 <= period_s < timeout_s:
            raise ValueError(f'the watchdog period ({period_s} s) must be >= 0 and shorter '
                             f'than timeout_s ({timeout_s} s)')
        ltc1661.wheel_output(0, 0, dac_max)          # refuses a bad dac_max, naming it
        self.dac_max = dac_max
        self._spi = spi
        self._pins = pins
        self._timeout_s = float(timeout_s)
        self._period_s = float(period_s)
        self._on_output = on_output
        self._last_command_s = None
        self._safe = False
        self._closed = False
        self.output = None          # the last MotorOutput written

    @property
    def is_safe(self):
        return self._safe

    @property
    def closed(self):
        return self._closed

    def start(self):
        """CS idle HIGH, wake the DAC, then the safe state."""
        self._pins.write(CS_ROLE, ltc1661.HIGH)
        self._send(ltc1661.wake_frame())
        self._apply(ltc1661.safe_output())

    def command(self, left, right, stamp_s):
        """Write a [left, right] command received at ``stamp_s`` (seconds, ROS time)."""
        if self._closed:
            return
        self._last_command_s = float(stamp_s)
        self._apply(ltc1661.wheel_output(left, right, self.dac_max))

    def stop(self):
        """Write the safe state now (bad input, timeout)."""
        if self._closed:
            return
        self._apply(ltc1661.safe_output())

    def tick(self, now_s):
        """Watchdog: True (and the safe state written once) when there never was a command
        or the last one will be older than ``timeout_s`` before the next tick (the output
        written now is held until then): age + period_s > timeout_s. So the motors stop at
        most ``timeout_s`` after the last command, not ``timeout_s + period_s``."""
        if self._closed:
            return True
        stale = (self._last_command_s is None
                 or not now_s - self._last_command_s + self._period_s <= self._timeout_s
                 or now_s < self._last_command_s)          # time jumped back: be safe
        if stale and not self._safe:
            self.stop()
        return stale

    def shutdown(self):
        """Safe state, then refuse every later command. Idempotent."""
        if self._closed:
            return
        self._apply(ltc1661.safe_output())
        self._closed = True
        self._spi.close()

    def _send(self, data):
        self._pins.write(CS_ROLE, ltc1661.LOW)
        try:
            self._spi.transfer(data)
        finally:
            self._pins.write(CS_ROLE, ltc1661.HIGH)

    def _apply(self, out):
        # not safe from the first write on: a write that fails half-way leaves the watchdog
        # free to try the stop again
        self._safe = False
        stops = ltc1661.LEFT_STOP_ROLES + ltc1661.RIGHT_STOP_ROLES
        for role in stops:
            if out.pins[role] == ltc1661.STOPPED_LEVEL:
                self._pins.write(role, out.pins[role])
        for role in (ltc1661.ENABLE_ROLE,) + ltc1661.LEFT_DIR_ROLES + ltc1661.RIGHT_DIR_ROLES:
            self._pins.write(role, out.pins[role])
        for data in out.frames():
            self._send(data)
        for role in stops:
            if out.pins[role] != ltc1661.STOPPED_LEVEL:
                self._pins.write(role, out.pins[role])
        self.output = out
        self._safe = is_safe_output(out)        # before the report: it says what is written
        if self._on_output is not None:
            self._on_output(out)


def is_safe_output(out):
    """True when both DAC codes are 0 and all four stop lines are asserted."""
    stops = ltc1661.LEFT_STOP_ROLES + ltc1661.RIGHT_STOP_ROLES
    return (out.dac_a == 0 and out.dac_b == 0
            and all(out.pins[r] == ltc1661.STOPPED_LEVEL for r in stops))


def initial_levels():
    """Level of every line when it is first opened: CS idle, enable on, safe state."""
    levels = dict(ltc1661.safe_output().pins)
    levels[CS_ROLE] = ltc1661.HIGH
    return levels
