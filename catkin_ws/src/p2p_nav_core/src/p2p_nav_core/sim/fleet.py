"""A fleet of simulated robots: their names, tracks, shared datum and the fleet table.

ROS-free (launch/fleet.launch runs p2p_nav's ``fleet_tracks`` with it at launch time, and
fake_robot's ``fleet_monitor`` prints the table with it). Robot ``K`` (1-based) is named
``robotK`` and runs in the namespace ``/robotK``.

Tracks: either a list of track files, one per robot, or parallel copies of one track,
robot K's shifted ``(K - 1) * spacing_m`` to the LEFT of the base track (the side of
fake_robot's ``start_offset_m``), point for point
(:func:`p2p_nav_core.geo.polyline.offset_points`: the same number of points, so
point_creator's window of ``arrlength`` points covers the same length on every copy; shapely's
offset_curve would keep only the corners of a straight line). For a track with bends
tighter than the largest offset, make the copies with ``scripts/make_track --parallel``
and pass them as a list.

Datum: every robot's nodes get the same ``datum_lat``/``datum_lon``, the first point of
robot 1's track, so the robots share one ``map`` frame (REP 105: one world-fixed frame
for the fleet; each robot's own frames are prefixed ``robotK/``) and rviz shows them all
in it.
"""
import math

import numpy as np

from p2p_nav_core.geo.geodesy import LocalFrame
from p2p_nav_core.geo.polyline import offset_points

#: The nodes of a robot that take the map datum as ~datum_lat / ~datum_lon.
DATUM_NODES = ('fake_robot', 'point_creator', 'sim_monitor')


def robot_name(k):
    """The name (and namespace, without the slash) of robot ``k`` (1-based)."""
    if not isinstance(k, int) or isinstance(k, bool) or k < 1:
        raise ValueError(f'a robot number is an int >= 1, got {k!r}')
    return f'robot{k}'


def robot_names(n):
    """``['robot1', ..., 'robotN']``; ValueError unless ``n`` is an int >= 1."""
    if not isinstance(n, int) or isinstance(n, bool) or n < 1:
        raise ValueError(f'a fleet has n >= 1 robots, got n = {n!r}')
    return [robot_name(k) for k in range(1, n + 1)]


def parallel_tracks(base_latlon, n, spacing_m):
    """The base track and ``n - 1`` parallel copies of it, ``spacing_m`` apart.

    Returns ``n`` lat/lon tracks ((M, 2) arrays, degrees): copy K ``(K - 1) * spacing_m``
    (metres, > 0) to the left of the base, point for point, made in the local frame of
    the base track's first point."""
    robot_names(n)
    if not (isinstance(spacing_m, (int, float)) and math.isfinite(spacing_m)
            and spacing_m > 0):
        raise ValueError(f'spacing_m must be a positive number of metres, got {spacing_m!r}')
    base = np.asarray(base_latlon, dtype=float)
    frame = LocalFrame.from_points(base)
    xy = frame.points_to_local(base)
    out = [base.copy()]
    for k in range(2, n + 1):
        shifted = offset_points(xy, (k - 1) * spacing_m)
        lat, lon = frame.to_geodetic(shifted[:, 0], shifted[:, 1])
        out.append(np.column_stack([lat, lon]))
    return out


def datum_params(names, datum_lat, datum_lon):
    """The parameters that give every robot of ``names`` the one datum.

    A mapping to load at the root: ``{robotK: {node: {datum_lat, datum_lon}}}`` for the
    nodes of :data:`DATUM_NODES`."""
    lat, lon = float(datum_lat), float(datum_lon)
    return {name: {node: {'datum_lat': lat, 'datum_lon': lon} for node in DATUM_NODES}
            for name in names}


def real_time_factor(sim_s, wall_s):
    """Sim seconds per wall second; None when no wall time passed."""
    if wall_s is None or sim_s is None or wall_s <= 0:
        return None
    return sim_s / wall_s


def summary_row(name, summary):
    """One robot's row of the fleet table from its sim_monitor summary.

    ``summary``: the dict sim_monitor publishes, or None when none came. The row: robot,
    finished, reason, time_s, max_m, rms_m."""
    if summary is None:
        return {'robot': name, 'finished': False, 'reason': 'no summary', 'time_s': None,
                'max_m': None, 'rms_m': None}
    c = summary.get('cross_track') or {}
    return {'robot': name, 'finished': bool(summary.get('finished')),
            'reason': summary.get('reason'), 'time_s': summary.get('time_s'),
            'max_m': c.get('max_abs_error_m'), 'rms_m': c.get('rms_error_m')}


def fleet_summary(rows, sim_s, wall_s, speedup):
    """The fleet's summary (YAML-ready).

    Every row, how many finished, and the real-time factor achieved (sim time over wall
    time of the run) against the ``speedup`` asked for."""
    rtf = real_time_factor(sim_s, wall_s)
    maxes = [r['max_m'] for r in rows if r['max_m'] is not None]
    rmses = [r['rms_m'] for r in rows if r['rms_m'] is not None]
    return {
        'robots': len(rows),
        'finished': sum(1 for r in rows if r['finished']),
        'all_finished': all(r['finished'] for r in rows),
        'sim_s': None if sim_s is None else round(float(sim_s), 3),
        'wall_s': None if wall_s is None else round(float(wall_s), 3),
        'speedup': float(speedup),
        'real_time_factor': None if rtf is None else round(rtf, 3),
        'max_m_range': [min(maxes), max(maxes)] if maxes else None,
        'rms_m_range': [min(rmses), max(rmses)] if rmses else None,
        'rows': rows,
    }


def _num(v, fmt):
    return '-' if v is None else format(v, fmt)


def format_fleet(s, title='p2p_nav fleet summary'):
    """Human-readable lines of a :func:`fleet_summary`."""
    lines = [f'==== {title} ====',
             f"{'robot':<9} {'finished':<9} {'time s':>7} {'max m':>7} {'RMS m':>7}  reason"]
    for r in s['rows']:
        lines.append(f"{r['robot']:<9} {'yes' if r['finished'] else 'NO':<9} "
                     f"{_num(r['time_s'], '7.1f')} {_num(r['max_m'], '7.3f')} "
                     f"{_num(r['rms_m'], '7.3f')}  {r['reason']}")
    lines.append(f"finished {s['finished']} of {s['robots']}; sim {_num(s['sim_s'], '.1f')} s "
                 f"in wall {_num(s['wall_s'], '.1f')} s: real-time factor "
                 f"{_num(s['real_time_factor'], '.3f')} (speedup asked {s['speedup']:g})")
    return lines
