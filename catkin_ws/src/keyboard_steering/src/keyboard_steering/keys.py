"""Keyboard teleop logic (ROS-free): terminal bytes -> key tokens -> a (v, omega) command.

Keys (the authors' plus arrows; upper case works too). Every key but h and q takes control
from the autopilot (teleop_lock true) at once:

    f / Up     forward at the current speed, straight
    b / Down   backward at the current speed, straight (only with drive_controller's
               ~allow_reverse; without it the key says so and does nothing)
    l / Left   turn left:  omega += omega_step, up to max_omega (the keys add up; f or b
               drive straight again; from a stop: a pivot, v = 0)
    r / Right  turn right: omega -= omega_step
    s          stop (command zero, motion remembered); s again resumes the remembered motion
    a          faster: the next speed step, back to the slowest after max_speed (the
               authors' wrap-around); a moving robot takes the new speed at once
    h          hand control back to the autopilot (teleop_lock false; also frees the lock
               a keyboard_steering that ended left held)
    q          quit: zero command, control kept (the robot stays stopped; also Ctrl-C,
               Ctrl-D)

Speeds follow the wheels' dead band: the slowest speed is the first that gives a wheel a
DAC code above 0 (``min_speed_mps``, from drive_controller's DAC fit), then speed_step
more at each a. A command whose wheels both fall in the dead band is shown as such.

The authors' node published DAC pairs (l = [0, speed], r = [speed, 0]); this one publishes
a twist so drive_controller's cap, timeout and stop_topic apply to manual driving too.
"""
from dataclasses import dataclass, field
import math

from p2p_nav_core.control.kinematics import wheel_speeds

UP, DOWN, RIGHT, LEFT = 'up', 'down', 'right', 'left'
QUIT, STOP, FASTER, HAND_BACK = 'q', 's', 'a', 'h'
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


def min_moving_speed(fit):
    """The slowest wheel speed (m/s, rounded up to the cm) whose DAC code is above 0 with
    ``fit`` (a :class:`p2p_nav_core.control.kinematics.DacFit`)."""
    v = (1.0 - fit.offset) / fit.gain_per_mps
    return math.ceil(round(v * 100.0, 6)) / 100.0


@dataclass
class Teleop:
    """The key state machine. ``command()`` is what to publish while ``in_control``;
    ``quit`` once q was pressed; ``note`` says why the last key did nothing, if it did not.

    ``fit`` and ``wheel_track_m`` (optional): drive_controller's DAC fit and wheel track,
    to show the wheels' DAC codes and the dead band; ``allow_reverse``: whether b can act.
    """

    speed_step_mps: float = 0.1
    max_speed_mps: float = 0.8
    omega_step_radps: float = 0.2
    max_omega_radps: float = 1.0
    min_speed_mps: float = 0.0     # the slowest speed; 0: speed_step_mps
    allow_reverse: bool = True
    fit: object = None
    wheel_track_m: float = 0.46
    level: int = 0                 # speed = slowest + level * speed_step_mps
    v_mps: float = 0.0             # the current (or, while stopped, remembered) motion
    omega_radps: float = 0.0
    stopped: bool = False
    quit: bool = False
    in_control: bool = False       # holds teleop_lock
    hand_backs: int = 0            # h presses: each one publishes teleop_lock false
    note: str = ''
    _levels: int = field(default=0, repr=False)

    def __post_init__(self):
        _positive('speed_step_mps', self.speed_step_mps)
        _positive('max_speed_mps', self.max_speed_mps)
        _positive('omega_step_radps', self.omega_step_radps)
        _positive('max_omega_radps', self.max_omega_radps)
        if self.max_speed_mps < self.slowest_mps:
            raise ValueError(f'max_speed_mps ({self.max_speed_mps}) must be >= the slowest '
                             f'speed ({self.slowest_mps})')
        self._levels = int(math.floor((self.max_speed_mps - self.slowest_mps)
                                      / self.speed_step_mps + 1e-9)) + 1

    @property
    def slowest_mps(self):
        """The first speed step: the dead band's edge, or speed_step_mps without one."""
        return self.min_speed_mps if self.min_speed_mps > 0 else self.speed_step_mps

    @property
    def speed_mps(self):
        return round(self.slowest_mps + self.level * self.speed_step_mps, 6)

    def handle(self, token):
        """Apply one token; returns True when it changed anything."""
        if self.quit:
            return False
        key = _ALIASES.get(token, token)
        key = key.lower() if len(key) == 1 else key
        self.note = ''
        if key == QUIT:
            self.quit = True
            self.v_mps = self.omega_radps = 0.0
            return True
        if key == HAND_BACK:
            # always a hand-back, also when this instance never had control: the lock may
            # be held by a keyboard_steering that ended (the robot stands until h)
            self.in_control, self.stopped = False, False
            self.v_mps = self.omega_radps = 0.0
            self.hand_backs += 1
            self.note = 'control handed back to the autopilot'
            return True
        if key not in ('f', 'b', 'l', 'r', STOP, FASTER):
            return False
        if key == 'b' and not self.allow_reverse:
            self.note = 'b: reverse is off (drive_controller ~allow_reverse false)'
            return False
        taking = not self.in_control
        self.in_control = True
        if key == 'f':
            self.v_mps, self.omega_radps, self.stopped = self.speed_mps, 0.0, False
        elif key == 'b':
            self.v_mps, self.omega_radps, self.stopped = -self.speed_mps, 0.0, False
        elif key in ('l', 'r'):
            if self.stopped:
                self.v_mps, self.omega_radps, self.stopped = 0.0, 0.0, False
            step = self.omega_step_radps if key == 'l' else -self.omega_step_radps
            self.omega_radps = round(max(-self.max_omega_radps,
                                         min(self.max_omega_radps, self.omega_radps + step)), 6)
        elif key == STOP:
            # taking control with s stops the robot; s again resumes what teleop drove
            self.stopped = True if taking else not self.stopped
        elif key == FASTER:
            self.level = self.level + 1 if self.level + 1 < self._levels else 0
            if self.v_mps != 0.0:
                self.v_mps = math.copysign(self.speed_mps, self.v_mps)
        return True

    def command(self):
        """(v m/s, omega rad/s) to publish now."""
        if self.quit or self.stopped or not self.in_control:
            return 0.0, 0.0
        return self.v_mps, self.omega_radps

    def wheels(self):
        """The (left, right) DAC codes drive_controller would write for ``command()``, or
        None without a fit."""
        if self.fit is None:
            return None
        out = []
        for speed in wheel_speeds(*self.command(), self.wheel_track_m):
            value, forward = self.fit.to_dac(speed, self.allow_reverse)
            out.append(value if forward else -value)
        return tuple(out)

    def status(self):
        """The one status line: command, wheels, speed setting, who has control, the note."""
        v, w = self.command()
        if self.quit:
            state = 'QUIT (control kept: the robot stays stopped)'
        elif not self.in_control:
            state = 'AUTOPILOT (a drive key takes control; h frees a lock left held)'
        elif self.stopped:
            state = 'STOPPED (s resumes, h hands back)'
        else:
            state = 'TELEOP (h hands back)'
        line = f'v {v:+.2f} m/s  omega {w:+.2f} rad/s  speed {self.speed_mps:.2f} m/s'
        wheels = self.wheels()
        if wheels is not None:
            line += f'  wheels {wheels[0]:+d} {wheels[1]:+d}'
            if (v, w) != (0.0, 0.0) and wheels == (0, 0):
                line += ' (dead band: the wheels do not move)'
        line += '  ' + state
        if self.note:
            line += '  | ' + self.note
        return line
