"""point_creator's parameters, each with its one code default (ROS-free).

The tracker defaults are p2p_nav_core.control.trajectory's (the authors' values); all equal
config/robot.yaml's point_creator section (a unit test compares them).
"""
from dataclasses import dataclass

from p2p_nav_core.control.trajectory import (DEFAULT_ARRLENGTH, DEFAULT_D_E_SWITCH,
                                             DEFAULT_D_SWITCH_M)
from p2p_nav_core.geo.waypoints import DEFAULT_MAX_GAP_M
from p2p_nav_runtime.params import REQUIRED, ParamError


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


def read_config(params):
    """Read and check the parameters with ``params`` (p2p_nav_runtime.params.Params);
    raises its ParamError naming the parameter. ``~datum_lat``/``~datum_lon``: both or
    neither (then the first waypoint is the datum)."""
    waypoint_file = params.string('waypoint_file', REQUIRED)
    arrlength = params.integer('arrlength', DEFAULT_ARRLENGTH, lo=1)
    d_switch = params.number('d_switch', DEFAULT_D_SWITCH_M, positive=True)
    d_e_switch = params.integer('d_e_switch', DEFAULT_D_E_SWITCH, lo=1)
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
    return PointCreatorConfig(waypoint_file, arrlength, d_switch, d_e_switch, d_traject,
                              max_gap_m, frame_id, datum_lat, datum_lon)
