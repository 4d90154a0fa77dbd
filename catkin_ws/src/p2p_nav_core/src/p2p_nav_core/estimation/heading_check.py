"""Heading check: the IMU yaw against the GPS course over ground, on straight driving.

A robot that drives straight ahead moves where it points: its course over ground (GPS) is
its heading, so on straight driving ``IMU yaw - GPS course`` is the IMU's heading error
(magnetic declination, a mounting angle, a disturbed magnetometer), which imu_driver's
``yaw_offset_rad`` is there to cancel. imu_driver's convention
(:func:`p2p_nav_core.estimation.imu.yaw_from_quaternion`): ENU heading = wrap(IMU yaw +
``yaw_offset_rad``). So with ``bias`` = wrap(ENU heading the run used - GPS course), the
offset that cancels it is ``yaw_offset_rad`` = wrap(the run's offset - ``bias``).

Which samples count (:func:`check_heading`):

* the GPS course: from the Doppler velocity (``vel``, :func:`course_from_velocity`), or
  from two fixes at least ``min_baseline_m`` apart in the local ENU frame
  (:func:`course_from_positions`); its IMU counterpart is the IMU yaw at the same time, or
  its mean over the two fixes' interval;
* speed at least ``min_speed_mps`` (a course at walking pace is noise: the Doppler error
  of a few cm/s over 0.15 m/s is already ~10 degrees per sample);
* not in the first ``settle_s`` of each stretch of motion (the robot is still turning onto
  its line), and the turn rate (from the IMU yaw over ``turn_window_s``) at most
  ``max_turn_rate_radps``: while turning the course lags the heading by the GPS latency;
* runs of such samples without a gap over ``max_gap_s`` are the straight segments; one
  shorter than ``min_segment_s`` is dropped;
* a difference more than :data:`OUTLIER_MADS` scaled MADs from the median (at least
  :data:`MIN_OUTLIER_RAD`) is an outlier and left out (a GPS glitch, a reversing robot).

The estimate is the mean of the kept differences (about their circular mean, so it holds
across +-pi). The samples are correlated (the GPS noise wanders over seconds, the IMU
drifts), so their count says nothing about the uncertainty: it comes from block means.
Each segment is cut into blocks of ``block_s``; the blocks are taken as independent and
the standard error is the cluster (block) standard error, sqrt(B/(B-1) sum_b (n_b/N)^2
(m_b - mean)^2) for B blocks of n_b samples with means m_b. ``n_eff`` = sample variance /
standard error^2 is the effective number of independent samples it amounts to. With less
than ``min_straight_s`` of straight driving, or fewer than :data:`MIN_BLOCKS` blocks, it
refuses (:class:`HeadingCheckError`, naming what it found and what it needs).
"""
from dataclasses import dataclass
import math

import numpy as np

from p2p_nav_core.geo.angles import wrap_angle

DEFAULT_MIN_SPEED_MPS = 0.15
DEFAULT_MAX_TURN_RATE_RADPS = 0.05      # 2.9 deg/s; x 0.1 s GPS latency = 0.3 deg of lag
DEFAULT_TURN_WINDOW_S = 1.0
DEFAULT_SETTLE_S = 2.0
DEFAULT_MIN_SEGMENT_S = 2.0
DEFAULT_MAX_GAP_S = 1.0
DEFAULT_MIN_STRAIGHT_S = 20.0
DEFAULT_BLOCK_S = 5.0
DEFAULT_MIN_BASELINE_M = 1.0
DEFAULT_MAX_BASELINE_S = 20.0
MIN_BLOCKS = 3
OUTLIER_MADS = 5.0
MIN_OUTLIER_RAD = 0.02                  # ~1 deg: noise-free data has a MAD of 0
_MAD_SCALE = 1.4826                     # MAD -> standard deviation for normal noise


class HeadingCheckError(ValueError):
    """The heading cannot be checked from these data; ``str()`` says why."""


def wrap_angles(a):
    """Wrap an array of angles (rad) to (-pi, pi], as :func:`wrap_angle` does a number."""
    w = np.mod(np.asarray(a, dtype=float) + math.pi, 2.0 * math.pi) - math.pi
    return np.where(w <= -math.pi, w + 2.0 * math.pi, w)


@dataclass(frozen=True)
class CourseSamples:
    """GPS course samples: each holds over [t0_s, t1_s] (t0 == t1 for a Doppler velocity).

    Arrays of equal length, in time order: ``t0_s``, ``t1_s`` (s), ``course_rad`` (ENU:
    counter-clockwise from east), ``speed_mps``.
    """

    t0_s: np.ndarray
    t1_s: np.ndarray
    course_rad: np.ndarray
    speed_mps: np.ndarray
    source: str = 'vel'


def _sorted_finite(t_s, *columns):
    arrays = [np.asarray(c, dtype=float).ravel() for c in (t_s,) + columns]
    n = len(arrays[0])
    if any(len(a) != n for a in arrays):
        raise HeadingCheckError('time and value arrays differ in length')
    ok = np.all([np.isfinite(a) for a in arrays], axis=0) if n else np.zeros(0, bool)
    arrays = [a[ok] for a in arrays]
    order = np.argsort(arrays[0], kind='stable')
    return [a[order] for a in arrays]


def course_from_velocity(t_s, vx_east_mps, vy_north_mps):
    """Course samples from a velocity over ground (east, north; the ``vel`` topic)."""
    t, vx, vy = _sorted_finite(t_s, vx_east_mps, vy_north_mps)
    return CourseSamples(t, t.copy(), np.arctan2(vy, vx), np.hypot(vx, vy), 'vel')


def course_from_positions(t_s, x_east_m, y_north_m, min_baseline_m=DEFAULT_MIN_BASELINE_M,
                          max_baseline_s=DEFAULT_MAX_BASELINE_S):
    """Course samples from positions in a local ENU frame: each fix to the first later one.

    For each fix i the first later fix j at least ``min_baseline_m`` away (straight-line
    distance) gives the course atan2(dy, dx) over [t_i, t_j] and the speed distance /
    (t_j - t_i); none when that takes longer than ``max_baseline_s`` (standing, or a gap).
    The samples overlap (consecutive ones share most of their baseline): the block
    standard error of :func:`check_heading` accounts for that.
    """
    if not (math.isfinite(min_baseline_m) and min_baseline_m > 0.0):
        raise HeadingCheckError(f'min_baseline_m must be > 0, got {min_baseline_m}')
    t, x, y = _sorted_finite(t_s, x_east_m, y_north_m)
    path = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    t0, t1, course, speed = [], [], [], []
    n = len(t)
    for i in range(n):
        # the path is at least as long as the chord: start the search where it reaches
        j = int(np.searchsorted(path, path[i] + min_baseline_m))
        while j < n and t[j] - t[i] <= max_baseline_s:
            dx, dy = x[j] - x[i], y[j] - y[i]
            if math.hypot(dx, dy) >= min_baseline_m:
                break
            j += 1
        if j >= n or not t[j] - t[i] <= max_baseline_s or t[j] <= t[i]:
            continue
        dx, dy = x[j] - x[i], y[j] - y[i]
        t0.append(t[i])
        t1.append(t[j])
        course.append(math.atan2(dy, dx))
        speed.append(math.hypot(dx, dy) / (t[j] - t[i]))
    return CourseSamples(*(np.array(a, dtype=float) for a in (t0, t1, course, speed)),
                         source='fix')


class _ImuYaw:
    """The IMU yaw as a continuous function of time: unwrapped, interpolated, integrated."""

    def __init__(self, t_s, yaw_rad, max_gap_s):
        t, yaw = _sorted_finite(t_s, yaw_rad)
        keep = np.concatenate([[True], np.diff(t) > 0.0]) if len(t) else np.zeros(0, bool)
        self.t, self.u = t[keep], np.unwrap(yaw[keep]) if keep.any() else yaw[keep]
        if len(self.t) < 2:
            raise HeadingCheckError(f'{len(self.t)} IMU yaw samples: need at least 2')
        self.max_gap_s = max_gap_s
        # integral of the unwrapped yaw, for its mean over an interval
        self.cum = np.concatenate([[0.0], np.cumsum(0.5 * (self.u[1:] + self.u[:-1])
                                                    * np.diff(self.t))])

    def covered(self, t0, t1):
        """Whether the IMU has data around every time of [t0, t1] (no gap > max_gap_s)."""
        inside = (t0 >= self.t[0]) & (t1 <= self.t[-1])
        i0 = np.clip(np.searchsorted(self.t, t0, side='right'), 1, len(self.t) - 1)
        i1 = np.clip(np.searchsorted(self.t, t1, side='left'), 1, len(self.t) - 1)
        gaps = np.diff(self.t)
        worst = np.array([gaps[a - 1:max(b, a)].max() for a, b in zip(i0, i1)])
        return inside & (worst <= self.max_gap_s)

    def at(self, t):
        """The unwrapped yaw at the times ``t`` (linear interpolation)."""
        return np.interp(t, self.t, self.u)

    def mean_over(self, t0, t1):
        """The mean unwrapped yaw over each [t0, t1] (the yaw at t0 where t1 == t0)."""
        t0, t1 = np.asarray(t0, float), np.asarray(t1, float)
        span = t1 - t0
        integral = self._integral(t1) - self._integral(t0)
        out = self.at(t0)
        long = span > 1e-9
        out[long] = integral[long] / span[long]
        return out

    def _integral(self, t):
        """The integral of the unwrapped yaw from the first sample to ``t``."""
        t = np.clip(np.asarray(t, float), self.t[0], self.t[-1])
        i = np.clip(np.searchsorted(self.t, t, side='right') - 1, 0, len(self.t) - 2)
        dt = t - self.t[i]
        return self.cum[i] + 0.5 * (self.u[i] + self.at(t)) * dt

    def rate(self, t, window_s):
        """The turn rate (rad/s): the yaw change over ``window_s`` centred on ``t``."""
        h = 0.5 * window_s
        return (self.at(t + h) - self.at(t - h)) / window_s


@dataclass(frozen=True)
class HeadingCheck:
    """The result of :func:`check_heading` (angles in rad, ENU, counter-clockwise positive).

    ``bias_rad``: wrap(IMU heading as the run computed it - GPS course);
    ``std_error_rad``: its 1-sigma standard error from ``n_blocks`` block means;
    ``yaw_offset_rad``: the offset to set (cancels the bias); ``yaw_offset_used_rad``: the
    run's; ``straight_s``: the duration of the straight segments used.
    """

    bias_rad: float
    std_error_rad: float
    yaw_offset_used_rad: float
    yaw_offset_rad: float
    n_samples: int
    n_outliers: int
    n_segments: int
    n_blocks: int
    n_eff: float
    straight_s: float
    block_s: float
    source: str
    sample_std_rad: float

    def as_json_dict(self):
        """The result as a JSON-ready dict, angles also in degrees."""
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        d['bias_deg'] = math.degrees(self.bias_rad)
        d['std_error_deg'] = math.degrees(self.std_error_rad)
        return d


def straight_segments(course, imu, min_speed_mps=DEFAULT_MIN_SPEED_MPS,
                      max_turn_rate_radps=DEFAULT_MAX_TURN_RATE_RADPS,
                      turn_window_s=DEFAULT_TURN_WINDOW_S, settle_s=DEFAULT_SETTLE_S,
                      min_segment_s=DEFAULT_MIN_SEGMENT_S, max_gap_s=DEFAULT_MAX_GAP_S):
    """The straight segments: a list of index arrays into ``course`` (see the module doc).

    ``imu`` is the IMU yaw of :func:`check_heading`, as ``(t_s, yaw_rad)``.
    """
    yaw = imu if isinstance(imu, _ImuYaw) else _ImuYaw(*imu, max_gap_s=max_gap_s)
    t0, t1, t = course.t0_s, course.t1_s, 0.5 * (course.t0_s + course.t1_s)
    n = len(t)
    if n == 0:
        return []
    h = 0.5 * turn_window_s
    covered = yaw.covered(t0 - h, t1 + h)
    rate = np.max(np.abs([yaw.rate(x, turn_window_s) for x in (t0, t, t1)]), axis=0)
    moving = course.speed_mps >= min_speed_mps
    # stretches of motion: consecutive moving samples, no gap over max_gap_s
    motion_start = np.full(n, np.nan)
    start = None
    for i in range(n):
        if not moving[i]:
            start = None
            continue
        if start is None or t[i] - t[i - 1] > max_gap_s:
            start = t0[i]
        motion_start[i] = start
    keep = moving & covered & (t0 >= motion_start + settle_s) & (rate <= max_turn_rate_radps)
    segments, current = [], []
    for i in np.flatnonzero(keep):
        if current and (i != current[-1] + 1 or t[i] - t[current[-1]] > max_gap_s):
            segments.append(current)
            current = []
        current.append(i)
    if current:
        segments.append(current)
    return [np.array(s) for s in segments if t1[s[-1]] - t0[s[0]] >= min_segment_s]


def _segment_duration(course, seg):
    return float(course.t1_s[seg[-1]] - course.t0_s[seg[0]])


def check_heading(course, imu_t_s, imu_yaw_rad, yaw_offset_used_rad,
                  min_speed_mps=DEFAULT_MIN_SPEED_MPS,
                  max_turn_rate_radps=DEFAULT_MAX_TURN_RATE_RADPS,
                  turn_window_s=DEFAULT_TURN_WINDOW_S, settle_s=DEFAULT_SETTLE_S,
                  min_segment_s=DEFAULT_MIN_SEGMENT_S, max_gap_s=DEFAULT_MAX_GAP_S,
                  min_straight_s=DEFAULT_MIN_STRAIGHT_S, block_s=DEFAULT_BLOCK_S):
    """The IMU heading bias and the ``yaw_offset_rad`` that cancels it (a :class:`HeadingCheck`).

    ``course``: :class:`CourseSamples`; ``imu_t_s``, ``imu_yaw_rad``: the IMU's ENU heading
    as the run computed it (imu_driver: the IMU yaw + ``yaw_offset_used_rad``), s and rad.
    Raises :class:`HeadingCheckError` when there is not enough straight driving.
    """
    for name, v in (('min_speed_mps', min_speed_mps), ('turn_window_s', turn_window_s),
                    ('max_turn_rate_radps', max_turn_rate_radps), ('block_s', block_s),
                    ('max_gap_s', max_gap_s)):
        if not (math.isfinite(v) and v > 0.0):
            raise HeadingCheckError(f'{name} must be > 0, got {v}')
    if not math.isfinite(yaw_offset_used_rad):
        raise HeadingCheckError(f'yaw_offset_used_rad must be finite, got {yaw_offset_used_rad}')
    yaw = _ImuYaw(imu_t_s, imu_yaw_rad, max_gap_s)
    segments = straight_segments(course, yaw, min_speed_mps, max_turn_rate_radps,
                                 turn_window_s, settle_s, min_segment_s, max_gap_s)
    straight_s = sum(_segment_duration(course, s) for s in segments)
    what = (f'driving straight (speed >= {min_speed_mps:g} m/s, turn rate <= '
            f'{max_turn_rate_radps:g} rad/s, {settle_s:g} s after each start left out, '
            f'segments of >= {min_segment_s:g} s)')
    if straight_s < min_straight_s:
        raise HeadingCheckError(
            f'not enough straight driving: {straight_s:.1f} s in {len(segments)} segments '
            f'found, {min_straight_s:g} s needed, {what}: record a run with longer '
            'straight lines')
    idx = np.concatenate(segments)
    d = wrap_angles(yaw.mean_over(course.t0_s[idx], course.t1_s[idx]) - course.course_rad[idx])
    centre = math.atan2(float(np.mean(np.sin(d))), float(np.mean(np.cos(d))))
    r = wrap_angles(d - centre)
    med = float(np.median(r))
    mad = _MAD_SCALE * float(np.median(np.abs(r - med)))
    inlier = np.abs(r - med) <= max(OUTLIER_MADS * mad, MIN_OUTLIER_RAD)
    # blocks: block_s of each segment, by the sample's start time
    seg_of = np.concatenate([np.full(len(s), k) for k, s in enumerate(segments)])
    seg_start = np.concatenate([np.full(len(s), course.t0_s[s[0]]) for s in segments])
    block = np.floor((course.t0_s[idx] - seg_start) / block_s).astype(int)
    keys = seg_of * (1 + int(block.max())) + block
    r, keys = r[inlier], keys[inlier]
    n = len(r)
    blocks = np.unique(keys)
    if len(blocks) < MIN_BLOCKS:
        raise HeadingCheckError(
            f'not enough straight driving: {straight_s:.1f} s in {len(segments)} segments '
            f'make {len(blocks)} blocks of {block_s:g} s, {MIN_BLOCKS} needed for an '
            f'uncertainty, {what}')
    mean = float(np.mean(r))
    nb = len(blocks)
    var = 0.0
    for b in blocks:
        rb = r[keys == b]
        var += (len(rb) / n) ** 2 * (float(np.mean(rb)) - mean) ** 2
    se = math.sqrt(var * nb / (nb - 1))
    sample_std = float(np.std(r, ddof=1)) if n > 1 else 0.0
    n_eff = min(float(n), sample_std ** 2 / se ** 2) if se > 0.0 else float(n)
    bias = wrap_angle(centre + mean)
    return HeadingCheck(bias_rad=bias, std_error_rad=se,
                        yaw_offset_used_rad=float(yaw_offset_used_rad),
                        yaw_offset_rad=wrap_angle(yaw_offset_used_rad - bias),
                        n_samples=n, n_outliers=int(np.count_nonzero(~inlier)),
                        n_segments=len(segments), n_blocks=nb, n_eff=n_eff,
                        straight_s=straight_s, block_s=float(block_s), source=course.source,
                        sample_std_rad=sample_std)
