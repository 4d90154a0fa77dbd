"""The simulated robot: a differential-drive plant driven by DAC values, and its sensors.

ROS-free; ``fake_robot`` wraps it. Every disturbance is a separate physical parameter with
its unit in its name, so a later calibration can fit each one to the field logs.

Plant (:class:`DiffDrivePlant`), integrated at a fixed step ``step_s``:

1. command -> wheel speed. DAC values ``[left, right]`` go through the inverse of the
   authors' fit (:meth:`p2p_nav_core.control.kinematics.DacFit.to_speed`): ``|DAC| <= dac_deadband``
   stops the wheel (0 by default: the fit's own "DAC <= 0 stops"), the value is capped at
   ``dac_max``, a negative value drives the wheel backwards. Alternatively a body twist
   (``set_twist``) gives the wheel speeds through :func:`kinematics.wheel_speeds`, capped
   at the fit's top speed.
   A DAC command (not a body twist) meets each side's own offset (two drivers, two DAC
   channels): the left fit's offset
   is ``dac_offset + dac_offset_mismatch / 2``, the right one's
   ``dac_offset - dac_offset_mismatch / 2`` (positive: at the same DAC value the right
   wheel runs faster, by ``dac_offset_mismatch / dac_gain_per_mps`` m/s wherever both
   wheels are out of the dead band).
2. motor gain mismatch: the left motor runs at ``1 - motor_gain_mismatch_frac / 2``, the
   right one at ``1 + motor_gain_mismatch_frac / 2`` of the commanded speed (positive:
   the right side is faster, so the robot curves to the left). With the offset mismatch
   the robot's turn-rate error is ``a + b v``: the two are told apart by runs at
   different speeds.
3. first-order motor lag with time constant ``motor_time_constant_s``, discretised exactly:
   ``w += (u - w) * (1 - exp(-step_s / tau))``.
4. slip: the ground moves at ``(1 - slip_frac)`` of the wheel surface speed, and skid
   steering loses a further ``turn_slip_frac`` of the wheel-speed difference (the
   effective track of a skid-steer robot is wider than the geometric one):
   ``v = (1 - slip) (w_l + w_r) / 2``, ``omega = (1 - slip) (1 - turn_slip) (w_r - w_l) / track``;
   a pivot on grass (the wheels turning in opposite directions, all four tyres scrubbing
   sideways) loses a further ``pivot_slip_frac`` of omega, in proportion to how opposite
   the wheels are: ``omega *= 1 - pivot_slip_frac * max(0, -w_l w_r) / max(w_l^2, w_r^2)``
   (the whole of it for w_l = -w_r, none with one wheel still or both forward).
   The four wheels resist a turn: the tyres must skid sideways before the body yaws, so a
   skid-steer platform on grass answers a small wheel-speed difference with no turn at
   all. ``turn_deadband_radps`` (Coulomb yaw friction) takes that much off the turn rate
   above, towards zero: ``omega = sign(omega) max(|omega| - turn_deadband, 0)`` (before the
   pivot loss; 0 by default: no dead band).
5. pose of the turning centre integrated along the exact arc of each step.

Sensors: :class:`GpsModel` (antenna offset, Gauss-Markov position noise per fix quality,
velocity noise, latency through :class:`StateHistory`, scheduled float / no-fix / outage
windows) and :class:`ImuModel` (heading noise, constant bias, random-walk drift, gyro
noise). All noise comes from :class:`SimRandom`, one seed for the whole run.
"""
from dataclasses import dataclass, field
import bisect
import math
from typing import NamedTuple

import numpy as np

from p2p_nav_core.nmea.write import format_gga, format_gst, format_rmc
from p2p_nav_core.control.kinematics import (DAC_GAIN_PER_MPS, DAC_MAX, DAC_OFFSET, WHEEL_TRACK_M,
                                             DacFit, unicycle_arc, wheel_speeds)
from p2p_nav_core.geo.angles import wrap_angle
from p2p_nav_core.geo.polyline import Polyline
from p2p_nav_core.nmea.write import QUALITY_INVALID, QUALITY_RTK_FIXED, QUALITY_RTK_FLOAT


def _check(cond, name, value, what):
    if not cond:
        raise ValueError(f'{name} must be {what}, got {value!r}')


def _finite(name, value):
    _check(isinstance(value, (int, float)) and math.isfinite(value), name, value,
           'a finite number')


# --------------------------------------------------------------------------------------
# Random numbers


class SimRandom:
    """Independent numpy Generators for each noise source, all from one ``seed``.

    The streams are spawned from one SeedSequence, so the same seed gives the same noise,
    and drawing more from one sensor does not change another sensor's noise.
    """

    def __init__(self, seed):
        _check(isinstance(seed, (int, np.integer)) and int(seed) >= 0, 'seed', seed,
               'an integer >= 0')
        self.seed = int(seed)
        gps, imu, spare = np.random.SeedSequence(self.seed).spawn(3)
        self.gps = np.random.default_rng(gps)
        self.imu = np.random.default_rng(imu)
        self.spare = np.random.default_rng(spare)


# --------------------------------------------------------------------------------------
# Plant


@dataclass(frozen=True)
class PlantParams:
    """Physical parameters of the plant (see the module doc for the equations)."""

    step_s: float = 0.01
    wheel_track_m: float = WHEEL_TRACK_M
    dac_gain_per_mps: float = DAC_GAIN_PER_MPS
    dac_offset: float = DAC_OFFSET
    dac_max: int = DAC_MAX
    dac_deadband: float = 0.0
    dac_offset_mismatch: float = 0.0
    motor_time_constant_s: float = 0.15
    motor_gain_mismatch_frac: float = 0.0
    slip_frac: float = 0.0
    turn_slip_frac: float = 0.0
    pivot_slip_frac: float = 0.0
    turn_deadband_radps: float = 0.0

    def __post_init__(self):
        for name in ('step_s', 'wheel_track_m', 'dac_gain_per_mps', 'dac_offset',
                     'dac_deadband', 'dac_offset_mismatch', 'motor_time_constant_s',
                     'motor_gain_mismatch_frac',
                     'slip_frac', 'turn_slip_frac', 'pivot_slip_frac',
                     'turn_deadband_radps'):
            _finite(name, getattr(self, name))
        _check(self.step_s > 0, 'step_s', self.step_s, '> 0')
        _check(self.wheel_track_m > 0, 'wheel_track_m', self.wheel_track_m, '> 0')
        _check(self.dac_deadband >= 0, 'dac_deadband', self.dac_deadband, '>= 0')
        _check(self.motor_time_constant_s >= 0, 'motor_time_constant_s',
               self.motor_time_constant_s, '>= 0')
        _check(-1.0 < self.motor_gain_mismatch_frac < 1.0, 'motor_gain_mismatch_frac',
               self.motor_gain_mismatch_frac, 'in (-1, 1)')
        _check(0.0 <= self.slip_frac < 1.0, 'slip_frac', self.slip_frac, 'in [0, 1)')
        _check(0.0 <= self.turn_slip_frac < 1.0, 'turn_slip_frac', self.turn_slip_frac,
               'in [0, 1)')
        _check(0.0 <= self.pivot_slip_frac < 1.0, 'pivot_slip_frac', self.pivot_slip_frac,
               'in [0, 1)')
        _check(self.turn_deadband_radps >= 0, 'turn_deadband_radps', self.turn_deadband_radps,
               '>= 0')
        self.fit()  # validates gain and dac_max

    def fit(self):
        """The :class:`DacFit` of these parameters (DAC gain, offset and ``dac_max``)."""
        return DacFit(self.dac_gain_per_mps, self.dac_offset, int(self.dac_max))

    def wheel_fits(self):
        """The (left, right) :class:`DacFit`: the offset split by ``dac_offset_mismatch``."""
        half = 0.5 * self.dac_offset_mismatch
        return (DacFit(self.dac_gain_per_mps, self.dac_offset + half, int(self.dac_max)),
                DacFit(self.dac_gain_per_mps, self.dac_offset - half, int(self.dac_max)))


class PlantState(NamedTuple):
    """True state of the robot: pose of the turning centre in ``map``, body twist, wheels.

    A named tuple, immutable as a frozen dataclass is but built five times faster: the
    plant makes one per 10 ms step, 4500 for a field line."""

    t_s: float
    x_m: float
    y_m: float
    theta_rad: float
    v_mps: float = 0.0
    omega_radps: float = 0.0
    wheel_left_mps: float = 0.0
    wheel_right_mps: float = 0.0


class DiffDrivePlant:
    """Differential-drive plant; call :meth:`set_dac` or :meth:`set_twist`, then :meth:`step`.

    The command is held until the next one (zero-order hold), exactly as the motor drivers
    hold the last DAC value.
    """

    def __init__(self, params=None, x_m=0.0, y_m=0.0, theta_rad=0.0, t_s=0.0):
        self.p = params if params is not None else PlantParams()
        self._fit = self.p.fit()
        self._wheel_fits = self.p.wheel_fits()
        for name, v in (('x_m', x_m), ('y_m', y_m), ('theta_rad', theta_rad), ('t_s', t_s)):
            _finite(name, v)
        self._t = float(t_s)
        self._x = float(x_m)
        self._y = float(y_m)
        self._th = wrap_angle(float(theta_rad))
        self._w = [0.0, 0.0]          # wheel surface speeds after the lag (m/s)
        self._u = [0.0, 0.0]          # commanded wheel speeds after the gain mismatch (m/s)
        self._v = 0.0
        self._om = 0.0
        tau = self.p.motor_time_constant_s
        self._alpha = 1.0 if tau == 0.0 else 1.0 - math.exp(-self.p.step_s / tau)
        m = self.p.motor_gain_mismatch_frac
        self._gain = (1.0 - 0.5 * m, 1.0 + 0.5 * m)

    # -- commands ---------------------------------------------------------------------

    def dac_to_speed(self, dac_value, side):
        """Signed wheel speed (m/s) a DAC value asks for, before gain mismatch and lag.

        ``side``: 0 the left wheel, 1 the right one (their offsets differ by
        ``dac_offset_mismatch``)."""
        d = float(dac_value)
        if not math.isfinite(d) or abs(d) <= self.p.dac_deadband:
            return 0.0
        return math.copysign(self._wheel_fits[side].to_speed(abs(d)), d)

    def set_dac(self, left, right):
        """Hold DAC values ``left``, ``right`` (negative = reverse) until the next command."""
        self._set_wheels(self.dac_to_speed(left, 0), self.dac_to_speed(right, 1))

    def set_twist(self, v_mps, omega_radps):
        """Hold a body twist (for controllers that bypass drive_controller).

        Each wheel speed is capped at the fit's top speed; a non-finite twist stops the
        wheels.
        """
        if not (math.isfinite(v_mps) and math.isfinite(omega_radps)):
            self._set_wheels(0.0, 0.0)
            return
        cap = self._fit.max_speed_mps
        vl, vr = wheel_speeds(v_mps, omega_radps, self.p.wheel_track_m)
        self._set_wheels(min(max(vl, -cap), cap), min(max(vr, -cap), cap))

    def _set_wheels(self, left_mps, right_mps):
        self._u = [self._gain[0] * left_mps, self._gain[1] * right_mps]

    # -- integration ------------------------------------------------------------------

    def step(self):
        """Advance one fixed step; returns the new :class:`PlantState`."""
        dt = self.p.step_s
        a = self._alpha
        self._w = [w + (u - w) * a for w, u in zip(self._w, self._u)]
        keep = 1.0 - self.p.slip_frac
        v = keep * 0.5 * (self._w[0] + self._w[1])
        wl, wr = self._w
        om = keep * (1.0 - self.p.turn_slip_frac) * (wr - wl) / self.p.wheel_track_m
        if self.p.turn_deadband_radps:
            om = math.copysign(max(abs(om) - self.p.turn_deadband_radps, 0.0), om)
        if self.p.pivot_slip_frac and wl * wr < 0.0:
            om *= 1.0 - self.p.pivot_slip_frac * (-wl * wr) / max(wl * wl, wr * wr)
        self._x, self._y, th1 = unicycle_arc(self._x, self._y, self._th, v, om, dt)
        self._th = wrap_angle(th1)
        self._v, self._om = v, om
        self._t += dt
        return self.state

    @property
    def state(self):
        """The current true :class:`PlantState`."""
        return PlantState(self._t, self._x, self._y, self._th, self._v, self._om,
                          self._w[0], self._w[1])


# --------------------------------------------------------------------------------------
# Start pose


def track_heading_at(track_xy, station_m=0.0, chord_m=1.0):
    """Heading (rad, ENU) of a track at ``station_m`` metres along it, along a chord.

    ``track_xy``: (N, 2) m, or a :class:`Polyline`. From the point at ``station_m`` to the
    point ``chord_m`` further along; within ``chord_m`` of the end, along the last
    ``chord_m`` (the whole track if shorter). A chord rather than one 2 cm segment, so
    digitising noise of dense tracks does not tilt the heading.
    """
    line = track_xy if isinstance(track_xy, Polyline) else Polyline(track_xy)
    length = line.length_m
    s0 = min(max(station_m, 0.0), length)
    s1 = min(s0 + chord_m, length)
    if s1 - s0 < min(chord_m, length):
        s0 = max(length - chord_m, 0.0)
    x = np.interp([s0, s1], line.stations, line.points[:, 0])
    y = np.interp([s0, s1], line.stations, line.points[:, 1])
    return math.atan2(y[1] - y[0], x[1] - x[0])


def track_start_heading(track_xy, chord_m=1.0):
    """Heading (rad, ENU) of the start of a track, along a chord of ``chord_m`` metres.

    ``track_xy``: (N, 2) m, or a :class:`Polyline`. From the first point to the point
    ``chord_m`` further along (the whole track if shorter): :func:`track_heading_at` 0.
    """
    return track_heading_at(track_xy, 0.0, chord_m)


def start_pose(track_xy, start_offset_m=0.0, start_yaw_rad=0.0, chord_m=1.0,
               start_station_m=0.0):
    """(x m, y m, theta rad) of a start beside a track point, turned from its heading.

    The start is ``start_offset_m`` to the LEFT (negative: right) of the track's point
    ``start_station_m`` metres along it (0: the first point; at most the track's length,
    else ValueError naming it), and ``start_yaw_rad`` counter-clockwise from the track's
    heading there (:func:`track_heading_at` along ``chord_m``). ``track_xy``: (N, 2) m, or
    a :class:`Polyline`.
    """
    _finite('start_offset_m', start_offset_m)
    _finite('start_yaw_rad', start_yaw_rad)
    _finite('start_station_m', start_station_m)
    line = track_xy if isinstance(track_xy, Polyline) else Polyline(track_xy)
    if not 0.0 <= start_station_m <= line.length_m:
        raise ValueError(f'start_station_m must lie on the track, 0 .. {line.length_m:.3f} m, '
                         f'got {start_station_m}')
    h = track_heading_at(line, start_station_m, chord_m)
    x0 = float(np.interp(start_station_m, line.stations, line.points[:, 0]))
    y0 = float(np.interp(start_station_m, line.stations, line.points[:, 1]))
    return (float(x0 - start_offset_m * math.sin(h)), float(y0 + start_offset_m * math.cos(h)),
            wrap_angle(h + start_yaw_rad))


# --------------------------------------------------------------------------------------
# State history (sensor latency)


class StateHistory:
    """The recent true states, to sample a sensor with a latency (zero-order hold)."""

    def __init__(self, max_age_s=2.0):
        _check(max_age_s > 0, 'max_age_s', max_age_s, '> 0')
        self.max_age_s = float(max_age_s)
        self._t = []
        self._s = []

    def append(self, state):
        """Record a :class:`PlantState`, in time order; old ones are dropped in batches.

        States older than ``max_age_s`` before the newest are dropped once more than 64 of
        them have piled up; a state older than the last one raises ``ValueError``.
        """
        if self._t and state.t_s < self._t[-1]:
            raise ValueError('StateHistory: states must be appended in time order')
        self._t.append(state.t_s)
        self._s.append(state)
        cut = bisect.bisect_left(self._t, state.t_s - self.max_age_s)
        if cut > 64:
            del self._t[:cut]
            del self._s[:cut]

    def at(self, t_s):
        """The last state at or before ``t_s`` (the oldest kept one if none is that old)."""
        if not self._t:
            raise LookupError('StateHistory is empty')
        i = bisect.bisect_right(self._t, t_s + 1e-9) - 1
        return self._s[max(i, 0)]


# --------------------------------------------------------------------------------------
# GPS


GPS_EVENT_KINDS = ('float', 'flicker', 'jump', 'empty', 'no_fix', 'outage', 'disconnect')
# When windows overlap the worst one wins (a flicker's float spells count as float).
_GPS_SEVERITY = {'fix': 0, 'jump': 1, 'float': 2, 'empty': 3, 'no_fix': 4, 'outage': 5,
                 'disconnect': 6}
# A flicker window's float spells: this long, this far apart (s) unless given.
FLICKER_FLOAT_S = 0.3
FLICKER_MIN_GAP_S = 1.0
FLICKER_MAX_GAP_S = 2.0


@dataclass(frozen=True)
class GpsEvent:
    """A scheduled GPS window: ``kind`` for ``duration_s`` from ``start_s``.

    ``float``: RTK float (quality 5, float noise); ``jump``: an RTK fix displaced by
    (``dx_m`` east, ``dy_m`` north), e.g. a wrong ambiguity fix or multipath; ``empty``:
    sentences whose every field is empty (valid checksum); ``no_fix``: sentences keep
    coming but without a position (GGA quality 0, RMC status V); ``outage``: no output at
    all, the connection stays open (a silent link); ``disconnect``: the receiver's server
    is gone: connections are closed and new ones refused (the caller does the socket part);
    ``flicker``: RTK fixed interrupted by spells of float, as under trees: a float of
    ``float_s`` every ``min_gap_s`` to ``max_gap_s`` (uniform, from ``seed``: the same
    window flickers the same way every run), the first one at the window's start.
    """

    kind: str
    start_s: float
    duration_s: float
    dx_m: float = 0.0
    dy_m: float = 0.0
    float_s: float = FLICKER_FLOAT_S
    min_gap_s: float = FLICKER_MIN_GAP_S
    max_gap_s: float = FLICKER_MAX_GAP_S
    seed: float = 0.0

    def __post_init__(self):
        _check(self.kind in GPS_EVENT_KINDS, 'gps event kind', self.kind,
               f'one of {GPS_EVENT_KINDS}')
        _finite('gps event start_s', self.start_s)
        _finite('gps event duration_s', self.duration_s)
        _check(self.duration_s > 0, 'gps event duration_s', self.duration_s, '> 0')
        _finite('gps event dx_m', self.dx_m)
        _finite('gps event dy_m', self.dy_m)
        _check(self.float_s > 0, 'gps event float_s', self.float_s, '> 0')
        _check(self.min_gap_s >= self.float_s, 'gps event min_gap_s', self.min_gap_s,
               f'>= float_s ({self.float_s})')
        _check(self.max_gap_s >= self.min_gap_s, 'gps event max_gap_s', self.max_gap_s,
               f'>= min_gap_s ({self.min_gap_s})')
        spells = ()
        if self.kind == 'flicker':
            rng = np.random.default_rng(int(self.seed))
            t, out = self.start_s, []
            while t < self.start_s + self.duration_s:
                out.append(t)
                t += rng.uniform(self.min_gap_s, self.max_gap_s)
            spells = tuple(out)
        object.__setattr__(self, '_spells', spells)

    def active(self, t_s):
        """Whether the window covers ``t_s`` (s, on the event clock): start <= t_s < end.

        A flicker is active only during its float spells."""
        if not self.start_s <= t_s < self.start_s + self.duration_s:
            return False
        if self.kind != 'flicker':
            return True
        i = bisect.bisect_right(self._spells, t_s) - 1
        return i >= 0 and t_s < self._spells[i] + self.float_s

    @property
    def effect(self):
        """What the receiver reports while the window is active (a flicker: float)."""
        return 'float' if self.kind == 'flicker' else self.kind

    @classmethod
    def from_dict(cls, d):
        """A :class:`GpsEvent` from a mapping, as the fault parameters give it.

        ``{type|kind: ..., start_s: ..., duration_s: ...}`` (or ``end_s``), and
        ``dx_m``/``dy_m`` for a jump; ``ValueError`` naming what is wrong.
        """
        kind, start, duration, extra = _window_from_dict(
            d, 'gps event', ('dx_m', 'dy_m', 'float_s', 'min_gap_s', 'max_gap_s', 'seed'))
        return cls(kind, start, duration, **extra)


def _window_from_dict(d, what, extra_keys):
    """(kind, start_s, duration_s, {extra key: float}) of a fault window given as
    ``{type|kind, start_s, duration_s|end_s, extra...}``; ValueError naming what is wrong."""
    if not isinstance(d, dict):
        raise ValueError(f'a {what} must be a mapping, got {d!r}')
    known = {'type', 'kind', 'start_s', 'duration_s', 'end_s'} | set(extra_keys)
    unknown = set(d) - known
    if unknown:
        raise ValueError(f'{what} {d!r}: unknown key(s) {sorted(unknown)}; '
                         f'known: {sorted(known)}')
    if 'start_s' not in d:
        raise ValueError(f'{what} {d!r}: start_s is missing')
    start = float(d['start_s'])
    if 'duration_s' in d:
        duration = float(d['duration_s'])
    elif 'end_s' in d:
        duration = float(d['end_s']) - start
    else:
        raise ValueError(f'{what} {d!r}: give duration_s or end_s')
    extra = {k: float(d[k]) for k in extra_keys if k in d}
    return str(d.get('kind', d.get('type'))), start, duration, extra


@dataclass(frozen=True)
class GpsParams:
    """GPS receiver model. Noise sigmas are per horizontal axis (east, north)."""

    fix_noise_m: float = 0.015
    float_noise_m: float = 0.2
    noise_correlation_time_s: float = 0.0
    velocity_noise_mps: float = 0.03
    latency_s: float = 0.05
    antenna_offset_m: float = 0.0
    antenna_offset_left_m: float = 0.0
    events: tuple = field(default_factory=tuple)

    def __post_init__(self):
        for name in ('fix_noise_m', 'float_noise_m', 'noise_correlation_time_s',
                     'velocity_noise_mps', 'latency_s', 'antenna_offset_m',
                     'antenna_offset_left_m'):
            _finite(name, getattr(self, name))
        for name in ('fix_noise_m', 'float_noise_m', 'noise_correlation_time_s',
                     'velocity_noise_mps', 'latency_s'):
            _check(getattr(self, name) >= 0, name, getattr(self, name), '>= 0')
        for e in self.events:
            _check(isinstance(e, GpsEvent), 'events', e, 'a tuple of GpsEvent')


@dataclass(frozen=True)
class GpsSample:
    """One GPS epoch: quality (NMEA GGA code), antenna position and velocity in ``map``."""

    status: str                 # fix | float | no_fix | empty
    quality: int
    x_m: float = float('nan')
    y_m: float = float('nan')
    vx_mps: float = float('nan')    # east
    vy_mps: float = float('nan')    # north

    @property
    def speed_mps(self):
        """Horizontal speed over ground (m/s)."""
        return math.hypot(self.vx_mps, self.vy_mps)

    @property
    def course_deg(self):
        """Track over ground, degrees clockwise from true north (the RMC field)."""
        return math.degrees(math.atan2(self.vx_mps, self.vy_mps)) % 360.0


def gps_sentences(sample, utc_s, lat, lon, num_sats, hdop, gst_sigma_m=None):
    """The NMEA text a receiver sends for ``sample`` (:class:`GpsSample`): GGA + RMC (+ GST).

    ``utc_s``: the epoch's UTC (UNIX s); ``lat``, ``lon``: the sample's position (deg; not
    used without a fix); ``num_sats`` and ``hdop`` as the GGA shows them; ``gst_sigma_m``: a
    GST of that standard deviation too (None: none). fake_robot sends this on its NMEA
    port, and the ROS-free loop parses it as reach_rs_driver does."""
    if sample.status == 'no_fix':
        return (format_gga(utc_s, None, None, quality=sample.quality,
                           num_sats=min(num_sats, 3), hdop=hdop)
                + format_rmc(utc_s, None, None, 0.0, 0.0, valid=False))
    mode = 'R' if sample.status == 'fix' else 'F'
    text = (format_gga(utc_s, lat, lon, quality=sample.quality, num_sats=num_sats, hdop=hdop)
            + format_rmc(utc_s, lat, lon, sample.speed_mps, sample.course_deg, valid=True,
                         mode=mode))
    if gst_sigma_m is not None:
        text += format_gst(utc_s, gst_sigma_m, gst_sigma_m, 2.0 * gst_sigma_m,
                           semi_major_m=gst_sigma_m, semi_minor_m=gst_sigma_m,
                           orientation_deg=0.0)
    return text


class GpsModel:
    """Turns a true :class:`PlantState` into what the receiver reports."""

    def __init__(self, params, rng):
        self.p = params
        self.rng = rng
        self._err = np.zeros(2)      # current (Gauss-Markov) position error, unit variance
        self._last_t = None
        self._added = []             # events injected while running (add_event)

    def add_event(self, event):
        """Schedule one more :class:`GpsEvent` (e.g. injected at run time)."""
        if not isinstance(event, GpsEvent):
            raise ValueError(f'not a GpsEvent: {event!r}')
        self._added.append(event)

    def _active(self, t_run_s):
        return [e for e in tuple(self.p.events) + tuple(self._added) if e.active(t_run_s)]

    def status(self, t_run_s):
        """The worst GPS window active at ``t_run_s``, or ``'fix'`` when none is.

        One of fix | jump | float | empty | no_fix | outage | disconnect. ``t_run_s``:
        seconds on the event clock; ``None`` = the event clock has not started: plain fix.
        """
        worst = 'fix'
        if t_run_s is None:
            return worst
        for e in self._active(t_run_s):
            if _GPS_SEVERITY[e.effect] > _GPS_SEVERITY[worst]:
                worst = e.effect
        return worst

    def jump_offset(self, t_run_s):
        """(dx_m, dy_m): the sum of the active jump windows' displacements.

        ``t_run_s``: seconds on the event clock (``None``: not started, no jump).
        """
        if t_run_s is None:
            return 0.0, 0.0
        jumps = [e for e in self._active(t_run_s) if e.kind == 'jump']
        return sum(e.dx_m for e in jumps), sum(e.dy_m for e in jumps)

    def antenna(self, state):
        """True antenna position (m) and velocity (m/s), east and north, of a state."""
        c, s = math.cos(state.theta_rad), math.sin(state.theta_rad)
        fx, ly = self.p.antenna_offset_m, self.p.antenna_offset_left_m
        ox, oy = fx * c - ly * s, fx * s + ly * c
        # v_antenna = v_centre + omega x r
        vx = state.v_mps * c - state.omega_radps * oy
        vy = state.v_mps * s + state.omega_radps * ox
        return state.x_m + ox, state.y_m + oy, vx, vy

    def _unit_error(self, t_s):
        """Unit-variance position error, white or first-order Gauss-Markov in time."""
        tc = self.p.noise_correlation_time_s
        w = self.rng.standard_normal(2)
        if tc == 0.0 or self._last_t is None:
            self._err = w
        else:
            a = math.exp(-max(t_s - self._last_t, 0.0) / tc)
            self._err = a * self._err + math.sqrt(1.0 - a * a) * w
        self._last_t = t_s
        return self._err

    def measure(self, state, t_run_s=None):
        """The epoch of ``state`` (already delayed by the caller, see :class:`StateHistory`).

        ``t_run_s``: seconds on the event clock (see :meth:`status`). Returns a
        :class:`GpsSample`, or ``None`` during an outage or a disconnect (nothing is sent).
        """
        st = self.status(t_run_s)
        if st in ('outage', 'disconnect'):
            return None
        if st in ('no_fix', 'empty'):
            return GpsSample(st, QUALITY_INVALID)
        x, y, vx, vy = self.antenna(state)
        sigma = self.p.float_noise_m if st == 'float' else self.p.fix_noise_m
        ex, ey = sigma * self._unit_error(state.t_s)
        nv = self.p.velocity_noise_mps * self.rng.standard_normal(2)
        q = QUALITY_RTK_FLOAT if st == 'float' else QUALITY_RTK_FIXED
        jx, jy = self.jump_offset(t_run_s)
        return GpsSample('float' if st == 'float' else 'fix', q, x + ex + jx, y + ey + jy,
                         vx + nv[0], vy + nv[1])


# --------------------------------------------------------------------------------------
# IMU


@dataclass(frozen=True)
class ImuParams:
    """IMU heading (fused yaw, ENU) and gyro model."""

    heading_noise_rad: float = 0.005
    heading_bias_rad: float = 0.0
    # the bias of each start-up: heading_bias_rad plus a draw of this standard deviation,
    # once per model (the AHRS settles to another offset at every power-up); 0 = none
    heading_bias_sd_rad: float = 0.0
    heading_drift_rad_per_sqrt_s: float = 0.0
    gyro_noise_radps: float = 0.005
    gyro_bias_radps: float = 0.0
    # a slowly wandering heading error (first-order Gauss-Markov): its standard deviation
    # and correlation time; 0 = none (the magnetometer disturbed along the field)
    heading_wander_rad: float = 0.0
    heading_wander_time_s: float = 10.0
    # a magnetometer's residual calibration error as a function of the true heading:
    # hard iron, amplitude * sin(theta + phase); soft iron, the same in 2 theta
    heading_hard_iron_rad: float = 0.0
    heading_hard_iron_phase_rad: float = 0.0
    heading_soft_iron_rad: float = 0.0
    heading_soft_iron_phase_rad: float = 0.0
    # the fused yaw lags the true heading: a first-order filter of this time constant (s);
    # 0 = none (an AHRS filter trusting its magnetometer slowly)
    heading_lag_s: float = 0.0

    def __post_init__(self):
        for name in ('heading_noise_rad', 'heading_bias_rad', 'heading_bias_sd_rad',
                     'heading_drift_rad_per_sqrt_s', 'gyro_noise_radps', 'gyro_bias_radps',
                     'heading_wander_rad', 'heading_wander_time_s', 'heading_hard_iron_rad',
                     'heading_hard_iron_phase_rad', 'heading_soft_iron_rad',
                     'heading_soft_iron_phase_rad', 'heading_lag_s'):
            _finite(name, getattr(self, name))
        for name in ('heading_noise_rad', 'heading_bias_sd_rad', 'heading_drift_rad_per_sqrt_s',
                     'gyro_noise_radps', 'heading_wander_rad', 'heading_hard_iron_rad',
                     'heading_soft_iron_rad', 'heading_lag_s'):
            _check(getattr(self, name) >= 0, name, getattr(self, name), '>= 0')
        _check(self.heading_wander_time_s > 0, 'heading_wander_time_s',
               self.heading_wander_time_s, '> 0')


class ImuModel:
    """The IMU's fused yaw and gyro z rate of a true state, with their errors.

    yaw = lag(theta) + bias + drift(t) + wander(t) + iron(theta) + white noise; gyro =
    omega + bias + white noise. The yaw's bias is ``heading_bias_rad`` plus, when
    ``heading_bias_sd_rad`` > 0, one draw per model (per start-up, at its first reading).
    drift is a random walk, wander a first-order Gauss-Markov
    process (its first value drawn from its stationary law), iron the heading-dependent
    error of a magnetometer (:meth:`iron_error`), lag a first-order filter of the true
    heading (the AHRS fusion). The wander draws from the IMU stream only when it is on, so
    runs without it keep their noise."""

    def __init__(self, params, rng):
        self.p = params
        self.rng = rng
        self.drift_rad = 0.0
        self.wander_rad = None
        self.lagged_rad = None
        self.startup_bias_rad = None    # this start-up's draw, at the first reading
        self._last_t = None

    def iron_error(self, theta_rad):
        """The heading-dependent yaw error (rad) at true heading ``theta_rad``."""
        p = self.p
        return (p.heading_hard_iron_rad * math.sin(theta_rad + p.heading_hard_iron_phase_rad)
                + p.heading_soft_iron_rad
                * math.sin(2.0 * theta_rad + p.heading_soft_iron_phase_rad))

    def _wander(self, t_s):
        """The Gauss-Markov heading wander (rad) at ``t_s``."""
        sigma = self.p.heading_wander_rad
        if sigma == 0.0:
            return 0.0
        if self.wander_rad is None or self._last_t is None:
            self.wander_rad = sigma * self.rng.standard_normal()
        else:
            a = math.exp(-max(t_s - self._last_t, 0.0) / self.p.heading_wander_time_s)
            self.wander_rad = (a * self.wander_rad
                               + sigma * math.sqrt(1.0 - a * a) * self.rng.standard_normal())
        return self.wander_rad

    def _lagged(self, state):
        """The true heading through the first-order lag (rad; itself without a lag)."""
        tau = self.p.heading_lag_s
        if tau == 0.0:
            return state.theta_rad
        if self.lagged_rad is None or self._last_t is None:
            self.lagged_rad = state.theta_rad
        else:
            a = 1.0 - math.exp(-max(state.t_s - self._last_t, 0.0) / tau)
            self.lagged_rad = wrap_angle(
                self.lagged_rad + a * wrap_angle(state.theta_rad - self.lagged_rad))
        return self.lagged_rad

    def measure(self, state):
        """(yaw_rad wrapped, gyro_z_radps) of a true state."""
        if self.startup_bias_rad is None:
            sd = self.p.heading_bias_sd_rad
            self.startup_bias_rad = sd * self.rng.standard_normal() if sd > 0.0 else 0.0
        if self._last_t is not None and self.p.heading_drift_rad_per_sqrt_s > 0.0:
            dt = max(state.t_s - self._last_t, 0.0)
            self.drift_rad += (self.p.heading_drift_rad_per_sqrt_s * math.sqrt(dt)
                               * self.rng.standard_normal())
        wander = self._wander(state.t_s)
        theta = self._lagged(state)
        self._last_t = state.t_s
        n_yaw, n_gyro = self.rng.standard_normal(2)
        yaw = wrap_angle(theta + self.p.heading_bias_rad + self.startup_bias_rad
                         + self.drift_rad + wander
                         + self.iron_error(state.theta_rad)
                         + self.p.heading_noise_rad * n_yaw)
        gyro = state.omega_radps + self.p.gyro_bias_radps + self.p.gyro_noise_radps * n_gyro
        return yaw, gyro


IMU_FAULT_KINDS = ('silence', 'stale_stamp', 'zero_quaternion', 'non_unit_quaternion',
                   'no_orientation')


@dataclass(frozen=True)
class ImuFault:
    """A window in which the IMU output is broken: ``kind`` for ``duration_s`` from ``start_s``.

    ``start_s`` is on the GPS events' clock (s). ``silence`` = nothing published;
    ``stale_stamp`` = header stamps frozen at the window's start; ``zero_quaternion`` =
    orientation (0, 0, 0, 0); ``non_unit_quaternion`` = the true quaternion times ``scale``
    (1.5); ``no_orientation`` = orientation_covariance[0] = -1 ("not provided").
    """

    kind: str
    start_s: float
    duration_s: float
    scale: float = 1.5

    def __post_init__(self):
        _check(self.kind in IMU_FAULT_KINDS, 'imu fault kind', self.kind,
               f'one of {IMU_FAULT_KINDS}')
        _finite('imu fault start_s', self.start_s)
        _finite('imu fault duration_s', self.duration_s)
        _check(self.duration_s > 0, 'imu fault duration_s', self.duration_s, '> 0')
        _finite('imu fault scale', self.scale)

    def active(self, t_s):
        """Whether the window covers ``t_s`` (s, on the event clock; None: not started)."""
        return t_s is not None and self.start_s <= t_s < self.start_s + self.duration_s

    @classmethod
    def from_dict(cls, d):
        """From ``{type|kind, start_s, duration_s|end_s[, scale]}``."""
        kind, start, duration, extra = _window_from_dict(d, 'imu fault', ('scale',))
        return cls(kind, start, duration, **extra)
