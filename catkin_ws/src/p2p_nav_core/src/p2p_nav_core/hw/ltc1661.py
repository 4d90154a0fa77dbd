"""LTC1661 dual 10-bit DAC frames and the motor drivers' direction/stop pin levels.

LTC1661 serial word (datasheet, "Serial interface"): 16 bits, MSB first, clocked in while CS is
low and acted on when CS rises::

    bit 15..12  control code       bit 11..2  10-bit value      bit 1..0  don't care (0)

so a frame is ``code << 12 | value << 2``. Codes used here: 0x9 load DAC A and update both
outputs, 0xA load DAC B and update, 0xE sleep, 0xD wake (the datasheet's table of control
codes). The robot's left wheels are on DAC A, the right wheels on DAC B, as in the authors'
motor_driver (loUpA = left, loUpB = right).

Motor drivers (one per wheel, two wheels per side): a direction input and a stop input each.
Stop HIGH = stopped. Left side forward = direction HIGH, right side forward = direction LOW (the
right motors are mounted mirrored). The authors' code sent negative speeds to the DAC unchanged
and the DAC clamp made them 0, so reversing never produced torque there; here the magnitude of a
negative command is written and the sign selects the direction.
"""
from dataclasses import dataclass

CODE_LOAD_UPDATE_A = 0x9   # load DAC A input register and update both outputs
CODE_LOAD_UPDATE_B = 0xA   # load DAC B input register and update both outputs
CODE_WAKE = 0xD
CODE_SLEEP = 0xE
VALUE_MAX = 1023           # 10-bit full scale

HIGH = 1
LOW = 0

# Pin roles; the motor_driver node maps each to a GPIO from the parameter ``~<role>_pin``.
LEFT_DIR_ROLES = ('dir_front_left', 'dir_rear_left')
RIGHT_DIR_ROLES = ('dir_front_right', 'dir_rear_right')
LEFT_STOP_ROLES = ('stop_front_left', 'stop_rear_left')
RIGHT_STOP_ROLES = ('stop_front_right', 'stop_rear_right')
ENABLE_ROLE = 'enable'
ALL_ROLES = (ENABLE_ROLE,) + LEFT_DIR_ROLES + RIGHT_DIR_ROLES + LEFT_STOP_ROLES + RIGHT_STOP_ROLES

LEFT_FORWARD_LEVEL = HIGH
RIGHT_FORWARD_LEVEL = LOW
STOPPED_LEVEL = HIGH
RUNNING_LEVEL = LOW
ENABLE_LEVEL = HIGH        # the authors drive the enable line HIGH at start and never lower it


def clamp_value(value, value_max=VALUE_MAX):
    """Round a DAC value and clamp it to 0..``value_max`` (1023: the authors' ``constrain``)."""
    v = int(round(value))
    return min(max(v, 0), value_max)


def frame(code, value=0):
    """One LTC1661 word as the 2 bytes to clock out, MSB first.

    >>> frame(CODE_LOAD_UPDATE_A, 139)   # 0x9000 | 139 << 2 = 0x9000 | 0x22C = 0x922C
    b'\\x92,'
    """
    if not 0 <= int(code) <= 0xF:
        raise ValueError(f'LTC1661 control code must be 0..15, got {code}')
    word = (int(code) << 12) | (clamp_value(value) << 2)
    return bytes(((word >> 8) & 0xFF, word & 0xFF))


def load_update_a(value):
    """The frame that loads DAC A (the left wheels) with ``value`` and updates both outputs."""
    return frame(CODE_LOAD_UPDATE_A, value)


def load_update_b(value):
    """The frame that loads DAC B (the right wheels) with ``value`` and updates both outputs."""
    return frame(CODE_LOAD_UPDATE_B, value)


def sleep_frame():
    """The frame that puts the LTC1661 to sleep (control code 0xE)."""
    return frame(CODE_SLEEP, 0)


def wake_frame():
    """The frame that wakes the LTC1661 up (control code 0xD)."""
    return frame(CODE_WAKE, 0)


@dataclass(frozen=True)
class MotorOutput:
    """What the hardware should show for one [left, right] command.

    ``dac_a``/``dac_b`` are the clamped magnitudes 0..1023; ``pins`` maps every role of
    :data:`ALL_ROLES` to HIGH/LOW.
    """

    dac_a: int
    dac_b: int
    pins: dict

    def frames(self):
        """The two SPI frames: left (A) then right (B)."""
        return [load_update_a(self.dac_a), load_update_b(self.dac_b)]


def _side(value, forward_level, value_max):
    """(dac magnitude, direction level, stop level) of one side.

    Value 0 -> stop asserted and direction left at the forward level (a defined state)."""
    magnitude = clamp_value(abs(value), value_max)
    if magnitude == 0:
        return 0, forward_level, STOPPED_LEVEL
    direction = forward_level if value > 0 else 1 - forward_level
    return magnitude, direction, RUNNING_LEVEL


def wheel_output(left, right, value_max=VALUE_MAX):
    """[left, right] signed DAC command (negative = reverse) -> :class:`MotorOutput`.

    |value| is clamped to ``value_max`` (1..1023, the full scale by default); a side whose
    clamped value is 0 gets its stop pins HIGH.
    """
    if isinstance(value_max, bool) or not isinstance(value_max, int) \
            or not 1 <= value_max <= VALUE_MAX:
        raise ValueError(f'value_max must be an integer in 1..{VALUE_MAX}, got {value_max!r}')
    a, dir_l, stop_l = _side(left, LEFT_FORWARD_LEVEL, value_max)
    b, dir_r, stop_r = _side(right, RIGHT_FORWARD_LEVEL, value_max)
    pins = {ENABLE_ROLE: ENABLE_LEVEL}
    pins.update({r: dir_l for r in LEFT_DIR_ROLES})
    pins.update({r: dir_r for r in RIGHT_DIR_ROLES})
    pins.update({r: stop_l for r in LEFT_STOP_ROLES})
    pins.update({r: stop_r for r in RIGHT_STOP_ROLES})
    return MotorOutput(a, b, pins)


def safe_output():
    """Both DACs 0 and all four stop pins HIGH (start, timeout, shutdown, bad input)."""
    return wheel_output(0, 0)
