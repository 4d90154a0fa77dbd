"""Keyboard teleop logic (ROS-free): terminal bytes -> key tokens -> a (v, omega) command.

Keys (the authors' plus arrows; upper case works too):

    f / Up     forward at the current speed, straight
    b / Down   backward at the current speed, straight
    l / Left   turn left:  omega = +omega_step (v kept; from a stop: a pivot, v = 0)
    r / Right  turn right: omega = -omega_step
    s          stop (command zero, motion remembered); s again resumes the remembered motion
    a          faster: speed += speed_step, back to speed_step after max_speed (the authors'
               wrap-around); a moving robot takes the new speed at once, keeping its direction
    q          quit: zero command (also Ctrl-C, Ctrl-D)

The authors' node published DAC pairs (l = [0, speed], r = [speed, 0]); this one publishes
cmd_vel so drive_controller's cap, timeout and stop_topic apply to manual driving too.
"""
from dataclasses import dataclass, field
import math

UP, DOWN, RIGHT, LEFT = 'up', 'down', 'right', 'left'
QUIT, STOP, FASTER = 'q', 's', 'a'
_ARROWS = {'A': UP, 'B': DOWN, 'C': RIGHT, 'D': LEFT}
_ALIASES = {UP: 'f', DOWN: 'b', LEFT: 'l', RIGHT: 'r', '\x03': QUIT, '\x04': QUIT}
ESC = '\x1b'


class KeyDecoder:
    """Splits terminal input into tokens: single characters and the arrow names.

    Arrows are ESC [ A..D (or ESC O A..D in application-cursor mode). A sequence may be split
    across reads. Other escape sequences (ESC [ 3 ~, ...) are swallowed; an ESC followed by a
    plain character is dropped and the character kept.
    """

    def __init__(self):
        self._pending = ''           # '' | ESC | ESC + '[' / 'O' + parameter bytes

    def feed(self, text):
        tokens = []
        for ch in text:
            if not self._pending:
                if ch == ESC:
                    self._pending = ESC
                else:
                    tokens.append(ch)
            elif self._pending == ESC:
                if ch in '[O':
                    self._pending += ch
                elif ch == ESC:
                    self._pending = ESC
                else:
                    self._pending = ''
                    tokens.append(ch)
            else:
                # CSI / SS3 body: parameter bytes 0x20..0x3F, final byte 0x40..0x7E
                if 0x40 <= ord(ch) <= 0x7E:
                    body = self._pending[2:]
                    self._pending = ''
                    if not body and ch in _ARROWS:
                        tokens.append(_ARROWS[ch])
                elif 0x20 <= ord(ch) <= 0x3F:
                    self._pending += ch
                elif ch == ESC:
                    self._pending = ESC     # a new sequence starts
                else:
                    self._pending = ''      # malformed: drop the sequence
        return tokens


def _positive(name, value):
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or not value > 0:
        raise ValueError(f'{name} must be a finite number > 0, got {value!r}')
    return float(value)


@dataclass
class Teleop:
    """The key state machine. ``command()`` is what to publish; ``quit`` once q was pressed."""

    speed_step_mps: float = 0.1
    max_speed_mps: float = 0.8
    omega_step_radps: float = 0.2
    level: int = 1                 # speed = level * speed_step_mps
    v_mps: float = 0.0             # the current (or, while stopped, remembered) motion
    omega_radps: float = 0.0
    stopped: bool = False
    quit: bool = False
    _levels: int = field(default=0, repr=False)

    def __post_init__(self):
        _positive('speed_step_mps', self.speed_step_mps)
        _positive('max_speed_mps', self.max_speed_mps)
        _positive('omega_step_radps', self.omega_step_radps)
        if self.max_speed_mps < self.speed_step_mps:
            raise ValueError(f'max_speed_mps ({self.max_speed_mps}) must be >= speed_step_mps '
                             f'({self.speed_step_mps})')
        self._levels = int(math.floor(self.max_speed_mps / self.speed_step_mps + 1e-9))

    @property
    def speed_mps(self):
        return self.level * self.speed_step_mps

    def handle(self, token):
        """Apply one token; returns True when it changed anything."""
        if self.quit:
            return False
        key = _ALIASES.get(token, token)
        key = key.lower() if len(key) == 1 else key
        if key == QUIT:
            self.quit = True
            self.v_mps = self.omega_radps = 0.0
        elif key == 'f':
            self.v_mps, self.omega_radps, self.stopped = self.speed_mps, 0.0, False
        elif key == 'b':
            self.v_mps, self.omega_radps, self.stopped = -self.speed_mps, 0.0, False
        elif key in ('l', 'r'):
            if self.stopped:
                self.v_mps, self.stopped = 0.0, False
            self.omega_radps = self.omega_step_radps if key == 'l' else -self.omega_step_radps
        elif key == STOP:
            self.stopped = not self.stopped
        elif key == FASTER:
            self.level = self.level + 1 if self.level < self._levels else 1
            if self.v_mps != 0.0:
                self.v_mps = math.copysign(self.speed_mps, self.v_mps)
        else:
            return False
        return True

    def command(self):
        """(v m/s, omega rad/s) to publish now."""
        if self.quit or self.stopped:
            return 0.0, 0.0
        return self.v_mps, self.omega_radps

    def status(self):
        v, w = self.command()
        state = 'QUIT' if self.quit else 'STOPPED (s resumes)' if self.stopped else 'driving'
        return (f'v {v:+.2f} m/s  omega {w:+.2f} rad/s  speed setting {self.speed_mps:.2f} m/s'
                f'  {state}')
