"""The calibrated twin's arithmetic: start poses from logs, error shape, design and loss.

ROS-free and small, so that ``scripts/calibrate_twin`` and ``scripts/twin_predict`` (which
run the closed loop of :mod:`p2p_nav_core.sim.closed_loop` through p2p_nav's
``loop_setup``) and the unit tests share one definition of each step:

* :func:`start_from_fixes`: the only per-run input a prediction may take from a field log,
  the start pose, from its first fixes;
* :func:`error_wavelength_m`: the dominant wavelength of the cross-track error along the
  track (the FFT peak), the "shape" the twin must reproduce besides max and RMS;
* :func:`band`: median and 5-95 % band over seeds;
* :func:`latin_hypercube` and :class:`TwinParameter`: the bounded, space-filling design
  the calibration evaluates once; a fit is the design point of least :func:`run_loss`, so
  a leave-one-out fit is the same search with one run left out of the sum.
"""
from dataclasses import dataclass
import math
import numbers

import numpy as np

from p2p_nav_core.geo.geodesy import haversine_m


class TwinError(ValueError):
    """A log, track or parameter the twin cannot use (the message names it)."""


@dataclass(frozen=True)
class TwinParameter:
    """One fitted physical parameter: fake_robot's name, bounds, unit and why the bounds."""

    name: str           # the fake_robot parameter (config/sim.yaml)
    lo: float
    hi: float
    unit: str
    bound: str          # why the bound is physically plausible
    periodic: bool = False      # an angle over its whole circle: no bound to sit at

    def __post_init__(self):
        if not (math.isfinite(self.lo) and math.isfinite(self.hi) and self.lo < self.hi):
            raise TwinError(f'{self.name}: bounds [{self.lo}, {self.hi}] are not lo < hi')

    def value(self, u):
        """The value at ``u`` in [0, 1] of the range."""
        return self.lo + (self.hi - self.lo) * float(u)

    def at_bound(self, value, frac=0.02):
        """Whether ``value`` lies within ``frac`` of the range from either bound.

        Never for a periodic parameter, whose bounds are the same point."""
        if self.periodic:
            return False
        span = self.hi - self.lo
        return value <= self.lo + frac * span or value >= self.hi - frac * span


def latin_hypercube(n, dim, seed):
    """``n`` points in [0, 1]^``dim``, one per row and stratum of each axis (reproducible).

    A Latin hypercube: each axis is cut into ``n`` equal strata and every stratum holds
    exactly one point, so even a small design covers each parameter's whole range."""
    if n < 1 or dim < 1:
        raise TwinError(f'a design needs n >= 1 and dim >= 1, got n={n}, dim={dim}')
    rng = np.random.default_rng(seed)
    u = (rng.random((n, dim)) + np.arange(n)[:, None]) / n
    for j in range(dim):
        u[:, j] = u[rng.permutation(n), j]
    return u


def start_from_fixes(xy, still_m=0.05, heading_chord_m=1.0):
    """(x m, y m, theta rad) of a run's start from its first fix positions (map frame).

    The position is the mean of the leading fixes within ``still_m`` of the first one
    (the robot standing at the start, its RTK noise averaged; a log that begins already
    moving gives the first fix or two). The heading is the direction from there to the
    first fix ``heading_chord_m`` away (the first metre driven, which the start heading
    and the first steering both shape; a log of positions holds nothing better). Raises
    :class:`TwinError` when the run never gets that far.
    """
    p = np.asarray(xy, dtype=float).reshape(-1, 2)
    if len(p) < 2:
        raise TwinError(f'{len(p)} fix(es): a start pose needs a run that moves')
    d0 = np.hypot(*(p - p[0]).T)
    moved = np.nonzero(d0 > still_m)[0]
    if len(moved) == 0:
        raise TwinError(f'the fixes never move {still_m} m from the first: no start pose')
    x, y = p[:int(moved[0])].mean(axis=0)
    d = np.hypot(p[:, 0] - x, p[:, 1] - y)
    far = np.nonzero(d >= heading_chord_m)[0]
    if len(far) == 0:
        raise TwinError(f'the fixes never get {heading_chord_m} m from the start: '
                        f'no start heading')
    fx, fy = p[far[0]]
    return float(x), float(y), math.atan2(fy - y, fx - x)


def error_wavelength_m(errors_m, along_m, grid_m=0.05):
    """The wavelength (m) of the largest FFT peak of the error against the station.

    The error is averaged per ``grid_m`` cell of station and interpolated over the cells
    without a sample, its mean removed, and the power spectrum's largest non-zero bin k
    gives the wavelength span / k. A trend over the whole run is k = 1: the span itself.
    NaN with fewer than 8 cells.
    """
    e = np.asarray(errors_m, dtype=float)
    s = np.asarray(along_m, dtype=float)
    if e.size == 0:
        return float('nan')
    lo, hi = float(s.min()), float(s.max())
    n = int((hi - lo) / grid_m) + 1
    if n < 8:
        return float('nan')
    cell = np.minimum(((s - lo) / grid_m).astype(int), n - 1)
    total = np.bincount(cell, weights=e, minlength=n)
    count = np.bincount(cell, minlength=n)
    have = count > 0
    grid = np.arange(n)
    y = np.interp(grid, grid[have], total[have] / count[have])
    power = np.abs(np.fft.rfft(y - y.mean())) ** 2
    k = int(np.argmax(power[1:])) + 1
    return n * grid_m / k


#: fix_step_m's baseline: the displacement over this many fixes (1 s at 10 Hz), so that
#: the fixes' own noise (up to 4 cm per axis in the twin's bounds) hardly enters it
PACE_BASELINE_FIXES = 10
#: ... and a mean step shorter than this is standing still (m per fix; 0.1 m/s at 10 Hz)
STANDSTILL_STEP_M = 0.01


def fix_step_m(latlon, baseline=PACE_BASELINE_FIXES):
    """The median distance (m) the robot moves per fix while it drives: its pace.

    ``latlon``: (N, 2) degrees, one row per fix. At the GPS's fixed rate this is the
    robot's speed, which a log without stamps still holds: the authors' logs are at 10
    Hz (data/field-data/README.upstream.md), as is the twin's GPS. Each fix's
    displacement to the fix ``baseline`` later, divided by ``baseline``; those below
    :data:`STANDSTILL_STEP_M` (standing) are left out; NaN when none is longer or the run
    has no more than ``baseline`` fixes. The distance is geodesy's great-circle one."""
    ll = np.asarray(latlon, dtype=float).reshape(-1, 2).tolist()
    if len(ll) <= baseline:
        return float('nan')
    step = np.array([haversine_m(a[0], a[1], b[0], b[1]) for a, b in zip(ll, ll[baseline:])])
    step /= baseline
    moving = step[step > STANDSTILL_STEP_M]
    return float(np.median(moving)) if moving.size else float('nan')


def speed_offset_fit(errors_m, along_m, rate_hz=10.0, half_window=5, min_speed_mps=0.15,
                     margin_m=1.0):
    """The straight line v = a + b e through a run's speed against its left offset.

    ``errors_m``: the signed cross-track error of each fix (left positive), ``along_m``:
    its station, both in fix order (evaluate_run's); ``rate_hz``: the fix rate. The speed
    at a fix is the station's centred difference over ``half_window`` fixes either side;
    fixes slower than ``min_speed_mps`` or within ``margin_m`` of either end are left out.
    Returns (a m/s, b 1/s, the correlation of v and e), NaN each with fewer than 20 fixes.

    The fingerprint of the authors' eq. 1 axes: their SMC's k1 sat(x_e) had the robot's
    left offset for x_e, so v = v_r + k1 e, a slope b near k1; with the paper's axes x_e
    is the distance to the target ahead, and the speed does not follow the offset."""
    e = np.asarray(errors_m, dtype=float)
    s = np.asarray(along_m, dtype=float)
    k = int(half_window)
    nan = (float('nan'),) * 3
    if e.size <= 2 * k:
        return nan
    v = (s[2 * k:] - s[:-2 * k]) * rate_hz / (2 * k)
    em, sm = e[k:-k], s[k:-k]
    keep = (v > min_speed_mps) & (sm > s.min() + margin_m) & (sm < s.max() - margin_m)
    if keep.sum() < 20 or np.ptp(em[keep]) == 0.0:
        return nan
    b, a = np.polyfit(em[keep], v[keep], 1)
    r = 0.0 if np.std(v[keep]) < 1e-9 else float(np.corrcoef(em[keep], v[keep])[0, 1])
    return float(a), float(b), r


def authors_axes_offset_m(k2, k3, vr, ahead_m, lookahead_m, curvature_1pm=0.0):
    """The left offset at which eq. 5 in the authors' axes holds an ideal robot on a path.

    ``k2`` (rad/s) and ``k3`` (1/s): the SMC's gains, ``vr`` its reference speed (m/s);
    ``ahead_m``: the target's distance ahead; ``lookahead_m``: the look-ahead point's
    (the target plus arrlength - 1 spacings); ``curvature_1pm``: the path's (1/m, left
    positive; 0 for a line).

    Their point_creator handed eq. 5 the target's distance ahead as y_e, so its turn rate
    k3 theta_e + v_r^2 sin(theta_e) / (1 + (v_r y_e)^2) + k2 sat(theta_e + atan(v_r y_e))
    has a standing term k2 atan(v_r d) and no lateral one. A robot that drives true, at
    v_r, settles where that rate is the path's, v_r kappa: at a heading error theta to the
    look-ahead point, whose chord lies kappa L / 2 off the tangent, so e = L tan(kappa L / 2
    - theta) left of the path (to first order in kappa). The path's turn rate is taken at
    v_r: eq. 5's own speed, v_r cos(theta) + k1 e, is up to a fifth more on the authors'
    runs, which moves e by under 2 mm. It depends on the gains, the speed and the path, not
    on the robot: the part of a field run's mean offset that the authors' software puts
    there (docs/twin.md)."""
    values = (k2, k3, vr, ahead_m, lookahead_m, curvature_1pm)
    if not all(isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)
               for v in values):
        raise TwinError(f'authors_axes_offset_m: every argument must be a finite number, '
                        f'got {values}')
    if k2 < 0.0 or k3 < 0.0 or vr <= 0.0 or ahead_m < 0.0 or lookahead_m <= 0.0:
        raise TwinError(f'authors_axes_offset_m: need k2, k3 >= 0, vr > 0, ahead_m >= 0 '
                        f'and lookahead_m > 0, got {values}')
    bias = math.atan(vr * ahead_m)
    den = 1.0 + (vr * ahead_m) ** 2
    target = vr * curvature_1pm

    def rate(theta):
        return (k3 * theta + vr * vr * math.sin(theta) / den
                + k2 * min(1.0, max(-1.0, theta + bias)))

    # rate() rises strictly with theta over [-pi/2, pi/2] (vr > 0): one root, if the
    # path's turn rate lies within its range, found by bisection
    lo, hi = -math.pi / 2, math.pi / 2
    if not rate(lo) < target < rate(hi):
        raise TwinError(f'authors_axes_offset_m: the path\'s turn rate {target:g} rad/s is '
                        f'beyond what eq. 5 commands for a heading error within 90 deg '
                        f'({rate(lo):g} to {rate(hi):g})')
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if rate(mid) > target:
            hi = mid
        else:
            lo = mid
    return lookahead_m * math.tan(0.5 * curvature_1pm * lookahead_m - 0.5 * (lo + hi))


BAND_KEYS = ('median', 'p05', 'p95', 'min', 'max')


def band(values):
    """{median, p05, p95, min, max} of the finite values (NaN each when there are none)."""
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return {k: float('nan') for k in BAND_KEYS}
    return {'median': float(np.median(v)), 'p05': float(np.percentile(v, 5)),
            'p95': float(np.percentile(v, 95)), 'min': float(v.min()), 'max': float(v.max())}


# the weights of the terms of run_loss: RMS, max, wavelength and the robot's pace
LOSS_WEIGHTS = {'rms_error_m': 1.0, 'max_abs_error_m': 0.5, 'wavelength_m': 0.25,
                'fix_step_m': 0.25}
# the spread over seeds that run_loss adds in quadrature to each error statistic (log
# units: 0.15 = 15 %)
LOSS_SPREAD_FLOOR = 0.15
# ... and to the pace: the twin's own spread of it over seeds is 2-3 %, the field's v_r 0.4
# lines' pace 0.0408-0.0430 m per fix (sd 2 %), so a 15 % floor let the twin drive 10 %
# too fast for 0.05 a run
PACE_SPREAD_FLOOR = 0.03
LOSS_SPREAD_FLOORS = dict({k: LOSS_SPREAD_FLOOR for k in LOSS_WEIGHTS},
                          fix_step_m=PACE_SPREAD_FLOOR)
# an unfinished seed: more than a finished run off by a factor of 100 on every statistic
UNFINISHED_LOSS = sum(w * math.log(100.0) ** 2 / (2.0 * LOSS_SPREAD_FLOORS[k] ** 2)
                      for k, w in LOSS_WEIGHTS.items())


def run_loss(twin_runs, field):
    """How unlikely a field run is under a twin: a weighted negative log-likelihood.

    ``twin_runs``: the twin's scores of the run, one dict per seed (max_abs_error_m,
    rms_error_m, wavelength_m, finished); ``field``: the field run's. For each statistic,
    the log of the twin's values over seeds is taken as normal, mean m and standard
    deviation s (:data:`LOSS_SPREAD_FLOORS` added in quadrature, so that a few seeds that
    agree by chance do not make a tiny band), and the field's log value x costs
    (x - m)^2 / (2 s^2) + log s. So the fit wants the field inside the twin's band and the
    band no wider than the runs need: a twin that is right on average but never varies,
    or varies wildly, loses. Logs make a factor 2 too much as bad as a factor 2 too
    little. An unfinished seed costs :data:`UNFINISHED_LOSS`, more than any finished run
    within a factor of 100 (the fit must never prefer a twin that fails a run). A statistic
    the field run does not have (NaN: a log too short or too slow for its pace) is left
    out of the sum.
    """
    if not twin_runs or not all(r.get('finished', False) for r in twin_runs):
        return UNFINISHED_LOSS
    loss = 0.0
    for key, w in LOSS_WEIGHTS.items():
        x = field.get(key)
        if x is None or not (x > 0 and math.isfinite(x)):
            continue                    # the field run does not tell this statistic
        vals = [r.get(key) for r in twin_runs]
        if not all(v is not None and v > 0 for v in vals):
            return UNFINISHED_LOSS
        logs = np.log(np.asarray(vals, dtype=float))
        m = float(logs.mean())
        s2 = ((float(logs.var(ddof=1)) if len(logs) > 1 else 0.0)
              + LOSS_SPREAD_FLOORS[key] ** 2)
        loss += w * ((math.log(x) - m) ** 2 / (2.0 * s2) + 0.5 * math.log(s2))
    return loss
