"""Runs: where the robot actually drove, and how well that followed a track.

A :class:`Run` is a sequence of WGS84 positions, with stamps when the source has them.
It comes from

* a log in the authors' format (``lat,lon`` or ``lat,lon,stamp`` per line, as
  measure_gps_pos writes it): :func:`load_log`;
* a rosbag: :func:`p2p_nav_core.runs.bagio.read_bag_run` (``ground_truth`` when present,
  else ``fix``; ROS is only needed for that one).

:func:`evaluate_run` scores a run against a track: the signed distance of each position to
the track polyline (left of travel positive), positions projecting before the start or
beyond the end left out (:mod:`p2p_nav_core.runs.evaluation`), plus the duration when stamps
exist. :func:`plot_evaluations` draws the paper's Figs. 10-12 for one or several runs.
"""
from dataclasses import dataclass
import os
import shlex

import numpy as np

from p2p_nav_core.geo.geodesy import GeodesyError, LocalFrame, UtmProjection, check_latlon, utm_zone
from p2p_nav_core.geo.polyline import Polyline
from p2p_nav_core.geo.waypoints import WaypointError, load_waypoints
from p2p_nav_core.runs.evaluation import EvaluationError, evaluate_projected, project_positions

#: A run whose median distance to the track is larger than this is refused as "not near
#: the track" (another track, another zone) instead of being reported as a huge error.
DEFAULT_MAX_PLAUSIBLE_ERROR_M = 5.0

#: The keys of :meth:`RunEvaluation.as_json_dict`, in order (the ``--json`` contract).
JSON_KEYS = ('max_abs_error_m', 'rms_error_m', 'mean_abs_error_m', 'p95_abs_error_m',
             'n_samples', 'track_length_m', 'covered_fraction', 'duration_s')


class RunError(EvaluationError):
    """A run that cannot be read or evaluated; ``str()`` names the file and the reason."""


@dataclass(frozen=True)
class ParameterChange:
    """A live change of a node's parameters (dynamic_reconfigure) during a run.

    ``t_s``: when (s, the run's clock); ``node``: whose; ``changes``: ((name, old, new),
    ...) of the parameters that changed.
    """

    t_s: float
    node: str
    changes: tuple

    def text(self):
        """``node: k2 0.12 -> 0.3, vr 0.3 -> 0.35``."""
        return f'{self.node}: ' + ', '.join(f'{n} {_short(a)} -> {_short(b)}'
                                            for n, a, b in self.changes)


def _short(value):
    return f'{value:g}' if isinstance(value, float) else str(value)


@dataclass(frozen=True)
class Run:
    """Positions of one run.

    ``latlon``: (N, 2) degrees; ``stamps_s``: (N,) seconds or None; ``track_latlon``:
    the reference path recorded with the run (a bag's ``reference_path``), or None;
    ``parameter_changes``: the live parameter changes recorded with it (a bag's
    ``parameter_updates``), :class:`ParameterChange` in time order.
    """

    name: str
    latlon: np.ndarray
    stamps_s: object = None
    source: str = '<memory>'
    topic: object = None
    track_latlon: object = None
    parameter_changes: tuple = ()

    def __len__(self):
        return len(self.latlon)


def run_name(path):
    """A run's display name from its file: ``logs/line1.1.log`` -> ``line1.1``."""
    base = os.path.basename(os.fspath(path).rstrip('/'))
    for ext in ('.log', '.bag', '.csv', '.txt'):
        if base.endswith(ext):
            return base[:-len(ext)]
    return base


def make_run(name, latlon, stamps_s=None, source='<memory>', topic=None, track_latlon=None,
             parameter_changes=()):
    """A validated :class:`Run` (finite, in-range positions; stamps that never go back).

    ``latlon``: (N, 2) degrees; ``stamps_s``: N stamps (s) or None; ``source`` names the
    input in errors; the other fields as in :class:`Run`.
    """
    latlon = np.asarray(latlon, dtype=float).reshape(-1, 2)
    if len(latlon) == 0:
        raise RunError(f'{source}: no positions')
    try:
        check_latlon(latlon[:, 0], latlon[:, 1], f'{source}')
    except GeodesyError as e:
        raise RunError(str(e)) from None
    if stamps_s is not None:
        stamps_s = np.asarray(stamps_s, dtype=float).reshape(-1)
        if stamps_s.shape != (len(latlon),):
            raise RunError(f'{source}: {len(stamps_s)} stamps for {len(latlon)} positions')
        if not np.all(np.isfinite(stamps_s)):
            raise RunError(f'{source}: stamps must be finite numbers')
        back = np.nonzero(np.diff(stamps_s) < 0.0)[0]
        if back.size:
            raise RunError(f'{source}: stamps go back in time at position {back[0] + 2}')
    return Run(str(name), latlon, stamps_s, str(source), topic, track_latlon,
               tuple(sorted(parameter_changes, key=lambda c: c.t_s)))


def load_log(path, name=None):
    """Read a log in the authors' format, ``lat,lon`` or ``lat,lon,stamp`` per line.

    The stamp (seconds) is used for the duration when EVERY line has one; a log where only
    some lines have a stamp is refused. Consecutive positions are not gap-checked (a GPS
    outage is part of the run, not an error in the file).
    """
    path = os.fspath(path)
    try:
        track = load_waypoints(path, max_gap_m=None, extra_columns=1)
    except WaypointError as e:
        raise RunError(f'log {e}') from None
    # the optional third column, as load_waypoints read and checked it
    stamps = [extra[0] if extra else None for extra in track.extra]
    have = [s is not None for s in stamps]
    if all(have):
        stamps_s = np.array(stamps, dtype=float)
    elif not any(have):
        stamps_s = None
    else:
        first = track.line_numbers[have.index(not have[0])]
        raise RunError(f'log {path}:{first}: some lines have a stamp (third column) and '
                       'others not')
    return make_run(name or run_name(path), track.latlon, stamps_s, path)


@dataclass(frozen=True)
class RunEvaluation:
    """A run scored against a track; the arrays are for plots."""

    run: Run
    track_latlon: np.ndarray
    stats: object                 # evaluation.ErrorStats
    duration_s: object            # float, or None without stamps
    errors_m: np.ndarray          # signed errors of the kept positions (left positive)
    along_m: np.ndarray           # their stations along the track
    on_track: np.ndarray          # (N,) bool over all positions of the run
    change_stations: tuple = ()   # ((station m, ParameterChange), ...) of the live changes

    @property
    def name(self):
        """The name of the run."""
        return self.run.name

    def as_json_dict(self):
        """Exactly the keys of :data:`JSON_KEYS`."""
        d = self.stats.as_dict()
        d['duration_s'] = self.duration_s
        return {k: d[k] for k in JSON_KEYS}


def evaluate_run(track_latlon, run, max_plausible_error_m=DEFAULT_MAX_PLAUSIBLE_ERROR_M):
    """Score a :class:`Run` against a lat/lon track; returns a :class:`RunEvaluation`.

    ``track_latlon``: (N, 2) degrees. Both are projected in a local frame at the track's
    first point, like :func:`p2p_nav_core.runs.evaluation.evaluate_latlon`.

    ``duration_s`` is the time between the first and the last kept position (those that
    project onto the track), None when the run has no stamps.
    Raises :class:`RunError` naming the run when nothing projects onto the track or the run
    does not lie near it (median error above ``max_plausible_error_m``).
    """
    track_latlon = np.asarray(track_latlon, dtype=float)
    try:
        frame = LocalFrame.from_points(track_latlon)
        line = Polyline(frame.points_to_local(track_latlon))
        err, along, on = project_positions(line, frame.points_to_local(run.latlon))
        stats = evaluate_projected(line.length_m, err[on], along[on], max_plausible_error_m)
    except (EvaluationError, GeodesyError, ValueError) as e:
        raise RunError(f'{run.name} ({run.source}): {e}') from None
    duration = None
    stations = []
    if run.stamps_s is not None:
        kept = run.stamps_s[on]
        duration = float(kept.max() - kept.min())
        # each live change at the station of the position nearest to it in time
        for change in run.parameter_changes:
            i = int(np.argmin(np.abs(run.stamps_s - change.t_s)))
            stations.append((float(min(max(along[i], 0.0), line.length_m)), change))
    return RunEvaluation(run, track_latlon, stats, duration, err[on], along[on], on,
                         tuple(stations))


def scored_label(run):
    """What a run's positions are: its bag topic, or ``log`` for a position log.

    The topic is e.g. ``/ground_truth`` or ``/fix``."""
    return run.topic if run.topic else 'log'


def markdown_table(evaluations):
    """A Markdown table, one row per :class:`RunEvaluation`.

    Its last column, ``scored``, says which positions were scored (:func:`scored_label`)."""
    head = ('| run | max abs (m) | RMS (m) | mean abs (m) | p95 abs (m) | samples | '
            'track (m) | covered | duration (s) | scored |')
    rows = [head, '|' + '---|' * 10]
    for ev in evaluations:
        s = ev.stats
        dur = '-' if ev.duration_s is None else f'{ev.duration_s:.1f}'
        rows.append(f'| {ev.name} | {s.max_abs_error_m:.3f} | {s.rms_error_m:.3f} | '
                    f'{s.mean_abs_error_m:.3f} | {s.p95_abs_error_m:.3f} | {s.n_samples} | '
                    f'{s.track_length_m:.2f} | {100.0 * s.covered_fraction:.0f}% | {dur} | '
                    f'{scored_label(ev.run)} |')
    return '\n'.join(rows) + '\n'


def plot_evaluations(evaluations, path, title=None, dpi=100):
    """Draw the paper's Figs. 10-12 of one or several runs (:class:`RunEvaluation`) as a PNG.

    (a) the trajectories and the track in UTM coordinates (zone computed from the track),
    each start a red star; (b) the signed error (left positive) against the distance along
    the track, a dashed line where a parameter was changed live (labelled with the change).
    Several runs are overlaid with a legend. Needs matplotlib (imported here,
    Agg backend). ``path``: the PNG file; ``title``: an optional figure title; ``dpi``:
    the resolution of the PNG.
    """
    if not evaluations:
        raise RunError('nothing to plot')
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from matplotlib.ticker import ScalarFormatter

    track = evaluations[0].track_latlon
    zone = utm_zone(float(track[0, 0]), float(track[0, 1]))
    utm = UtmProjection(zone)
    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(13, 5.5))
    te, tn = utm.forward(track[:, 0], track[:, 1])
    ax_a.plot(te, tn, color='0.3', lw=2.5, alpha=0.6, label='track', zorder=1)
    colors = plt.rcParams['axes.prop_cycle'].by_key()['color']
    for i, ev in enumerate(evaluations):
        c = colors[i % len(colors)]
        if ev.track_latlon is not track and not np.array_equal(ev.track_latlon, track):
            oe, on_ = utm.forward(ev.track_latlon[:, 0], ev.track_latlon[:, 1])
            ax_a.plot(oe, on_, color=c, lw=1.5, ls=':', alpha=0.7, zorder=1)
        e, n = utm.forward(ev.run.latlon[:, 0], ev.run.latlon[:, 1])
        label = f'{ev.name} [{scored_label(ev.run)}] (max {ev.stats.max_abs_error_m:.3f} m, ' \
                f'RMS {ev.stats.rms_error_m:.3f} m)'
        ax_a.plot(e, n, '.-', color=c, ms=2.5, lw=0.8, label=f'{ev.name} [{scored_label(ev.run)}]',
                  zorder=2)
        ax_a.plot(e[0], n[0], marker='*', color='red', ms=16, mec='darkred', ls='none',
                  zorder=3, label='start' if i == 0 else None)
        # in the order driven (a log's lines and a bag's messages are in time order)
        ax_b.plot(ev.along_m, ev.errors_m, '.-', color=c, ms=2.5, lw=0.8, label=label)
        for station, change in ev.change_stations:      # where the gains changed, live
            ax_b.axvline(station, color=c, ls='--', lw=1.0, alpha=0.8)
            ax_b.annotate(change.text(), (station, 1.0), xycoords=('data', 'axes fraction'),
                          rotation=90, va='top', ha='right', fontsize=7, color=c)
    ax_a.set_aspect('equal', adjustable='datalim')
    for axis in (ax_a.xaxis, ax_a.yaxis):
        fmt = ScalarFormatter(useOffset=False)
        fmt.set_scientific(False)
        axis.set_major_formatter(fmt)
    ax_a.tick_params(axis='x', labelrotation=30)
    ax_a.set_xlabel(f'easting (m), UTM zone {zone}')
    ax_a.set_ylabel('northing (m)')
    ax_a.set_title('(a) trajectory in UTM coordinates, red star: start')
    ax_a.grid(True, alpha=0.3)
    ax_a.legend(loc='best', fontsize=8)
    ax_b.axhline(0.0, color='0.3', lw=1)
    ax_b.set_xlabel('distance along the track (m)')
    ax_b.set_ylabel('error with respect to the track (m), left +')
    ax_b.set_title('(b) signed cross-track error')
    ax_b.grid(True, alpha=0.3)
    ax_b.legend(loc='best', fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(os.fspath(path), dpi=dpi)
    plt.close(fig)


# ----------------------------------------------------------------------------- recording

#: Topics of a run, relative to the robot's namespace (docs/interfaces.md).
RECORD_TOPICS = ('fix', 'gnss_status', 'vel', 'imu', 'cmd_vel', 'steering_topic', 'odom',
                 'reference_path', 'target_point', 'map_datum', 'track_complete', 'stop_topic',
                 'run_status')
#: The live parameter changes (dynamic_reconfigure), so that evaluate_run shows where along
#: the track the gains changed.
RECONFIGURE_NODES = ('odometry_source', 'point_creator', 'drive_controller')
RECONFIGURE_TOPICS = tuple(f'{n}/{t}' for n in RECONFIGURE_NODES
                           for t in ('parameter_descriptions', 'parameter_updates'))
#: Recorded in the sim only: the truth the navigation never sees.
SIM_TOPICS = ('ground_truth',)
#: Global by ROS convention (tf2 and diagnostic_updater publish these absolute names).
GLOBAL_TOPICS = ('/tf', '/tf_static', '/diagnostics')


def record_topics(sim=False, extra=()):
    """The topic list of a recording, duplicates dropped and the order kept.

    Relative names stay relative; the recorder resolves them in its namespace. Never
    "everything" (``-a``): camera streams and the like would fill the card. ``sim`` adds
    :data:`SIM_TOPICS`; ``extra``: more names (a list, or one space-separated string). A
    name that is empty, private (``~``) or holds white space raises ``ValueError``.
    """
    if isinstance(extra, str):
        extra = extra.split()
    names = list(RECORD_TOPICS) + list(RECONFIGURE_TOPICS) + (list(SIM_TOPICS) if sim else []) \
        + list(GLOBAL_TOPICS) + list(extra)
    out = []
    for n in names:
        n = n.strip()
        if not n or n.startswith('~') or any(c.isspace() for c in n):
            raise ValueError(f'not a topic name: {n!r}')
        if n not in out:
            out.append(n)
    return out


def safe_name(text, default='run'):
    """A file-name-safe run label from a track name or path.

    Its base name without a track file's extension, anything but letters, digits, '.', '-'
    and '_' replaced by '_' (leading and trailing '.' and '_' stripped); ``default`` when
    nothing is left.
    """
    import re
    base = os.path.basename(os.fspath(text).rstrip('/'))
    stem, ext = os.path.splitext(base)
    if stem and ext.lower() in ('.csv', '.waypoint', '.waypoints', '.txt', '.geojson',
                                '.json', '.kml', '.log', '.bag', '.yaml'):
        base = stem
    base = re.sub(r'[^A-Za-z0-9._-]+', '_', base).strip('._')
    return base or default


def bag_prefix(bag_dir, track, when):
    """The name of a recording: ``<bag_dir>/<YYYY-MM-DD-HH-MM-SS>_<track>``.

    rosbag adds ``.bag``, or ``_0.bag``, ``_1.bag``, ... when splitting; the parameters go
    to ``<prefix>_params.yaml``. ``when``: a datetime; ``track``: a track name or path (its
    :func:`safe_name` is used); a ``~`` in ``bag_dir`` is expanded.
    """
    return os.path.join(os.path.expanduser(os.fspath(bag_dir)),
                        f'{when:%Y-%m-%d-%H-%M-%S}_{safe_name(track)}')


def teach_command(prefix, bags, make_track='make_track'):
    """The make_track command that turns a teach run's bag into a track, as one line.

    ``prefix``: the recording's :func:`bag_prefix`; ``bags``: the bag files written (one,
    or a split set ``<prefix>_0.bag`` ..., which make_track reads by its prefix). The track
    goes beside the bag as ``<prefix>_track.csv``, made from ``fix`` (what the GPS saw, on
    the robot as in the sim). None when no bag was written.
    """
    if not bags:
        return None
    run = bags[0] if len(bags) == 1 else prefix
    return (f'{shlex.quote(make_track)} -o {shlex.quote(prefix + "_track.csv")} '
            f'--from-run {shlex.quote(run)} --topic fix')


# ----------------------------------------------------------------------------- fields

@dataclass(frozen=True)
class FieldEvaluation:
    """A run over a whole field: coverage, per-swath errors, time (the arrays for plots).

    ``field``: the :class:`p2p_nav_core.geo.field.Field`; ``coverage``: its
    :class:`p2p_nav_core.geo.field.Coverage`; ``total_time_s``: first to last stamp of the
    run (None without stamps); ``path_length_m``: of the track; ``n_turns``: ``# turn``
    sections of the track; ``driven_xy``/``track_xy``: metres in the field's frame.
    """

    name: str
    field: object
    coverage: object
    total_time_s: object
    path_length_m: float
    n_turns: int
    driven_xy: np.ndarray
    track_xy: np.ndarray
    sections: tuple

    def as_json_dict(self):
        """The coverage figures, the turn count, total time and path length (JSON types)."""
        d = self.coverage.as_dict()
        d['n_turns'] = self.n_turns
        d['total_time_s'] = self.total_time_s
        d['path_length_m'] = self.path_length_m
        d['headland_m'] = self.field.headland_m
        d['width_m'] = self.field.width_m
        return d


def evaluate_field(run, track_latlon, track_text, boundary_latlon, headland_m, width_m,
                   settle_m=1.0):
    """Score a :class:`Run` over a whole field; returns a :class:`FieldEvaluation`.

    ``track_latlon``: the loaded track (degrees); ``track_text``: its file's text, for the
    ``# swath K`` / ``# turn K`` sections (None or without sections: the run is one pass,
    no per-swath statistics); ``boundary_latlon``, ``headland_m``, ``width_m``: the field
    (:func:`p2p_nav_core.geo.field.coverage` does the rest, ``settle_m`` after each turn).
    """
    from p2p_nav_core.geo import field as fieldlib
    try:
        fld = fieldlib.make_field(boundary_latlon, headland_m, width_m, f'{run.name}: field')
        track_xy = fld.frame.points_to_local(np.asarray(track_latlon, dtype=float))
        driven = fld.frame.points_to_local(run.latlon)
    except (fieldlib.TrackError, GeodesyError) as e:
        raise RunError(str(e)) from None
    sections = tuple(fieldlib.track_sections(track_text)) if track_text else ()
    if sections and sections[-1].stop != len(track_xy):
        raise RunError(f'{run.name}: the track file has {sections[-1].stop} points in its '
                       f'sections but {len(track_xy)} were loaded')
    cov = fieldlib.coverage(fld.boundary_xy, headland_m, width_m, driven,
                            list(sections) or None, track_xy if sections else None, settle_m)
    total = None
    if run.stamps_s is not None and len(run.stamps_s):
        total = float(run.stamps_s[-1] - run.stamps_s[0])
    length = float(np.sum(np.hypot(*np.diff(track_xy, axis=0).T)))
    n_turns = sum(1 for s in sections if s.kind == 'turn')
    return FieldEvaluation(run.name, fld, cov, total, length, n_turns, driven, track_xy,
                           sections)


def field_markdown(fe, vr_mps=None):
    """Markdown of a :class:`FieldEvaluation`: a summary line and a per-swath table."""
    c = fe.coverage
    t = '-' if fe.total_time_s is None else f'{fe.total_time_s:.1f} s'
    ref = f' (path {fe.path_length_m:.1f} m'
    ref += f' / v_r {vr_mps:g} m/s = {fe.path_length_m / vr_mps:.1f} s)' if vr_mps else ')'
    out = [f'Field, {fe.name}: covered {100 * c.covered_fraction:.2f}% of the inner field '
           f'({c.covered_area_m2:.2f} of {c.inner_area_m2:.2f} m^2, headland '
           f'{fe.field.headland_m:g} m, width {fe.field.width_m:g} m); overlap '
           f'{c.overlap_area_m2:.2f} m^2; skipped {c.skipped_area_m2:.2f} m^2 in '
           f'{len(c.skipped_polygons)} area(s); {fe.n_turns} turns; total time {t}{ref}', '']
    if c.swaths:
        out += ['| swath | max abs (m) | RMS (m) | samples |', '|---|---|---|---|']
        out += [f'| {s.number} | {s.max_abs_error_m:.3f} | {s.rms_error_m:.3f} | '
                f'{s.n_samples} |' for s in c.swaths]
        worst = max((s for s in c.swaths if s.n_samples), key=lambda s: s.max_abs_error_m,
                    default=None)
        if worst is not None:
            out += ['', f'worst swath: {worst.number}, max abs {worst.max_abs_error_m:.3f} m '
                    '(after settling from its turn)']
    return '\n'.join(out) + '\n'


def plot_field(fe, path, title=None, dpi=100):
    """Draw a :class:`FieldEvaluation` as a PNG: field, inner field, swaths, path, gaps.

    Local metres east/north of the field's first corner: the boundary (black), the inner
    field (dashed), the planned swaths (grey) and turns (light), the driven path (blue)
    and the skipped areas (red). Needs matplotlib (Agg backend).
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 7))
    b = np.vstack([fe.field.boundary_xy, fe.field.boundary_xy[:1]])
    ax.plot(b[:, 0], b[:, 1], color='k', lw=1.5, label='field')
    inner = np.asarray(fe.field.inner.exterior.coords)
    ax.plot(inner[:, 0], inner[:, 1], color='k', lw=1.0, ls='--', label='inner field')
    for i, s in enumerate(fe.sections):
        seg = fe.track_xy[s.start:s.stop]
        if len(seg) < 2:
            continue
        swath = s.kind != 'turn'
        ax.plot(seg[:, 0], seg[:, 1], color='0.55' if swath else '0.8', lw=1.0,
                label=('swaths' if swath else 'turns') if i < 2 else None)
    if not fe.sections:
        ax.plot(fe.track_xy[:, 0], fe.track_xy[:, 1], color='0.55', lw=1.0, label='track')
    for j, g in enumerate(fe.coverage.skipped_polygons):
        ax.fill(g[:, 0], g[:, 1], color='red', alpha=0.6, lw=0,
                label='skipped' if j == 0 else None)
    ax.plot(fe.driven_xy[:, 0], fe.driven_xy[:, 1], color='tab:blue', lw=0.7,
            label=f'{fe.name} (covered {100 * fe.coverage.covered_fraction:.1f}%)')
    ax.set_aspect('equal', adjustable='datalim')
    ax.set_xlabel('east of the first corner (m)')
    ax.set_ylabel('north (m)')
    ax.set_title(title or f'field coverage: {fe.name}')
    ax.grid(True, alpha=0.3)
    ax.legend(loc='best', fontsize=8)
    fig.tight_layout()
    fig.savefig(os.fspath(path), dpi=dpi)
    plt.close(fig)
