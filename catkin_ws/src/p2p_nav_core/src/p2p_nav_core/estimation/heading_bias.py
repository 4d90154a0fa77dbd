"""The IMU heading bias, estimated online from the GPS course while the robot drives.

A magnetometer heading is off by a degree or more (declination, motor currents, the
battery); imu_driver's ``yaw_offset_rad`` cancels what is known (``scripts/heading_check``
measures it from a bag), and what is left stays: with SMC a heading bias b leaves a
standing cross-track offset of tan(b) / v_r (5.8 cm for 1 deg at 0.3 m/s), with PID on the
heading error about the look-ahead distance times tan(b). On a field covered swath by swath
an offset to one side of the direction of travel opens a gap of twice it between every
second pair of swaths. The GPS course does not have that bias, so the filter need not trust
the magnetometer's absolute heading, only its changes.

:class:`HeadingBiasEstimator`: each new fix closes a chord with the latest earlier fix at
least ``min_baseline_m`` away (at most ``max_chord_s`` older). The chord's direction is the
mean heading over it, weighted by distance (to first order in the heading's swings; on an
arc of constant curvature exactly). So the IMU yaw averaged over the chord, each interval
between two fixes weighted by the distance driven in it, minus the chord's direction,
measures the bias: also while a controller wiggles the heading by a few degrees (PID does,
at +-1.4 rad/s), and a robot accelerating after a turn weighs its first slow centimetres
little. A chord counts when the robot moved at ``min_speed_mps`` or more, its NET turn rate
over the chord (the yaw change over its duration) stayed within ``max_turn_rate_radps`` (a
pivot or a curve is left out), and the measurement lies within ``gate_rad`` of the
estimate (a reversing robot, a GPS glitch; for the first :data:`GATE_AFTER` chords within
``max_bias_rad`` + ``gate_rad`` of 0). The estimate is the running mean of the
measurements for the first ``time_constant_s`` / fix period of them, then a first-order
low-pass: each chord's gain is its fix's period over ``time_constant_s`` (the chords
overlap: one per fix, not one per baseline), so the first chord after a turn or a stop
weighs as much as any other; capped at ``max_bias_rad``.

A heading wrong beyond what the estimate may learn (a compass yaw taken for ENU: a quarter
turn; an IMU mounted backwards; a robot driven in reverse) gives chords farther than
``max_bias_rad`` + ``gate_rad`` from the estimate, which it rejects: their run (chords of
a net turn rate up to :data:`DISAGREEMENT_MAX_TURN_RATE_RADPS`, at most
:data:`DISAGREEMENT_MAX_GAP_S` apart) is :attr:`HeadingBiasEstimator.disagreement`, and
odometry_source stops when it lasts :data:`DISAGREEMENT_S`, or when the same holds sample
by sample for the GPS course over ground (:class:`CourseCheck`).

Fix stamps: a fix stamped at its receipt (reach_rs_driver's default) is late by the GPS
latency, which shifts the chord in time and so costs turn rate x latency on a curve; hence
the low net turn-rate limit (0.05 rad/s: 0.3 deg for 0.1 s), as ``scripts/heading_check``
uses. The fixes are positions of the antenna; a lever arm turns the antenna's chord on an
arc by about atan(lever * curvature), below 0.3 deg for 0.3 m on a 60 m radius; the
turn-rate limit keeps tighter curves out. odometry_source feeds only the fixes its filter
accepted.
"""
from collections import deque
from dataclasses import dataclass
import math

from p2p_nav_core.geo.angles import wrap_angle

DEFAULT_TIME_CONSTANT_S = 20.0
DEFAULT_MIN_BASELINE_M = 1.0
DEFAULT_MAX_CHORD_S = 10.0
DEFAULT_MIN_SPEED_MPS = 0.15
DEFAULT_MAX_TURN_RATE_RADPS = 0.05      # net, 2.9 deg/s: x 0.1 s of fix latency = 0.3 deg
DEFAULT_GATE_RAD = 0.3
DEFAULT_MAX_BIAS_RAD = 0.35
GATE_AFTER = 20                         # chords before the gate is around the estimate
#: A fix less certain than this (its larger standard deviation, m) closes no chord and
#: starts none: an RTK float fix (decimetres) would turn a 1 m chord by ten degrees.
MAX_FIX_SIGMA_M = 0.1
#: Chords farther than the cap plus the gate from the estimate, one after the other for
#: this long (s), and the heading is wrong beyond what the estimate may learn: the robot
#: stops (odometry_source; :attr:`HeadingBiasEstimator.disagreement`). 3 s of chords is
#: 30 fixes at 10 Hz, a metre driven at 0.3 m/s past the first chord's metre.
DISAGREEMENT_S = 3.0
#: ... on chords of a net turn rate up to this (rad/s): a robot a quarter turn off circles,
#: and few chords are as straight as the estimate's. At 0.2 rad/s the chord's latency
#: error is 0.02 rad for 0.1 s, a 0.3 m lever arm's atan(0.2) = 0.2 rad at 0.3 m/s: with
#: the largest bias the estimate holds (0.35) under the 0.65 rad that counts.
DISAGREEMENT_MAX_TURN_RATE_RADPS = 0.2
#: ... with no more than this between two of its chords (s): a run is chords in a row, not
#: two far apart with the chords between them left out (slow, turning, an RTK float fix).
#: 1.5 s: a 10 Hz receiver gives a chord per 0.1 s while it drives, a 1 Hz one per 1 s.
DISAGREEMENT_MAX_GAP_S = 1.5


@dataclass(frozen=True)
class Disagreement:
    """A run of samples (chords, or GPS course samples) that disagree with the estimate.

    Beyond the cap and the gate: the first and last sample's stamps (s), the last
    measurement (rad), the number of samples."""

    first_s: float
    last_s: float
    measured_rad: float
    samples: int

    @property
    def duration_s(self):
        """From the first sample of the run to its last (s)."""
        return self.last_s - self.first_s


def extend_run(run, t_s, measured_rad):
    """``run`` (a :class:`Disagreement` or None) with one more disagreeing sample.

    The sample at ``t_s`` starts a new run when there was none or the last sample is more
    than :data:`DISAGREEMENT_MAX_GAP_S` old."""
    if run is not None and t_s - run.last_s > DISAGREEMENT_MAX_GAP_S:
        run = None
    return Disagreement(t_s if run is None else run.first_s, t_s, measured_rad,
                        1 if run is None else run.samples + 1)


class CourseCheck:
    """The IMU heading against the GPS course over ground (the ``vel`` topic), sample by sample.

    For a heading wrong beyond what the bias estimate may learn.
    The chords of :class:`HeadingBiasEstimator` need a history of fixes the filter accepted,
    and a heading wrong enough makes the filter reject fixes and restart, which forgets it:
    with fuzzy_pid and an IMU 180 deg off the chords came in bursts, and the robot drove
    96 m before 3 s of them lined up (a reviewer). A GPS velocity needs no history. A sample
    counts at ``min_speed_mps`` or more and an IMU turn rate of at most
    ``max_turn_rate_radps`` (the antenna's lever arm turns its course by atan(lever *
    omega / v): 0.2 rad for 0.3 m at 0.1 rad/s and 0.15 m/s); it disagrees when the IMU
    yaw less the bias estimate is more than ``limit_rad`` from the course.
    :attr:`disagreement` is the run of such samples (:func:`extend_run`); a sample within
    the limit ends it. A GPS speed noise of 0.03 m/s turns the course at 0.15 m/s by 0.2 rad
    (1 sigma): one sample in a few hundred beyond 0.65 rad, never 3 s of them in a row.
    """

    def __init__(self, limit_rad, min_speed_mps=DEFAULT_MIN_SPEED_MPS,
                 max_turn_rate_radps=0.1):
        self.limit_rad = float(limit_rad)
        self.min_speed_mps = float(min_speed_mps)
        self.max_turn_rate_radps = float(max_turn_rate_radps)
        self.disagreement = None

    def clear(self):
        """Forget the run (teleop, a reverse command)."""
        self.disagreement = None

    def add(self, t_s, vx_mps, vy_mps, yaw_rad, omega_radps, bias_rad=0.0):
        """A GPS velocity (m/s east, north) at ``t_s``.

        With the raw IMU yaw and turn rate (rad, rad/s) of that cycle and the bias
        estimate (rad)."""
        values = (t_s, vx_mps, vy_mps, yaw_rad, omega_radps, bias_rad)
        if not all(math.isfinite(v) for v in values):
            return
        if (math.hypot(vx_mps, vy_mps) < self.min_speed_mps
                or abs(omega_radps) > self.max_turn_rate_radps):
            return
        measured = wrap_angle(yaw_rad - math.atan2(vy_mps, vx_mps))
        if abs(wrap_angle(measured - bias_rad)) > self.limit_rad:
            self.disagreement = extend_run(self.disagreement, t_s, measured)
        else:
            self.disagreement = None


class HeadingBiasEstimator:
    """IMU yaw minus GPS course, averaged over the chords of the fixes (module doc).

    ``time_constant_s`` (s, > 0), ``min_baseline_m`` (m), ``max_chord_s`` (s),
    ``min_speed_mps`` (m/s), ``max_turn_rate_radps`` (rad/s), ``gate_rad`` (rad),
    ``max_bias_rad`` (rad): see the module doc. Feed :meth:`add_heading` with the raw IMU
    heading (before any correction) and :meth:`add_fix` with each new fix; :attr:`bias_rad`
    is the estimate, :meth:`corrected` applies it.
    """

    def __init__(self, time_constant_s=DEFAULT_TIME_CONSTANT_S,
                 min_baseline_m=DEFAULT_MIN_BASELINE_M, max_chord_s=DEFAULT_MAX_CHORD_S,
                 min_speed_mps=DEFAULT_MIN_SPEED_MPS,
                 max_turn_rate_radps=DEFAULT_MAX_TURN_RATE_RADPS, gate_rad=DEFAULT_GATE_RAD,
                 max_bias_rad=DEFAULT_MAX_BIAS_RAD):
        for name, v in (('time_constant_s', time_constant_s),
                        ('min_baseline_m', min_baseline_m), ('max_chord_s', max_chord_s),
                        ('min_speed_mps', min_speed_mps),
                        ('max_turn_rate_radps', max_turn_rate_radps), ('gate_rad', gate_rad),
                        ('max_bias_rad', max_bias_rad)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0.0):
                raise ValueError(f'{name} must be a finite number > 0, got {v!r}')
        self.time_constant_s = float(time_constant_s)
        self.min_baseline_m = float(min_baseline_m)
        self.max_chord_s = float(max_chord_s)
        self.min_speed_mps = float(min_speed_mps)
        self.max_turn_rate_radps = float(max_turn_rate_radps)
        self.gate_rad = float(gate_rad)
        self.max_bias_rad = float(max_bias_rad)
        self.bias_rad = 0.0
        self.updates = 0            # chords taken
        self.rejected = 0           # chords outside the gate
        # the current run of chords beyond max_bias_rad + gate_rad of the estimate, or None
        # (a Disagreement): an IMU a quarter turn off (a compass yaw taken for ENU), mounted
        # backwards, or a robot driven in reverse; kept over reset_history (it is about the
        # IMU, like the estimate), ended by a chord within that bound or clear_disagreement
        self.disagreement = None
        # (t, x, y, (epoch, _heading_at(t)) when the history covered t at the fix, else None)
        self._fixes = deque()
        # (t, unwrapped yaw, integral of the yaw from the first kept sample to t): a chord's
        # mean heading is a difference of two integrals, not a sum over the history
        self._headings = deque()
        # the history's epoch: a new one each time it starts again, whose integrals do not
        # continue the old ones (a fix keeps the integral at its time with its epoch, so
        # that a chord looks up each fix once, not at every later fix)
        self._epoch = 0

    def reset_history(self):
        """Forget the fixes and headings (a new map frame, a filter reset).

        The estimate, the IMU's, stays."""
        self._fixes.clear()
        self._headings.clear()
        self._epoch += 1

    def clear_disagreement(self):
        """Forget the run of disagreeing chords (the operator took over: teleop)."""
        self.disagreement = None

    def corrected(self, yaw_rad):
        """The heading with the estimated bias removed, wrapped to (-pi, pi]."""
        return wrap_angle(yaw_rad - self.bias_rad)

    def add_heading(self, t_s, yaw_rad):
        """A raw IMU heading (rad, ENU) at ROS time ``t_s``."""
        if not (math.isfinite(t_s) and math.isfinite(yaw_rad)):
            return
        h = self._headings
        if h and t_s <= h[-1][0]:
            if t_s < h[-1][0]:          # time went back: start again
                h.clear()
                self._epoch += 1
            else:
                return
        integral = 0.0
        if h:
            t_prev, y_prev, i_prev = h[-1]
            yaw_rad = y_prev + wrap_angle(yaw_rad - y_prev)         # unwrapped
            integral = i_prev + 0.5 * (y_prev + yaw_rad) * (t_s - t_prev)
        h.append((t_s, yaw_rad, integral))
        while h and h[0][0] < t_s - 2.0 * self.max_chord_s:
            h.popleft()

    def _heading_at(self, t_s):
        """The unwrapped yaw interpolated at ``t_s`` and its integral up to ``t_s``, None
        outside the history."""
        h = self._headings
        if not h or t_s < h[0][0] or t_s > h[-1][0]:
            return None
        lo, hi = 0, len(h) - 1
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if h[mid][0] <= t_s:
                lo = mid
            else:
                hi = mid
        (t0, y0, i0), (t1, y1, _) = h[lo], h[hi]
        yaw = y0 if t1 == t0 else y0 + (y1 - y0) * (t_s - t0) / (t1 - t0)
        return yaw, i0 + 0.5 * (y0 + yaw) * (t_s - t0)

    def _at_fix(self, fix):
        """:meth:`_heading_at` the fix's time, kept from when the fix came.

        Kept while the history is the same one: a later heading does not move an
        interpolation between two earlier ones, so the value is the same."""
        kept = fix[3]
        if kept is not None and kept[0] == self._epoch:
            return kept[1]
        return self._heading_at(fix[0])

    def _chord_heading(self, fixes):
        """The distance-weighted mean unwrapped yaw over a chord's fixes, or None.

        Between two fixes the yaw averaged over [ta, tb] of the piecewise-linear history:
        the difference of its integrals over the time."""
        total, weight = 0.0, 0.0
        at = [self._at_fix(f) for f in fixes]
        for k in range(len(fixes) - 1):
            a, b = at[k], at[k + 1]
            if a is None or b is None:
                return None
            (ta, xa, ya, _), (tb, xb, yb, _) = fixes[k], fixes[k + 1]
            yaw = (b[1] - a[1]) / (tb - ta)
            step = math.hypot(xb - xa, yb - ya)
            total += yaw * step
            weight += step
        return total / weight if weight > 0.0 else None

    def add_fix(self, t_s, x_m, y_m, sigma_m=0.0):
        """A new fix: its stamp, map-frame position (m) and standard deviation (m).

        Returns the bias measurement (rad) it gave, or None when it closed no chord that
        counts. A fix with ``sigma_m`` above :data:`MAX_FIX_SIGMA_M` (not RTK fixed) also drops
        the fixes before it: no chord spans it."""
        if not (math.isfinite(t_s) and math.isfinite(x_m) and math.isfinite(y_m)):
            return None
        f = self._fixes
        if not sigma_m <= MAX_FIX_SIGMA_M:
            f.clear()
            return None
        if f and t_s <= f[-1][0]:
            if t_s < f[-1][0]:
                f.clear()
            else:
                return None
        now = self._heading_at(t_s)
        f.append((t_s, x_m, y_m, None if now is None else (self._epoch, now)))
        while f and f[0][0] < t_s - self.max_chord_s:
            f.popleft()
        fixes = list(f)
        start = None
        for k in range(len(fixes) - 2, -1, -1):
            if math.hypot(x_m - fixes[k][1], y_m - fixes[k][2]) >= self.min_baseline_m:
                start = k
                break
        if start is None:
            return None
        chord = fixes[start:]
        t0, x0, y0, _ = chord[0]
        dist, dt = math.hypot(x_m - x0, y_m - y0), t_s - t0
        if dist / dt < self.min_speed_mps:
            return None
        a, b = self._at_fix(chord[0]), now
        if a is None or b is None:
            return None
        rate = abs(b[0] - a[0]) / dt
        if rate > max(self.max_turn_rate_radps, DISAGREEMENT_MAX_TURN_RATE_RADPS):
            return None
        yaw = self._chord_heading(chord)
        if yaw is None:
            return None
        measured = wrap_angle(yaw - math.atan2(y_m - y0, x_m - x0))
        innovation = wrap_angle(measured - self.bias_rad)
        if abs(innovation) > self.max_bias_rad + self.gate_rad:
            self.disagreement = extend_run(self.disagreement, t_s, measured)
        else:
            self.disagreement = None
        if rate > self.max_turn_rate_radps:     # too curved for the estimate (latency)
            return None
        # the gate around the estimate once it has GATE_AFTER chords; before, around 0 with
        # the cap's margin (a large bias must be learnable from an estimate of 0)
        if (abs(innovation) > self.gate_rad if self.updates >= GATE_AFTER else
                abs(measured) > self.max_bias_rad + self.gate_rad):
            self.rejected += 1
            return None
        period = t_s - chord[-2][0]                 # this fix's period
        gain = max(1.0 / (self.updates + 1), min(1.0, period / self.time_constant_s))
        bias = wrap_angle(self.bias_rad + gain * innovation)
        self.bias_rad = max(-self.max_bias_rad, min(self.max_bias_rad, bias))
        self.updates += 1
        return measured
