"""point_creator's parameters, each with its one code default (ROS-free).

The tracker defaults are p2p_nav_core.control.trajectory's (the authors' values); all equal
config/robot.yaml's point_creator section (a unit test compares them).
"""
from dataclasses import dataclass

from p2p_nav_core.control.trajectory import (DEFAULT_ARRLENGTH, DEFAULT_CORNER_ANGLE_RAD,
                                             DEFAULT_CORNER_SIMPLIFY_M, DEFAULT_D_E_SWITCH,
                                             DEFAULT_D_SWITCH_M, DEFAULT_END_TOLERANCE_M,
                                             DEFAULT_MAX_ADVANCE_PER_CALL, START_AT)
from p2p_nav_core.geo.waypoints import DEFAULT_MAX_GAP_M
from p2p_nav_runtime.params import REQUIRED, ParamError

#: ``~line_offset_m`` bound (m): a nudge corrects a line recorded a little off (an antenna
#: moved, a drifted base); a line metres away is another track (make_track --parallel).
MAX_LINE_OFFSET_M = 2.0

#: The parameters that can be changed while running (dynamic_reconfigure,
#: cfg/PointCreator.cfg): name -> (type, default, lowest, highest, meaning [unit]). The same
#: bounds hold at start-up.
LIVE = {
    'arrlength': (int, DEFAULT_ARRLENGTH, 1, 1000,
                  'window of upcoming points; theta_e aims at its last one [points]'),
    'd_switch': (float, DEFAULT_D_SWITCH_M, 0.01, 10.0,
                 'advance the target when the robot is this close to it [m]'),
    'd_e_switch': (int, DEFAULT_D_E_SWITCH, 1, 100000,
                   '... or when the distance did not change for this many calls [calls]'),
    'line_offset_m': (float, 0.0, -MAX_LINE_OFFSET_M, MAX_LINE_OFFSET_M,
                      'shift the whole line sideways, left positive [m]'),
}


def read_live(params):
    """The live parameters ({name: value}) read with ``params``, within their bounds."""
    out = {}
    for name, (kind, default, lo, hi, _doc) in LIVE.items():
        read = params.integer if kind is int else params.number
        out[name] = read(name, default, lo=lo, hi=hi)
    return out


@dataclass(frozen=True)
class PointCreatorConfig:
    """What point_creator runs with."""

    waypoint_file: str          # the track (lat,lon per line, or a .waypoint file)
    arrlength: int              # window of upcoming points (points)
    d_switch: float             # advance the target this close to it (m)
    d_e_switch: int             # ... or after this many calls without progress (calls)
    d_traject: float            # 0: the file's points; > 0: resampled to this spacing (m)
    max_gap_m: float            # refuse a file with points farther apart (m)
    frame_id: str               # frame of reference_path and target_point
    datum_lat: object           # map origin (deg), None: the first waypoint
    datum_lon: object
    start_at: str               # first | nearest
    line_offset_m: float        # the line shifted this far left (m; live)
    end_tolerance_m: float = DEFAULT_END_TOLERANCE_M    # the end: this far before it (m)
    corner_angle_rad: float = DEFAULT_CORNER_ANGLE_RAD  # a stop-and-turn corner (rad; 0 off)
    corner_simplify_m: float = DEFAULT_CORNER_SIMPLIFY_M    # corner finding tolerance (m)
    max_advance_per_call: int = DEFAULT_MAX_ADVANCE_PER_CALL  # points per call, 0 = no limit
    authors_axes: bool = False  # eq. 1 in the authors' axes (trajectory.authors_axes)


def read_config(params):
    """Read and check the parameters with ``params`` (p2p_nav_runtime.params.Params);
    raises its ParamError naming the parameter. ``~datum_lat``/``~datum_lon``: both or
    neither (then the first waypoint is the datum)."""
    waypoint_file = params.string('waypoint_file', REQUIRED)
    live = read_live(params)
    arrlength, d_switch, d_e_switch = live['arrlength'], live['d_switch'], live['d_e_switch']
    d_traject = params.number('d_traject', 0.0, nonnegative=True)
    max_gap_m = params.number('max_gap_m', DEFAULT_MAX_GAP_M, positive=True)
    frame_id = params.string('frame_id', 'map')
    has_lat = params.raw('datum_lat', None) is not None
    has_lon = params.raw('datum_lon', None) is not None
    if has_lat != has_lon:
        raise ParamError('~datum_lat and ~datum_lon must be set together (or neither: '
                         'the first waypoint is the datum)')
    datum_lat = params.number('datum_lat', REQUIRED) if has_lat else None
    datum_lon = params.number('datum_lon', REQUIRED) if has_lon else None
    end_tolerance_m = params.number('end_tolerance_m', DEFAULT_END_TOLERANCE_M,
                                    nonnegative=True)
    # ~start_at: p2p_nav_core.control.trajectory.START_AT (first, nearest)
    start_at = params.string('start_at', 'first', choices=START_AT, lower=True)
    corner_angle_rad = params.number('corner_angle_rad', DEFAULT_CORNER_ANGLE_RAD, lo=0.0,
                                     hi=3.0)
    corner_simplify_m = params.number('corner_simplify_m', DEFAULT_CORNER_SIMPLIFY_M,
                                      positive=True)
    max_advance_per_call = params.integer('max_advance_per_call',
                                          DEFAULT_MAX_ADVANCE_PER_CALL, lo=0, hi=1000000)
    return PointCreatorConfig(waypoint_file, arrlength, d_switch, d_e_switch, d_traject,
                              max_gap_m, frame_id, datum_lat, datum_lon, start_at,
                              live['line_offset_m'], end_tolerance_m, corner_angle_rad,
                              corner_simplify_m, max_advance_per_call,
                              params.boolean('authors_axes', False))
