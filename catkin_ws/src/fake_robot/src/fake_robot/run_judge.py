"""When a simulated run is over, and how well it went (ROS-free; sim_monitor wraps it).

A run ends when

* ``complete``: the track is complete (point_creator's ``track_complete``) and, after
  ``stop_check_s`` more, the robot has stood still over the last ``stop_window_s``
  (``stopped_after_end`` says whether it did);
* ``timeout``: ``timeout_s`` passed since the monitor started;
* ``stuck``: the furthest point reached along the track did not advance by
  ``stuck_progress_m`` for ``stuck_timeout_s``.

The cross-track errors are those of the ground-truth positions of the turning centre
against the reference track (:mod:`p2p_nav_core.runs.evaluation`: signed, left positive,
positions projecting before the start or beyond the end dropped), from the first motion
to the end of the track (or of the run).

A run may start anywhere on the track (fake_robot ``~start_station_m`` with point_creator
``~start_at: nearest``): "finished" is point_creator's ``track_complete``, i.e. the last
point reached, wherever the run began; ``start_station_m`` in the summary is the station of
the first ground-truth sample, and ``covered_fraction`` stays the share of the WHOLE track,
so a run started at s0 covers at most (length - s0) / length of it. The stuck rule counts
progress from where the robot started.
"""
import math

import numpy as np

from p2p_nav_core.geo.polyline import Polyline
from p2p_nav_core.runs.evaluation import EvaluationError, error_stats

CHUNK = 400          # positions per projection batch (memory: CHUNK x segments)
MOVING_MPS = 0.01    # a speed above this counts as motion


class RunJudge:
    def __init__(self, timeout_s=600.0, stuck_timeout_s=30.0, stuck_progress_m=0.1,
                 stop_check_s=3.0, stop_window_s=1.0, stopped_speed_mps=0.02,
                 stopped_distance_m=0.02, settle_distance_m=0.0):
        for name, v in (('timeout_s', timeout_s), ('stuck_timeout_s', stuck_timeout_s),
                        ('stuck_progress_m', stuck_progress_m), ('stop_check_s', stop_check_s),
                        ('stop_window_s', stop_window_s),
                        ('stopped_speed_mps', stopped_speed_mps),
                        ('stopped_distance_m', stopped_distance_m)):
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f'{name} must be a finite number > 0, got {v!r}')
        if not (math.isfinite(settle_distance_m) and settle_distance_m >= 0):
            raise ValueError(f'settle_distance_m must be >= 0, got {settle_distance_m!r}')
        if stop_window_s > stop_check_s:
            raise ValueError('stop_window_s must not exceed stop_check_s')
        self.timeout_s = timeout_s
        self.stuck_timeout_s = stuck_timeout_s
        self.stuck_progress_m = stuck_progress_m
        self.stop_check_s = stop_check_s
        self.stop_window_s = stop_window_s
        self.stopped_speed_mps = stopped_speed_mps
        self.stopped_distance_m = stopped_distance_m
        self.settle_distance_m = settle_distance_m
        self.line = None
        self.t_start = None
        self.t_motion = None
        self.t_complete = None
        self.t_end = None
        self.reason = None
        self.stopped_after_end = None
        self._t, self._x, self._y, self._v = [], [], [], []
        self._clear_projections()
        self._t_progress = None
        self.n_cmd = 0
        self.last_cmd = None

    # -- inputs -----------------------------------------------------------------------

    def set_track(self, track_xy):
        self.line = track_xy if isinstance(track_xy, Polyline) else Polyline(track_xy)
        self._clear_projections()     # a new track: project again, onto it

    def _clear_projections(self):
        """No sample projected yet, and progress from scratch."""
        self._along = []            # along-track station of each projected sample
        self._cross = []            # its signed cross-track error (left +)
        self._on_track = []         # whether it projects onto the track (not before/after)
        self._best_along = -math.inf  # furthest station reached
        self._mark_along = None       # station at the last progress mark

    def start(self, t_s):
        if self.t_start is None:
            self.t_start = t_s
            self._t_progress = t_s

    def add_truth(self, t_s, x_m, y_m, v_mps):
        if not all(math.isfinite(c) for c in (t_s, x_m, y_m, v_mps)):
            return
        if self._t and t_s < self._t[-1]:
            return                              # out of order (clock reset): ignore
        self._t.append(t_s)
        self._x.append(x_m)
        self._y.append(y_m)
        self._v.append(v_mps)
        if self.t_motion is None and abs(v_mps) > MOVING_MPS:
            self.t_motion = t_s

    def add_cmd(self, t_s, v_mps, omega_radps):
        self.n_cmd += 1
        self.last_cmd = (t_s, v_mps, omega_radps)

    def set_complete(self, t_s):
        if self.t_complete is None:
            self.t_complete = t_s

    # -- decisions --------------------------------------------------------------------

    def _project_new(self):
        if self.line is None:
            return
        n0 = len(self._along)
        if n0 >= len(self._t):
            return
        pts = np.column_stack([self._x[n0:], self._y[n0:]])
        for i in range(0, len(pts), CHUNK):
            r = self.line.project_many(pts[i:i + CHUNK])
            self._along.extend(float(a) for a in r['along_track_m'])
            self._cross.extend(float(c) for c in r['cross_track_m'])
            self._on_track.extend(bool(k) for k in ~(r['before_start'] | r['after_end']))
        for t, a in zip(self._t[n0:], self._along[n0:]):
            if self._mark_along is None:
                self._mark_along = a            # where the robot starts
            elif a > self._mark_along + self.stuck_progress_m:
                self._mark_along = a            # progress: restart the stuck timer
                self._t_progress = t
            self._best_along = max(self._best_along, a)

    def progress(self, speed_window_s=5.0):
        """Where the run is: (station m, fraction 0..1, signed cross-track error m, speed m/s
        averaged over the last ``speed_window_s``, ETA s or None), or None before the track
        and a projected sample. The ETA is the remaining length at that speed (None while
        standing)."""
        self._project_new()
        if self.line is None or not self._along:
            return None
        x, y = self._x[-1], self._y[-1]
        p = self.line.project(x, y)
        length = self.line.length_m
        station = min(max(p.along_track_m, 0.0), length)
        t1 = self._t[-1]
        k = int(np.searchsorted(self._t, t1 - speed_window_s))
        dt = t1 - self._t[k]
        speed = (self._along[-1] - self._along[k]) / dt if dt > 0 else 0.0
        eta = (length - station) / speed if speed > MOVING_MPS else None
        return station, station / length, p.cross_track_m, speed, eta

    def check(self, t_s):
        """The end reason once the run is over (and stays so), else ``None``."""
        if self.reason is not None:
            return self.reason
        self.start(t_s)
        self._project_new()
        if self.t_complete is not None:
            if t_s >= self.t_complete + self.stop_check_s:
                self.stopped_after_end = self._stood_still(t_s - self.stop_window_s, t_s)
                return self._end(t_s, 'complete')
            return None
        if t_s - self.t_start >= self.timeout_s:
            return self._end(t_s, 'timeout')
        if self._t_progress is not None and t_s - self._t_progress >= self.stuck_timeout_s:
            return self._end(t_s, 'stuck')
        return None

    def _end(self, t_s, reason):
        self.t_end = t_s
        self.reason = reason
        return reason

    def _stood_still(self, t0, t1):
        idx = [i for i, t in enumerate(self._t) if t0 <= t <= t1]
        if not idx:
            return False
        speed_ok = max(abs(self._v[i]) for i in idx) < self.stopped_speed_mps
        moved = math.hypot(self._x[idx[-1]] - self._x[idx[0]], self._y[idx[-1]] - self._y[idx[0]])
        return speed_ok and moved < self.stopped_distance_m

    # -- results ----------------------------------------------------------------------

    def errors(self, min_along_m=0.0):
        """Signed cross-track errors of the samples from the first motion to the end of the
        track (or of the run), whose station is at least ``min_along_m``."""
        if self.line is None:
            raise EvaluationError('no track received (reference_path / track_file)')
        self._project_new()
        t0 = self.t_motion if self.t_motion is not None else (self._t[0] if self._t else 0.0)
        t1 = self.t_complete if self.t_complete is not None else math.inf
        sel = [i for i, t in enumerate(self._t)
               if t0 <= t <= t1 and self._along[i] >= min_along_m]
        if not sel:
            raise EvaluationError('no ground-truth sample in the evaluated part of the run')
        # the projections made as the samples came (_project_new), not made again: the
        # same as evaluation.cross_track_errors, which keeps what projects onto the track
        keep = [i for i in sel if self._on_track[i]]
        return (np.asarray(self._cross, dtype=float)[keep],
                np.asarray(self._along, dtype=float)[keep])

    def _stats(self, min_along_m=0.0):
        try:
            e, a = self.errors(min_along_m)
            if e.size == 0:
                raise EvaluationError('no sample projects onto the track')
        except EvaluationError as err:
            return {'error': str(err)}
        covered = float((a.max() - a.min()) / self.line.length_m)
        s = error_stats(e, self.line.length_m, covered).as_dict()
        return {k: (round(v, 5) if isinstance(v, float) else v) for k, v in s.items()}

    def end_offset_m(self):
        """Where the robot is now against the track's last point (m), along the last
        segment: negative short of it, positive past it; None without a track or a pose."""
        if self.line is None or not self._x or len(self.line.points) < 2:
            return None
        a, b = self.line.points[-2], self.line.points[-1]
        d = b - a
        n = math.hypot(d[0], d[1])
        if n == 0.0:
            return None
        return float(((self._x[-1] - b[0]) * d[0] + (self._y[-1] - b[1]) * d[1]) / n)

    def summary(self):
        """A plain dict (YAML/JSON-ready) of the run."""
        x, y = np.asarray(self._x), np.asarray(self._y)
        driven = float(np.sum(np.hypot(np.diff(x), np.diff(y)))) if len(x) > 1 else 0.0

        def r(v, n=3):
            return None if v is None else round(float(v), n)

        out = {
            'finished': self.t_complete is not None,
            'reason': self.reason,
            'stopped_after_end': self.stopped_after_end,
            'track_length_m': r(self.line.length_m) if self.line is not None else None,
            'time_s': (r(self.t_complete - self.t_motion)
                       if self.t_complete is not None and self.t_motion is not None else None),
            # the scored window in ground_truth header stamps (sim time, unrounded), so
            # that a recording of the run can be scored on exactly the same samples
            'scored_from_s': self.t_motion,
            'scored_to_s': self.t_complete,
            'sim_duration_s': (r(self.t_end - self.t_start)
                               if self.t_end is not None and self.t_start is not None else None),
            'distance_driven_m': r(driven),
            'start_station_m': r(self._along[0]) if self._along else None,
            'progress_m': r(self._best_along) if self._best_along > -math.inf else None,
            'final_speed_mps': r(self._v[-1], 4) if self._v else None,
            'end_offset_m': r(self.end_offset_m(), 4),
            'n_ground_truth': len(self._t),
            'n_cmd_vel': self.n_cmd,
            'cross_track': self._stats(),
        }
        if self.settle_distance_m > 0:
            out['settle_distance_m'] = self.settle_distance_m
            out['cross_track_after_settle'] = self._stats(self.settle_distance_m)
        return out


def format_summary(s, title='p2p_nav sim summary'):
    """Human-readable lines of a :meth:`RunJudge.summary`."""
    lines = [f'==== {title} ====']
    if s['finished']:
        stop = {True: 'and the robot stopped', False: 'but the robot did NOT stop',
                None: ''}[s['stopped_after_end']]
        lines.append(f"finished: yes, track complete after {s['time_s']} s {stop}".rstrip())
    else:
        lines.append(f"finished: NO ({s['reason']}); reached {s['progress_m']} m of "
                     f"{s['track_length_m']} m")
    start = s.get('start_station_m')
    began = f" (started at {start} m)" if start is not None and start > 0.5 else ''
    lines.append(f"track length: {s['track_length_m']} m{began}, driven "
                 f"{s['distance_driven_m']} m, sim time {s['sim_duration_s']} s")
    if s.get('end_offset_m') is not None:
        e = s['end_offset_m']
        lines.append(f"stopped {abs(e):.3f} m {'past' if e > 0 else 'short of'} the last point "
                     "(along the track)")
    for key, label in (('cross_track', 'cross-track error vs ground truth'),
                       ('cross_track_after_settle', 'after the first '
                        f"{s.get('settle_distance_m')} m")):
        c = s.get(key)
        if c is None:
            continue
        if 'error' in c:
            lines.append(f'{label}: n/a ({c["error"]})')
        else:
            lines.append(f"{label}: max {c['max_abs_error_m']:.3f} m, RMS "
                         f"{c['rms_error_m']:.3f} m, p95 {c['p95_abs_error_m']:.3f} m "
                         f"({c['n_samples']} samples, {100 * c['covered_fraction']:.0f} % of "
                         "the track)")
    return lines
