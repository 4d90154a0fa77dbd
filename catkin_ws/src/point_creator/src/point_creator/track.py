"""ROS-free helpers of the point_creator node: waypoint file -> map-frame points."""
from dataclasses import dataclass
import math

import numpy as np

from p2p_nav_core.control.trajectory import DEFAULT_CORNER_SIMPLIFY_M, find_corners
from p2p_nav_core.geo.field import inner_field, parse_field_header, track_sections
from p2p_nav_core.geo.geodesy import LocalFrame
from p2p_nav_core.geo.polyline import resample
from p2p_nav_core.geo.waypoints import DEFAULT_MAX_GAP_M, load_waypoints, parse_waypoints


@dataclass(frozen=True)
class MapTrack:
    """A waypoint file in the ``map`` frame."""

    frame: LocalFrame           # the datum used (publish it on map_datum)
    points_xy: np.ndarray       # (N, 2) metres east / north of the datum
    source: str                 # the file it came from
    n_file_points: int          # points in the file (before resampling)


def load_map_track(path, datum_lat=None, datum_lon=None, d_traject=0.0,
                   max_gap_m=DEFAULT_MAX_GAP_M, corner_angle_rad=0.0,
                   corner_simplify_m=DEFAULT_CORNER_SIMPLIFY_M):
    """Load ``path`` (raises WaypointError), convert to the map frame, optionally resample.

    The datum is (datum_lat, datum_lon) when both are given, else the file's first point.
    ``d_traject`` > 0 resamples the track to that spacing (m); 0 keeps the file's points.
    With ``corner_angle_rad`` > 0 the corners of the file's track
    (:func:`~p2p_nav_core.control.trajectory.find_corners` with ``corner_simplify_m``) stay
    points of the resampled track: resampled through, a 90 deg corner would become two
    45 deg bends, which the corner rule misses, and the robot would cut it.
    """
    if (datum_lat is None) != (datum_lon is None):
        raise ValueError('datum_lat and datum_lon must be given together (or neither)')
    if not (math.isfinite(d_traject) and d_traject >= 0.0):
        raise ValueError(f'd_traject must be a finite number >= 0 (m), got {d_traject}')
    track = load_waypoints(path, max_gap_m=max_gap_m)
    if datum_lat is None:
        frame = LocalFrame(*track.first)
    else:
        frame = LocalFrame(datum_lat, datum_lon)
    xy = frame.points_to_local(track.latlon)
    if d_traject > 0.0:
        keep = ()
        if corner_angle_rad > 0.0 and len(xy) >= 3:
            keep = [c.index for c in find_corners(xy, corner_angle_rad, corner_simplify_m)]
        xy = resample(xy, d_traject, keep)
    return MapTrack(frame, xy, track.source, len(track))


def path_yaws(points_xy):
    """Heading (rad, ENU) of each point: towards the next point; the last point keeps the
    heading of the last segment. A zero-length step keeps the previous heading (0 first)."""
    pts = np.asarray(points_xy, dtype=float)
    yaws = np.zeros(len(pts))
    prev = 0.0
    for i in range(len(pts) - 1):
        dx, dy = pts[i + 1] - pts[i]
        if dx != 0.0 or dy != 0.0:
            prev = math.atan2(dy, dx)
        yaws[i] = prev
    if len(pts) > 1:
        yaws[-1] = yaws[-2]
    return yaws


def field_drawing(text, frame):
    """What rviz draws of a field track (make_track --field), in the map frame.

    ``text``: the track file; ``frame``: the map's LocalFrame. Returns a list of (kind,
    (N, 2) array): 'field' (the boundary, closed), 'inner' (the inner field: the swaths'
    area, inside the headland) and one 'turn' per ``# turn K`` section, from the file's own
    points (the sections count those, before any resampling); [] for a track without a
    ``# field`` header. A header that cannot be drawn raises ValueError (TrackError)
    naming it.
    """
    boundary, headland_m, _width = parse_field_header(text)
    if boundary is None:
        return []
    bx, by = frame.to_local(boundary[:, 0], boundary[:, 1])
    ring = np.column_stack([bx, by])
    out = [('field', np.vstack([ring, ring[:1]]))]
    if headland_m is not None:
        inner = inner_field(ring, float(headland_m))
        out.append(('inner', np.asarray(inner.exterior.coords)))
    latlon = parse_waypoints(text).latlon
    px, py = frame.to_local(latlon[:, 0], latlon[:, 1])
    points_xy = np.column_stack([px, py])
    for sec in track_sections(text):
        if sec.kind == 'turn' and sec.stop <= len(points_xy):
            # the turn joins the swaths: from the swath's last point to the next one's first
            lo, hi = max(sec.start - 1, 0), min(sec.stop + 1, len(points_xy))
            out.append(('turn', points_xy[lo:hi]))
    return out
