"""The calibrated twin: the authors' field runs, and the closed loop predicting them.

A twin is config/sim.yaml with fake_robot's physical parameters replaced by the fitted
ones of config/twin_field.yaml (``scripts/calibrate_twin`` writes it). A prediction runs
:mod:`p2p_nav.loop_setup`'s closed loop, the nodes' own code, on it:

* with the run's gains and point_creator settings (data/field-data/runs.yaml);
* from the run's start pose, the only thing taken from its log
  (:func:`p2p_nav_core.sim.twin.start_from_fixes` on its first fixes);
* with the software the authors drove (:data:`AUTHORS_SOFTWARE`);

and scores the twin's fixes exactly as ``evaluate_run`` scores a field log
(:func:`p2p_nav_core.runs.run.evaluate_run`, the ends trimmed where the positions do not
project onto the track), plus the dominant wavelength of that error.
"""
import dataclasses
from dataclasses import dataclass
import functools
import json
import math
import os

import numpy as np
import yaml

from p2p_nav import loop_setup
from p2p_nav_core.control.trajectory import DEFAULT_ARRLENGTH, DEFAULT_D_SWITCH_M
from p2p_nav_core.geo.geodesy import LocalFrame
from p2p_nav_core.geo.tracks import read_track
from p2p_nav_core.runs.run import RunError, evaluate_run, load_log, make_run
from p2p_nav_core.sim.closed_loop import run_loop
from p2p_nav_core.sim.twin import (TwinError, TwinParameter, authors_axes_offset_m, band,
                                   error_wavelength_m, fix_step_m, latin_hypercube,
                                   run_loss, start_from_fixes)

PACKAGE = loop_setup.PACKAGE
FIELD_DIR = os.path.join(PACKAGE, 'data', 'field-data')
RUNS_YAML = os.path.join(FIELD_DIR, 'runs.yaml')
TWIN_YAML = os.path.join(PACKAGE, 'config', 'twin_field.yaml')

# Where today's software differs from the authors' in a way that shows on their runs:
# * odometry_source's IMU heading-bias estimator (issue 17), which removes a slow IMU
#   heading error that the authors' robot drove with: off;
# * their point_creator.cpp computed eq. 1 with their IMU's north-based yaw, so its x_e
#   was the target's offset to the right and its y_e the distance ahead
#   (p2p_nav_core.control.trajectory.authors_axes): their logs show it, the speed
#   following the robot's left offset as v = v_r + k1 e in every run (docs/twin.md),
#   where today's tracker drives at v_r + k1 d_switch (the twin: 0.57-0.72 m/s at v_r 0.4
#   against their 0.41-0.43); odometry_source rebuilds the target in the same axes;
# * it dropped one point per call (the list's first point, once per GetPoint call), but
#   that did not bind: their loop slept 5 ms between calls, and their vr 0.4 runs drove
#   0.40-0.43 m/s, faster than one 1.8 cm point per 20 Hz call (0.36 m/s) would let them,
#   so the twin drops every point within d_switch (max_advance_per_call 0, as today);
# * their odometry_source asked point_creator with the last fix, not a prediction (its
#   Kalman gain was 1), held in an Eigen::MatrixXf, UTM in single precision: on a grid
#   of 0.0625 m east and 0.5 m north, with the IMU's yaw (odometry_source authors_pose,
#   p2p_nav_core.geo.geodesy.Float32Utm). Not set here: the fit with it predicted the
#   held-out runs worse (4 of 10 against 5, docs/twin.md "Tried, and not kept").
# * their imu_driver.cpp answered Angle's omega with the gyro's y axis
#   (angular_velocity.y): on their level robot a pitch rate, about 0, so eq. 5's speed
#   term y_e omega, with y_e their distance ahead, never acted (odometry_source
#   authors_omega). Not set here: on the fitted twin (TWIN_YAML) the curves then stall
#   in its motors' dead band on some seeds, and with a smaller one they miss as before; the
#   fit run again with it found a worse twin (1 of 10 held out; docs/twin.md "Stop 26",
#   "Stop 27"), so the twin is the one fitted without it.
# Everything else of config/robot.yaml is the paper's algorithm or acts only at the ends
# of the track, which the evaluation trims.
AUTHORS_SOFTWARE = {'odometry_source': {'heading_bias_time_constant_s': 0.0,
                                        'authors_axes': True},
                    'point_creator': {'authors_axes': True}}

# A run started from its log starts where the log does, with the robot on its way: the
# log of slinger7.1 begins 3.8 m along its track, and the robot drove on from there. So
# point_creator takes the nearest point ahead (start_at nearest), not point 0 behind the
# robot, which would turn the twin round for a detour the field robot never drove.
FROM_LOG = {'point_creator': {'start_at': 'nearest'}}

# A run predicted from its log is abandoned after this many times the log's duration (its
# fixes at LOG_RATE_HZ), at least MIN_TIME_CAP_S: a twin that slow is not the robot of the
# log, and a twin that stalls would drive the loop to its 600 s timeout, 9 s of CPU a run,
# a third of the fit's time. Such a run is unfinished, as a stalled one is.
TIME_CAP_FACTOR = 3.0
MIN_TIME_CAP_S = 60.0
LOG_RATE_HZ = 10.0

STAT_KEYS = ('max_abs_error_m', 'rms_error_m', 'p95_abs_error_m', 'wavelength_m', 'fix_step_m')


@dataclass(frozen=True)
class FieldRun:
    """One of the authors' runs: its track, log, SMC gains and point_creator settings."""

    name: str
    track_file: str
    log_file: str
    gains: dict             # k1, k2, k3, vr
    point: dict             # d_switch, d_e_switch, arrlength


def _yaml(path):
    try:
        with open(path) as f:
            return yaml.safe_load(f) or {}
    except yaml.YAMLError as e:
        raise TwinError(f'{path}: not YAML: {e}') from None


def load_field_runs(runs_yaml=RUNS_YAML):
    """The runs of data/field-data/runs.yaml, in its order (names, files, parameters).

    Raises :class:`TwinError` naming the file and run of a missing or bad entry."""
    data = _yaml(runs_yaml)
    base = os.path.dirname(runs_yaml)
    defaults = data.get('defaults', {}) if isinstance(data, dict) else {}
    entries = data.get('runs') if isinstance(data, dict) else None
    if not isinstance(entries, dict) or not entries:
        raise TwinError(f'{runs_yaml}: expected a mapping "runs: {{name: {{track, k1, ...}}}}"')
    runs = []
    for name, r in entries.items():
        where = f'{runs_yaml}: run {name!r}'
        if not isinstance(r, dict) or 'track' not in r:
            raise TwinError(f'{where} needs a track')
        gains = {}
        for k in ('k1', 'k2', 'k3', 'vr'):
            try:
                gains[k] = float(r[k])
            except KeyError:
                raise TwinError(f'{where} has no {k}') from None
            except (TypeError, ValueError):
                raise TwinError(f'{where}: {k} is not a number: {r[k]!r}') from None
        point = {k: r.get(k, defaults.get(k)) for k in ('d_switch', 'd_e_switch', 'arrlength')}
        runs.append(FieldRun(name, os.path.join(base, 'tracks', str(r['track'])),
                             os.path.join(base, 'logs', f'{name}.log'), gains,
                             {k: v for k, v in point.items() if v is not None}))
    return runs


def load_twin(path=TWIN_YAML):
    """fake_robot's parameters of a twin file (a flat mapping, config/sim.yaml's names).

    A key that is not a model parameter of fake_robot (a typo would be ignored by the node)
    raises :class:`TwinError` naming the file and the key."""
    from fake_robot.config import GPS_PARAMS, IMU_PARAMS, PLANT_PARAMS
    data = _yaml(path)
    if not isinstance(data, dict):
        raise TwinError(f'{path}: expected a mapping of fake_robot parameters')
    known = set(PLANT_PARAMS) | set(GPS_PARAMS) | set(IMU_PARAMS)
    unknown = sorted(set(data) - known)
    if unknown:
        raise TwinError(f'{path}: {unknown} are not model parameters of fake_robot '
                        f'(config/sim.yaml names them)')
    return data


def score(track_latlon, latlon, name='twin'):
    """evaluate_run's statistics of positions against a track, the error wavelength, the pace.

    Returns {max_abs_error_m, rms_error_m, p95_abs_error_m, wavelength_m, fix_step_m (the
    median step between moving fixes, the speed at the GPS rate), mean_error_m (the mean
    left offset; not one of :data:`STAT_KEYS`)}, the errors and stations (for plots)."""
    ev = evaluate_run(track_latlon, make_run(name, latlon))
    s = ev.stats
    return ({'max_abs_error_m': s.max_abs_error_m, 'rms_error_m': s.rms_error_m,
             'p95_abs_error_m': s.p95_abs_error_m,
             'wavelength_m': error_wavelength_m(ev.errors_m, ev.along_m),
             'fix_step_m': fix_step_m(latlon),
             'mean_error_m': float(np.mean(ev.errors_m)) if len(ev.errors_m) else math.nan},
            ev.errors_m, ev.along_m)


@functools.lru_cache(maxsize=32)
def _log_latlon(log_file):
    """A log's fixes (N, 2 lat/lon), read once per process: its scores, start, duration."""
    latlon = load_log(log_file).latlon
    latlon.setflags(write=False)
    return latlon


def field_scores(run):
    """:func:`score` of a field run's log."""
    track = np.asarray(read_track(run.track_file), dtype=float)
    return score(track, _log_latlon(run.log_file), run.name)


def software_offset_m(run):
    """The left offset at which the authors' software alone holds an ideal robot on ``run``.

    :func:`p2p_nav_core.sim.twin.authors_axes_offset_m` with the run's gains and track: the
    target d_switch less half the track's mean point spacing ahead, the look-ahead point
    arrlength - 1 spacings beyond it, and the track's mean curvature (its turn from end to
    end over its length; 0 for a line, a first-order figure for a track that bends both
    ways). The distance ahead is an approximation: the tracker keeps the target between
    d_switch and a spacing more from the robot, D = d_switch + half a spacing on average,
    and the robot's offset e shortens its distance ahead to sqrt(D^2 - e^2); together a few
    mm of e on the authors' runs (the noise-free twin sits within 1 cm of it, test_twin).
    The part of the run's mean offset that is not the robot."""
    track = np.asarray(read_track(run.track_file), dtype=float)
    if len(track) < 3:
        raise TwinError(f'{run.name}: {run.track_file} has {len(track)} points (3 needed)')
    xy = LocalFrame.from_points(track).points_to_local(track)
    step = np.diff(xy, axis=0)
    lengths = np.hypot(step[:, 0], step[:, 1])
    step, lengths = step[lengths > 0.0], lengths[lengths > 0.0]     # repeated points
    if len(lengths) < 2:
        raise TwinError(f'{run.name}: {run.track_file} has fewer than 3 distinct points')
    spacing = float(np.mean(lengths))
    heading = np.arctan2(step[:, 1], step[:, 0])
    turn = float(np.sum(np.angle(np.exp(1j * np.diff(heading)))))
    ahead = float(run.point.get('d_switch', DEFAULT_D_SWITCH_M)) - spacing / 2
    n = int(run.point.get('arrlength', DEFAULT_ARRLENGTH))
    g = run.gains
    try:
        return authors_axes_offset_m(float(g['k2']), float(g['k3']), float(g['vr']),
                                     max(ahead, 0.0), max(ahead, 0.0) + (n - 1) * spacing,
                                     turn / float(np.sum(lengths)))
    except TwinError as e:
        raise TwinError(f'{run.name}: {e}') from None


def log_start(log_file, frame):
    """The antenna's start (x m, y m, theta rad) in ``frame`` from a log's first fixes."""
    latlon = _log_latlon(log_file)
    try:
        return start_from_fixes(frame.points_to_local(latlon))
    except TwinError as e:
        raise TwinError(f'{log_file}: {e}') from None


def _merge(*layers):
    out = {}
    for layer in layers:
        for node, params in (layer or {}).items():
            out.setdefault(node, {}).update(params)
    return out


@functools.lru_cache(maxsize=16)
def _prepare(track_file, start_log, over_json):
    """The loop's inputs for a run of one twin, and the track (lat, lon): the same for
    every seed, so read once per process for the seeds of a prediction.

    ``over_json``: the overrides as JSON (hashable). The seed does not enter them: it is
    only the loop's noise streams. run_loop reads these and changes none of them."""
    over = json.loads(over_json)
    xy, start, settings, plant, gps, imu = loop_setup.setup(track_file, 1, over)
    if start_log is not None:
        frame = LocalFrame(settings.datum_lat, settings.datum_lon)
        ax, ay, th = log_start(start_log, frame)
        # the log has the antenna; the plant starts with its turning centre
        fx, ly = gps.antenna_offset_m, gps.antenna_offset_left_m
        c, s = math.cos(th), math.sin(th)
        start = (ax - (fx * c - ly * s), ay - (fx * s + ly * c), th)
        duration_s = len(_log_latlon(start_log)) / LOG_RATE_HZ
        settings = dataclasses.replace(settings, max_time_s=min(
            settings.max_time_s, max(MIN_TIME_CAP_S, TIME_CAP_FACTOR * duration_s)))
    track = np.asarray(read_track(track_file), dtype=float)
    for shared in (xy, track):      # shared by the seeds: a change would raise, not leak
        shared.setflags(write=False)
    return xy, start, settings, plant, gps, imu, track


def predict_once(track_file, start_log, twin, seed, gains=None, point=None, controller=None,
                 software=AUTHORS_SOFTWARE):
    """One twin run: (scores dict with ``finished``, errors, stations, LoopResult).

    ``twin``: fake_robot parameters; ``gains``: odometry_source's (k1, k2, k3, vr, or the
    controller's); ``point``: point_creator's (d_switch, arrlength, ...); ``start_log``: the
    log whose first fixes give the start (None: the track's start, as sim.launch)."""
    od = dict(gains or {})
    if controller:
        od['controller'] = controller
    over = _merge(software, FROM_LOG if start_log is not None else None,
                  {'fake_robot': dict(twin), 'odometry_source': od,
                   'point_creator': dict(point or {})})
    xy, start, settings, plant, gps, imu, track = _prepare(
        track_file, start_log, json.dumps(over, sort_keys=True))
    result = run_loop(xy, start, settings, plant, gps, imu, seed=seed)
    unscored = ({'finished': False, 'mean_error_m': math.nan,
                 **{k: float('nan') for k in STAT_KEYS}},
                np.empty(0), np.empty(0), result)
    if len(result.fixes) == 0:
        return unscored
    try:
        stats, err, along = score(track, result.fixes[:, 1:3])
    except RunError:
        return unscored
    stats['finished'] = bool(result.finished)
    return stats, err, along, result


def summarise(per_seed):
    """{statistic: band, finished: every seed, seeds: n} of one run's scores per seed."""
    out = {k: band([r[k] for r in per_seed]) for k in STAT_KEYS}
    out['finished'] = all(r['finished'] for r in per_seed)
    out['seeds'] = len(per_seed)
    return out


# --------------------------------------------------------------------------------------
# Calibration

PI = math.pi

# The candidates, each bounded to what is physically plausible for the authors' robot
# (paper section 4: Maxon EC-max 40 motors on 4-Q-EC drivers set by an LTC1661 DAC, an
# Emlid Reach RTK with FLEPOS corrections, a Sparkfun Razor 9DoF M0 on a mast).
PARAMETERS = (
    TwinParameter('imu_heading_wander_rad', 0.0, 0.2, 'rad',
                  'the wandering yaw error of a magnetometer-fused AHRS on a mast: motor '
                  'currents, iron in the soil, and the tilt-compensation error as the mast '
                  'sways over rough ground; 5-10 deg is common for a Razor near motors, at '
                  'most 11.5 deg'),
    TwinParameter('imu_heading_wander_time_s', 0.5, 30.0, 's',
                  'from half a second (the mast swaying, motor-current swings) to half a '
                  'minute (iron along the field at 0.3-0.4 m/s)'),
    TwinParameter('imu_heading_drift_rad_per_sqrt_s', 0.0, 0.01, 'rad/sqrt(s)',
                  'a random walk of the yaw between magnetometer corrections: at most '
                  '0.01, i.e. ~3.8 deg over a 45 s run (a trend over the whole line)'),
    TwinParameter('imu_heading_bias_rad', -0.09, 0.09, 'rad',
                  'the constant yaw error left by a magnetometer calibration: +-5 deg'),
    TwinParameter('imu_heading_hard_iron_rad', 0.0, 0.1, 'rad',
                  'residual hard-iron error after calibration, amplitude of sin(theta + '
                  'phase): at most ~6 deg'),
    TwinParameter('imu_heading_hard_iron_phase_rad', -PI, PI, 'rad', 'any phase',
                  periodic=True),
    TwinParameter('imu_heading_lag_s', 0.0, 1.0, 's',
                  'the AHRS filter\'s lag of the yaw: up to a second'),
    TwinParameter('imu_gyro_noise_radps', 0.001, 0.02, 'rad/s',
                  'a MEMS gyro with vibration: 0.06-1.1 deg/s at 50 Hz'),
    TwinParameter('motor_gain_mismatch_frac', -0.05, 0.05, '-',
                  'left/right speed gain difference of two analogue drivers and tyres: '
                  '5 % is a bad case'),
    TwinParameter('motor_time_constant_s', 0.05, 0.6, 's',
                  'speed-mode drivers with their ramp on a ~30 kg platform: tenths of a s'),
    TwinParameter('dac_deadband', 0.0, 40.0, 'counts',
                  'static friction: up to 40 counts (0.1 m/s of the authors\' fit) more '
                  'than the fit\'s own zero'),
    TwinParameter('dac_gain_per_mps', 380.0, 465.0, 'counts/(m/s)',
                  'the true DAC-to-speed slope within +-10 % of the authors\' tachometer '
                  'fit (421.3)'),
    TwinParameter('dac_offset', -90.0, -50.0, 'counts',
                  'the fit\'s offset (-71.43) within about +-20 counts (+-0.05 m/s at the '
                  'wheel)'),
    TwinParameter('slip_frac', 0.0, 0.1, '-', 'longitudinal slip on grass: 0-10 %'),
    TwinParameter('turn_slip_frac', 0.0, 0.4, '-',
                  'skid-steer turning loss: an effective track 1-1.67x the wheel track'),
    TwinParameter('gps_latency_s', 0.02, 0.3, 's',
                  'RTK solution and NMEA over TCP/Wi-Fi: 20-300 ms'),
    TwinParameter('gps_fix_noise_m', 0.005, 0.04, 'm',
                  'RTK fixed per axis, 7 mm + 1 ppm of a 10-20 km FLEPOS baseline, up to '
                  '4 cm with multipath'),
    TwinParameter('gps_noise_correlation_time_s', 0.0, 20.0, 's',
                  'multipath and correction age make RTK errors wander for seconds'),
    TwinParameter('antenna_offset_m', -0.3, 0.3, 'm',
                  'the antenna "on the electricity box": within the 0.6 m long body'),
    TwinParameter('antenna_offset_left_m', 0.0, 0.3, 'm',
                  'the paper: "at the upper left side", so left of the centre line, '
                  'within the half-width of the 0.6 m wide body'),
)


def design(n, seed, parameters=PARAMETERS, centre=None, half_width=None):
    """``n`` twins (fake_robot parameter dicts) of a Latin hypercube over the bounds.

    With ``centre`` (a twin) and ``half_width`` (a fraction of each range), the hypercube
    covers only that box around it, clipped to the bounds: the second, local stage."""
    u = latin_hypercube(n, len(parameters), seed)
    out = []
    for row in u:
        twin = {}
        for p, x in zip(parameters, row):
            if centre is None:
                v = p.value(x)
            elif p.periodic:
                span = (p.hi - p.lo) * half_width
                v = p.lo + (centre[p.name] + span * (2.0 * x - 1.0) - p.lo) % (p.hi - p.lo)
            else:
                span = (p.hi - p.lo) * half_width
                lo = max(p.lo, centre[p.name] - span)
                hi = min(p.hi, centre[p.name] + span)
                v = lo + (hi - lo) * x
            twin[p.name] = float(v)
        out.append(twin)
    return out


def _task(args):
    """One (twin, run, seed) of a design: (key, scores) for the worker pool."""
    key, twin, run, seed = args
    stats = predict_once(run.track_file, run.log_file, twin, seed, gains=run.gains,
                         point=run.point)[0]
    return key, stats


def evaluate(twins, runs, seeds, pool_map, progress=None):
    """Scores of every twin on every run and seed: ``[twin][run] -> [scores per seed]``.

    ``pool_map``: an unordered map (``Pool.imap_unordered`` or a plain one); ``progress``:
    called once per finished task."""
    tasks = [((i, j, s), twin, run, s) for i, twin in enumerate(twins)
             for j, run in enumerate(runs) for s in seeds]
    out = [[[None] * len(seeds) for _ in runs] for _ in twins]
    index = {s: k for k, s in enumerate(seeds)}
    for (i, j, s), stats in pool_map(_task, tasks):
        out[i][j][index[s]] = stats
        if progress:
            progress()
    return out


def loss_matrix(scores, field):
    """(twins, runs) array of :func:`run_loss` of each twin's seeds against the field."""
    return np.array([[run_loss(per_seed, f) for per_seed, f in zip(row, field)]
                     for row in scores])
