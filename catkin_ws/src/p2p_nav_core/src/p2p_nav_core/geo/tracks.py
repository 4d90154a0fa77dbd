"""Making tracks: AB lines, GeoJSON / KML / CSV lines, taught runs; resampling; parallel
guidance lines in serpentine order; and the checks that refuse a bad line.

Everything metric happens in a :class:`p2p_nav_core.geo.geodesy.LocalFrame` (east/north
metres) at the first point of the base line, the frame point_creator uses as ``map``.
Lines are (N, 2) arrays of WGS84 lat/lon degrees, latitude first (GeoJSON and KML store
longitude first; they are swapped on reading and writing).

The output file is the authors' waypoint format, ``lat lon`` per line; with several
parallel lines each line is introduced by a ``# line K`` comment, and the straight connector
to the next one by ``# turn K`` (the loader skips
comments, point_creator follows the whole file as one serpentine track).
"""
import csv
import json
import math
import os
import xml.etree.ElementTree as ET

import numpy as np
import shapely
from shapely.geometry import LineString
from shapely.strtree import STRtree

from p2p_nav_core.geo.geodesy import GeodesyError, LocalFrame, check_latlon
from p2p_nav_core.geo.polyline import chord_directions, drop_repeats, resample
from p2p_nav_core.geo.waypoints import (LINE_END, WaypointError, format_waypoints,
                                        load_waypoints, parse_waypoints)

DEFAULT_SPACING_M = 0.02          # the spacing of the authors' tracks (d_traject)
DEFAULT_TEACH_STEP_M = 0.2        # thinning of a taught run before resampling
MIN_LENGTH_M = 0.01               # shorter than this is a "zero-length" line


class TrackError(ValueError):
    """A line that cannot become a track; ``str()`` says which input and why."""


# ----------------------------------------------------------------------------- checks

def check_points(latlon, what='line'):
    """(N, 2) float array of valid lat/lon, or :class:`TrackError` naming the bad point.

    ``latlon``: N >= 2 (lat, lon) points in degrees; ``what`` names the input in errors.
    """
    try:
        pts = np.asarray(latlon, dtype=float)
    except (TypeError, ValueError):
        raise TrackError(f'{what}: coordinates must be numbers') from None
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise TrackError(f'{what}: expected a list of (lat, lon) points, got shape {pts.shape}')
    if len(pts) < 2:
        raise TrackError(f'{what}: {len(pts)} point(s); a line needs at least two')
    # as floats: check_latlon's check of a pair of floats, without numpy, is the fast one
    for i, (lat, lon) in enumerate(pts.tolist()):
        try:
            check_latlon(lat, lon, f'{what}: point {i + 1} ({lat}, {lon})')
        except GeodesyError as e:
            raise TrackError(str(e)) from None
        if lat == 0.0 and lon == 0.0:
            raise TrackError(f'{what}: point {i + 1} is (0, 0), not a real position')
    if abs(pts[0, 0]) > 89.0:
        raise TrackError(f'{what}: too close to a pole for a local east/north frame')
    return pts


def segments_cross(xy):
    """Index pair (i, j) of the first two segments that cross, touch or overlap, or None.

    j >= i + 2, or j = i + 1 when the line folds straight back on itself. A closed loop (the
    last point on the first) is a crossing too: the robot would not know where the track
    ends.

    ``xy``: (N, 2) metres. shapely's ``is_simple`` (GEOS, O(n log n): 0.3 ms for 6,000
    segments, where a pairwise test took 0.9 s) decides; only a line that is not simple is
    searched for the pair, with an STRtree of its segments, to name it.
    """
    p = np.asarray(xy, dtype=float)
    if len(p) < 3:
        return None
    closed = bool(np.all(p[-1] == p[0]))
    if not closed and LineString(p).is_simple:
        return None
    segs = shapely.linestrings(np.stack([p[:-1], p[1:]], axis=1))
    i, j = STRtree(segs).query(segs, predicate='intersects')
    later = j >= i + 2
    nxt = np.nonzero(j == i + 1)[0]
    if len(nxt):            # neighbours share a point; they only count when they overlap
        folds = shapely.length(shapely.intersection(segs[i[nxt]], segs[j[nxt]])) > 0.0
        later[nxt[folds]] = True
    if not later.any():
        return None
    order = np.lexsort((j[later], i[later]))
    return int(i[later][order[0]]), int(j[later][order[0]])


def check_line_xy(xy, what='line'):
    """Refuse a metric polyline that is zero-length or crosses itself.

    ``xy``: (N, 2) metres. Returns it without repeated points (closer than 1e-6 m); raises
    :class:`TrackError`, naming ``what``, for a line shorter than :data:`MIN_LENGTH_M` or
    one that crosses itself (:func:`segments_cross`).
    """
    pts = drop_repeats(xy, tol_m=1e-6)
    if len(pts) < 2:
        raise TrackError(f'{what}: zero-length line (all points are the same position)')
    length = float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))
    if length < MIN_LENGTH_M:
        raise TrackError(f'{what}: zero-length line ({length * 1000:.1f} mm long)')
    hit = segments_cross(pts)
    if hit is not None:
        i, j = hit
        raise TrackError(f'{what}: the line crosses itself (segment {i + 1} and segment '
                         f'{j + 1}, near x={pts[j, 0]:.2f} m, y={pts[j, 1]:.2f} m east/north '
                         'of its first point); a track must not cross or retrace itself')
    return pts


# ----------------------------------------------------------------------------- sources

def ab_line(lat_a, lon_a, lat_b, lon_b, extend_m=0.0):
    """The straight line from A to B, extended ``extend_m`` metres past B.

    ``lat_a``, ``lon_a``, ``lat_b``, ``lon_b``: A and B (degrees). The line is extended in
    the local frame at A. Returns the two end points as a (2, 2) lat/lon array.
    """
    pts = check_points([[lat_a, lon_a], [lat_b, lon_b]], 'AB line')
    if not math.isfinite(extend_m) or extend_m < 0:
        raise TrackError(f'AB line: the extension past B must be >= 0 m, got {extend_m}')
    frame = LocalFrame(lat_a, lon_a)
    bx, by = frame.to_local(pts[1, 0], pts[1, 1])
    length = math.hypot(bx, by)
    if length < MIN_LENGTH_M:
        raise TrackError(f'AB line: A and B are the same point ({length * 1000:.1f} mm apart)')
    f = (length + extend_m) / length
    lat, lon = frame.to_geodetic(bx * f, by * f)
    return np.array([[pts[0, 0], pts[0, 1]], [lat, lon]])


def geojson_geometries(text, where):
    """The geometries of GeoJSON text.

    Those of a FeatureCollection's features, a Feature's, or the geometry itself; ``where``
    names the input in errors (invalid JSON, not an object)."""
    try:
        obj = json.loads(text)
    except json.JSONDecodeError as e:
        raise TrackError(f'{where}: not valid JSON ({e.msg}, line {e.lineno})') from None
    if not isinstance(obj, dict):
        raise TrackError(f'{where}: not a GeoJSON object')
    if obj.get('type') == 'FeatureCollection':
        geoms = [f.get('geometry') for f in obj.get('features') or [] if isinstance(f, dict)]
    elif obj.get('type') == 'Feature':
        geoms = [obj.get('geometry')]
    else:
        geoms = [obj]
    return [g for g in geoms if g is not None]


def geojson_coordinates(geoms, kind, where):
    """The coordinate arrays of every ``kind`` geometry among ``geoms``.

    ``kind``: ``LineString`` or ``Polygon``; the members of its ``Multi`` form and those
    inside GeometryCollections count too; other geometry types are skipped, a value that is
    no geometry raises TrackError."""
    out = []
    for geom in geoms:
        if not isinstance(geom, dict) or 'type' not in geom:
            raise TrackError(f'{where}: not a GeoJSON geometry')
        t = geom['type']
        if t == kind:
            out.append(geom.get('coordinates') or [])
        elif t == 'Multi' + kind:
            out += list(geom.get('coordinates') or [])
        elif t == 'GeometryCollection':
            out += geojson_coordinates(geom.get('geometries') or [], kind, where)
    return out


def _lonlat_to_latlon(coords, where):
    try:
        a = np.asarray([[float(c[0]), float(c[1])] for c in coords], dtype=float)
    except (TypeError, ValueError, IndexError):
        raise TrackError(f'{where}: coordinates must be [lon, lat] number pairs') from None
    if len(a) == 0:
        return np.zeros((0, 2))
    return a[:, ::-1]


def _pick(lines, where, index, kind):
    if not lines:
        raise TrackError(f'{where}: no {kind} in the file')
    if index is None:
        if len(lines) > 1:
            raise TrackError(f'{where}: {len(lines)} {kind}s in the file; choose one with '
                             f'--feature 1..{len(lines)}')
        index = 1
    if not 1 <= index <= len(lines):
        raise TrackError(f'{where}: --feature {index} but the file has {len(lines)} {kind}s')
    return lines[index - 1]


def parse_geojson(text, where='<geojson>', index=None):
    """The lat/lon line of GeoJSON text: a geometry, a Feature or a FeatureCollection.

    The lines are those of its LineString, MultiLineString and GeometryCollection
    geometries (``index``: which line, 1-based, when there are several); ``where`` names
    the input in errors.
    """
    lines = geojson_coordinates(geojson_geometries(text, where), 'LineString', where)
    coords = _pick(lines, where, index, 'LineString')
    return check_points(_lonlat_to_latlon(coords or [], where), where)


def read_geojson(path, index=None):
    """The lat/lon line of a GeoJSON file (``index`` as in :func:`parse_geojson`)."""
    return parse_geojson(_read_text(path), os.fspath(path), index)


def geojson_text(lines, properties=None):
    """GeoJSON text of lat/lon lines: one line -> a Feature, several -> a FeatureCollection.

    With several lines each feature has the property ``line`` = K (1-based, in serpentine
    order); ``properties`` are copied into every feature.
    """
    feats = []
    for k, line in enumerate(lines, start=1):
        props = dict(properties or {})
        if len(lines) > 1:
            props['line'] = k
        coords = [[float(lon), float(lat)] for lat, lon in np.asarray(line, dtype=float)]
        feats.append({'type': 'Feature', 'properties': props,
                      'geometry': {'type': 'LineString', 'coordinates': coords}})
    obj = feats[0] if len(feats) == 1 else {'type': 'FeatureCollection', 'features': feats}
    return json.dumps(obj, indent=1) + '\n'


def parse_kml(text, where='<kml>', index=None):
    """The lat/lon line of a KML ``<LineString>`` (``index`` as in :func:`parse_geojson`)."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as e:
        raise TrackError(f'{where}: not valid KML/XML ({e})') from None
    lines = []
    for el in root.iter():
        if el.tag.rsplit('}', 1)[-1] != 'LineString':
            continue
        coords = [c for c in el.iter() if c.tag.rsplit('}', 1)[-1] == 'coordinates']
        if not coords or not (coords[0].text or '').strip():
            raise TrackError(f'{where}: a LineString without coordinates')
        tuples = [t.split(',') for t in coords[0].text.split()]
        lines.append(tuples)
    coords = _pick(lines, where, index, 'LineString')
    return check_points(_lonlat_to_latlon(coords, where), where)


def read_kml(path, index=None):
    """The lat/lon line of a KML file (``index`` as in :func:`parse_geojson`)."""
    return parse_kml(_read_text(path), os.fspath(path), index)


_LAT_NAMES = ('lat', 'latitude', 'y_lat')
_LON_NAMES = ('lon', 'lng', 'long', 'longitude', 'x_lon')


def _csv_fields(line, delimiter):
    """The fields of one CSV line (quotes as csv reads them; runs of spaces are one)."""
    fields = next(csv.reader([line], delimiter=delimiter, skipinitialspace=True), [])
    return [f.strip() for f in fields if f.strip() or delimiter != ' ']


def _delimiter(header):
    """The first comma, semicolon or tab of the header outside quotes and before a ``#``
    comment; else spaces."""
    quoted = False
    for c in header:
        if c == '"':
            quoted = not quoted
        elif not quoted and c == '#':
            break
        elif not quoted and c in ',;\t':
            return c
    return ' '


def _coordinate(field):
    """A lat/lon field as a float: the number, or the number before a ``#`` comment."""
    try:
        return float(field)
    except ValueError:
        return float(field.split('#', 1)[0])


def parse_csv(text, where='<csv>'):
    """The lat/lon line of CSV text: ``lat,lon`` rows, or columns named by a header.

    Rows without a header are read as the waypoint loader reads them (any of its formats);
    a header names the columns (lat/latitude/y_lat and lon/lng/long/longitude/x_lon, any
    order), separated by commas, semicolons, tabs or spaces (the first of them in the header
    outside quotes). A line that starts with ``#`` is a comment, and so is what follows a
    ``#`` after a row's coordinates (a ``#`` in another field, a name, is kept); blank lines
    are skipped. ``where`` names the input in errors, with the file's own line numbers.
    """
    text = text.lstrip('\ufeff')
    rows = [(n, line) for n, line in enumerate(LINE_END.split(text), start=1)
            if line.split('#', 1)[0].strip()]
    if not rows:
        raise TrackError(f'{where}: empty file: no points')
    first_line, first = rows[0]
    try:
        [float(x) for x in first.split('#', 1)[0].replace(';', ',').replace('\t', ',')
         .replace(' ', ',').split(',') if x]
        header = False
    except ValueError:
        header = True
    if not header:
        try:
            return check_points(parse_waypoints(text, where, max_gap_m=None).latlon, where)
        except WaypointError as e:
            raise TrackError(str(e)) from None
    delimiter = _delimiter(first)
    names = [h.split('#', 1)[0].strip().lower() for h in _csv_fields(first, delimiter)]
    try:
        ilat = next(i for i, h in enumerate(names) if h in _LAT_NAMES)
        ilon = next(i for i, h in enumerate(names) if h in _LON_NAMES)
    except StopIteration:
        raise TrackError(f'{where}:{first_line}: the header {names} names no lat/latitude '
                         'and lon/longitude column') from None
    pts = []
    for lineno, line in rows[1:]:
        row = _csv_fields(line, delimiter)
        try:
            pts.append((_coordinate(row[ilat]), _coordinate(row[ilon])))
        except (ValueError, IndexError):
            raise TrackError(f'{where}:{lineno}: no number in the lat/lon columns '
                             f'({names[ilat]}, {names[ilon]}): {row}') from None
    if not pts:
        raise TrackError(f'{where}: a header and no points')
    return check_points(np.array(pts, dtype=float).reshape(-1, 2), where)


def _read_text(path):
    try:
        with open(path, 'rb') as f:
            data = f.read()
    except OSError as e:
        raise TrackError(f'{path}: cannot read: {e.strerror}') from None
    try:
        return data.decode('utf-8-sig')
    except UnicodeDecodeError:
        raise TrackError(f'{path}: not UTF-8 text (a binary file?)') from None


def read_track(path, index=None):
    """A lat/lon line from a file, read as its extension says.

    GeoJSON (``.geojson``, ``.json``), KML (``.kml``; a ``.kmz`` is refused), or a CSV /
    waypoint file (anything else). Multi-line waypoint files (``# line K``) are read as one
    polyline, as point_creator reads them. ``index`` as in :func:`parse_geojson`.
    """
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower()
    if ext in ('.geojson', '.json'):
        return read_geojson(path, index)
    if ext == '.kml':
        return read_kml(path, index)
    if ext == '.kmz':
        raise TrackError(f'{path}: KMZ is zipped KML; unzip it and give the doc.kml')
    if ext in ('.csv', '.txt'):
        return parse_csv(_read_text(path), path)
    try:
        return check_points(load_waypoints(path).latlon, path)
    except WaypointError as e:
        raise TrackError(str(e)) from None


def teach_line(latlon, min_step_m=DEFAULT_TEACH_STEP_M, what='taught run'):
    """Thin a driven run (lat/lon degrees) to a line, one position per ``min_step_m``.

    A position is kept only when it is ``min_step_m`` from the last kept one (GPS noise
    while standing still would otherwise zig-zag), and the last position is kept unless it
    lies within half a step of the last kept one (GPS noise around where the robot stopped).
    """
    pts = check_points(latlon, what)
    if not min_step_m > 0:
        raise TrackError(f'{what}: the teach step must be > 0 m, got {min_step_m}')
    frame = LocalFrame.from_points(pts)
    xy = frame.points_to_local(pts)
    keep = [0]
    for i in range(1, len(xy)):
        if math.hypot(*(xy[i] - xy[keep[-1]])) >= min_step_m:
            keep.append(i)
    # the end: where the robot stopped, unless that is GPS noise around the last kept point
    if keep[-1] != len(xy) - 1 and math.hypot(*(xy[-1] - xy[keep[-1]])) >= 0.5 * min_step_m:
        keep.append(len(xy) - 1)
    if len(keep) < 2:
        raise TrackError(f'{what}: the robot moved less than {min_step_m} m: zero-length line')
    return pts[keep]


def antenna_to_base(latlon, antenna_x_m, antenna_y_m, what='taught run'):
    """A taught line of antenna positions moved to the turning centre under them.

    The robot drives a taught line forwards, so its heading at each point is the line's
    own direction there (over a chord: p2p_nav_core.geo.polyline.chord_directions), and
    the centre is antenna - R(heading) (``antenna_x_m`` forward, ``antenna_y_m`` left). A
    track is followed by the centre (odometry_source fuses the antenna offset), so a line
    taught at the antenna would be repeated ``antenna_y_m`` to the side. Degrees in, out.
    """
    pts = check_points(latlon, what)
    if antenna_x_m == 0.0 and antenna_y_m == 0.0:
        return pts
    frame = LocalFrame.from_points(pts)
    xy = frame.points_to_local(pts)
    try:
        _back, ahead = chord_directions(xy)
    except ValueError as e:
        raise TrackError(f'{what}: {e}') from None
    c, s_ = ahead[:, 0], ahead[:, 1]
    lat, lon = frame.to_geodetic(xy[:, 0] - (antenna_x_m * c - antenna_y_m * s_),
                                 xy[:, 1] - (antenna_x_m * s_ + antenna_y_m * c))
    return np.column_stack([lat, lon])


# ----------------------------------------------------------------------------- building

def offset_line(xy, distance_m):
    """The polyline ``xy`` offset ``distance_m`` to its LEFT (negative: to its right).

    ``xy``: (N, 2) m; ``distance_m``: m. The offset line runs in the direction of ``xy``:
    shapely's ``offset_curve`` with mitred joins, which also cuts the loops an offset makes
    on the inside of a bend tighter than the offset (1.7 ms for the slinger track, against
    114 ms hand-written, the same line). Vertices sharper than a mitre of 5 times the
    offset are bevelled.
    """
    g = LineString(drop_repeats(xy, tol_m=1e-6)).offset_curve(distance_m, join_style='mitre',
                                                              mitre_limit=5.0)
    if g.is_empty or g.geom_type != 'LineString':
        raise TrackError(f'the line offset by {distance_m:g} m falls apart into '
                         f'{len(getattr(g, "geoms", []))} pieces (bends too tight for it)')
    return np.asarray(g.coords)


def build_lines(latlon, spacing_m=DEFAULT_SPACING_M, parallel=1, width_m=None,
                side='right', what='line'):
    """The output lines (lat/lon arrays, in the order to drive them).

    ``latlon``: the base line, (N, 2) degrees. ``spacing_m``: resample each line to this
    spacing (0: keep the points as given).
    ``parallel`` > 1: that many lines ``width_m`` apart, offset to ``side`` (right/left of
    the base line's direction), every second one reversed (serpentine order).
    """
    pts = check_points(latlon, what)
    if not (isinstance(spacing_m, (int, float)) and math.isfinite(spacing_m)
            and spacing_m >= 0):
        raise TrackError(f'--spacing must be a number >= 0 m, got {spacing_m}')
    if int(parallel) != parallel or parallel < 1:
        raise TrackError(f'--parallel must be a whole number >= 1, got {parallel}')
    parallel = int(parallel)
    if parallel > 1:
        if width_m is None or not math.isfinite(width_m) or width_m <= 0:
            raise TrackError(f'--parallel {parallel} needs --width > 0 m (got {width_m})')
    if side not in ('left', 'right'):
        raise TrackError(f'--side must be left or right, got {side!r}')
    frame = LocalFrame.from_points(pts)
    local = frame.points_to_local(pts)
    base = check_line_xy(local, what)
    # the given points themselves (not through the frame and back) when nothing changes
    step = np.concatenate([[np.inf], np.hypot(*np.diff(local, axis=0).T)])
    given = pts[step > 1e-6]
    sign = 1.0 if side == 'left' else -1.0
    lines = []
    for k in range(parallel):
        xy = base
        if k:
            xy = offset_line(base, sign * k * width_m)
            check_line_xy(xy, f'{what}, parallel line {k + 1}')
        if k == 0 and spacing_m == 0:
            lines.append(given)
            continue
        if spacing_m > 0:
            xy = resample(xy, spacing_m)
            # a length a rounding error over a whole number of spacings leaves a last
            # interval of nanometres: drop the point before it, keep the exact end
            if len(xy) > 2 and math.hypot(*(xy[-1] - xy[-2])) < 1e-6:
                xy = np.delete(xy, -2, axis=0)
        if k % 2 == 1:
            xy = xy[::-1]
        lat, lon = frame.to_geodetic(xy[:, 0], xy[:, 1])
        lines.append(np.column_stack([lat, lon]))
    return lines


def connectors(lines, spacing_m=DEFAULT_SPACING_M):
    """The straight connectors between consecutive lines (lat/lon), their ends excluded.

    Connector K runs from the end of line K to the start of line K+1, resampled at
    ``spacing_m`` in the local frame at line 1's first point; only its interior points
    (the ends are the lines'). The robot drives it with a turn in place at each end: two
    90 degree pivots per U-turn of serpentine lines. ``spacing_m`` 0: no points (the bare
    jump, the points kept as given). A list of (M, 2) arrays, M may be 0.
    """
    out = []
    if len(lines) < 2:
        return out
    frame = LocalFrame.from_points(lines[0])
    for a, b in zip(lines[:-1], lines[1:]):
        ends = frame.points_to_local(np.array([a[-1], b[0]]))
        if spacing_m == 0 or math.hypot(*(ends[1] - ends[0])) < 1e-6:
            out.append(np.zeros((0, 2)))
            continue
        xy = resample(ends, spacing_m)[1:-1]
        if len(xy) and math.hypot(*(ends[1] - xy[-1])) < 1e-6:
            xy = xy[:-1]
        lat, lon = frame.to_geodetic(xy[:, 0], xy[:, 1])
        out.append(np.column_stack([lat, lon]).reshape(-1, 2))
    return out


def format_track(lines, turns=None):
    """Waypoint-file text: ``lat lon`` per line; ``# line K`` before each of several lines.

    ``turns``: the connector points after line K (:func:`connectors`), written under
    ``# turn K`` when there are any, so the file says what the robot will drive.
    """
    if len(lines) == 1:
        return format_waypoints(lines[0])
    out = []
    for k, line in enumerate(lines, start=1):
        out.append(f'# line {k}\n' + format_waypoints(line))
        if turns is not None and k <= len(turns) and len(turns[k - 1]):
            out.append(f'# turn {k}\n' + format_waypoints(turns[k - 1]))
    return ''.join(out)


def save_track(path, lines, fmt='auto', turns=None):
    """Write lat/lon lines as a waypoint file or as GeoJSON; returns the text written.

    GeoJSON for ``.geojson``/``.json`` (or ``fmt='geojson'``), else a waypoint file (with
    the ``turns`` connectors of :func:`format_track`). A waypoint file is read back with
    the loader point_creator uses first, so a file it would refuse (e.g. points further
    apart than its gap limit) is never written.
    """
    path = os.fspath(path)
    if fmt == 'auto':
        fmt = 'geojson' if os.path.splitext(path)[1].lower() in ('.geojson', '.json') \
            else 'waypoints'
    if fmt == 'geojson':
        text = geojson_text(lines)
    elif fmt == 'waypoints':
        text = format_track(lines, turns)
        try:
            parse_waypoints(text, path)
        except WaypointError as e:
            raise TrackError(f'the track would not load in point_creator: {e.reason} '
                             '(use a smaller --spacing)') from None
    else:
        raise TrackError(f'unknown output format {fmt!r} (waypoints or geojson)')
    write_track_text(path, text)
    return text


def write_track_text(path, text):
    """Write a track's ``text`` to ``path``.

    Raises TrackError naming the path when it cannot (a missing folder, no permission, a
    full disk), not OSError's traceback."""
    try:
        with open(path, 'w', encoding='ascii') as f:
            f.write(text)
    except OSError as e:
        raise TrackError(f'{path}: cannot write: {e.strerror or e}') from None
