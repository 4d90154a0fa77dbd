"""Whole fields: a boundary, a headland, swaths in boustrophedon order, headland turns.

The ideas come from Fields2Cover (Mier, Valente, de Bruin, "Fields2Cover: an open-source
coverage path planning library for unmanned agricultural vehicles", IEEE RA-L 2023), none
of its code (its build downloads or-tools; it does not install here):

* headland generation: the inner field is the boundary buffered inwards by the headland
  width (mitred joins, so a rectangle stays a rectangle);
* swath generation: parallel centre lines W apart at a swath angle, clipped to the inner
  field; the angle may be chosen by a cost, here the number of swaths (each swath but the
  last ends in a turn, and turns are what costs time);
* route planning: boustrophedon (serpentine) order, every second swath reversed; a
  concave field that splits a line is cut into blocks of swaths (a simple boustrophedon
  cell decomposition) and the blocks are visited greedily, nearest first;
* turn types: a pivot (the skid-steer robot turns in place at the corners of a straight
  headland connector), a semicircle of radius W/2, or a bulb (omega) turn of the minimum
  turning radius when W is narrower than twice it (the Dubins-path turn family).

Everything metric is in a :class:`p2p_nav_core.geo.geodesy.LocalFrame` at the first
corner of the boundary (x east, y north, metres). shapely 2 does all polygon work.

The track file is the authors' ``lat lon`` per line, with comments point_creator skips::

    # field <lat> <lon>; <lat> <lon>; ...     (the outer boundary corners)
    # headland_m H width_m W
    # swath 1
    <points>
    # turn 1
    <points>
    # swath 2
    ...

:func:`parse_field_header` and :func:`track_sections` read them back (evaluator, rviz).
"""
from dataclasses import dataclass
import math
import os
import re
import xml.etree.ElementTree as ET

import numpy as np
import shapely
from shapely.geometry import LineString, MultiPolygon, Point, Polygon
from shapely.ops import substring

from p2p_nav_core.geo.geodesy import LocalFrame
from p2p_nav_core.geo.polyline import Polyline, drop_repeats, resample
from p2p_nav_core.geo.tracks import (DEFAULT_SPACING_M, MIN_LENGTH_M, TrackError, _lonlat_to_latlon,
                                     _read_text, check_points, geojson_coordinates,
                                     geojson_geometries, write_track_text)
from p2p_nav_core.geo.waypoints import LINE_END, WaypointError, format_waypoints, parse_waypoints

DEFAULT_MIN_TURN_RADIUS_M = 0.7   # the tightest arc the robot drives (arc turns): above
# the ~0.65 m below which point_creator's corner finding (Douglas-Peucker at 5 cm, 45 deg)
# cuts an arc into stop-and-turn corners
DEFAULT_SETTLE_M = 1.0            # cross-track statistics start this far into a swath
SLIVER_WIDTH_M = 0.01             # an unworked area narrower than this is no gap (m)
TURN_TYPES = ('pivot', 'arc')
_INSIDE_TOL_M = 1e-6              # a turn point this close outside the boundary is on it
_SECTION = re.compile(r'^#\s*(swath|turn|line)\s+(\d+)\s*$')


# ----------------------------------------------------------------------------- boundary

def _one_polygon(polys, where):
    if not polys:
        raise TrackError(f'{where}: no Polygon in the file (a field boundary is a Polygon)')
    if len(polys) > 1:
        raise TrackError(f'{where}: {len(polys)} polygons in the file; a field is one polygon')
    return polys[0]


def parse_geojson_boundary(text, where='<geojson>'):
    """The outer ring (lat/lon corners) of the one Polygon of GeoJSON text.

    A geometry, a Feature or a FeatureCollection; holes are refused (drive around an
    obstacle by splitting the field), as are several polygons. ``where`` names the input.
    """
    polys = geojson_coordinates(geojson_geometries(text, where), 'Polygon', where)
    rings = _one_polygon(polys, where)
    if not rings:
        raise TrackError(f'{where}: a Polygon without coordinates')
    if len(rings) > 1:
        raise TrackError(f'{where}: the polygon has {len(rings) - 1} hole(s); holes are not '
                         'supported (split the field around the obstacle)')
    return _lonlat_to_latlon(rings[0], where)


def parse_kml_boundary(text, where='<kml>'):
    """The outer ring (lat/lon corners) of the one KML ``<Polygon>``."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as e:
        raise TrackError(f'{where}: not valid KML/XML ({e})') from None
    polys = []
    for el in root.iter():
        if el.tag.rsplit('}', 1)[-1] != 'Polygon':
            continue
        outer = [c for c in el.iter() if c.tag.rsplit('}', 1)[-1] == 'outerBoundaryIs']
        inner = [c for c in el.iter() if c.tag.rsplit('}', 1)[-1] == 'innerBoundaryIs']
        if inner:
            raise TrackError(f'{where}: the polygon has holes; holes are not supported')
        coords = [c for o in outer for c in o.iter()
                  if c.tag.rsplit('}', 1)[-1] == 'coordinates']
        if not coords or not (coords[0].text or '').strip():
            raise TrackError(f'{where}: a Polygon without outer boundary coordinates')
        polys.append([t.split(',') for t in coords[0].text.split()])
    return _lonlat_to_latlon(_one_polygon(polys, where), where)


def parse_corners(text, where='<corners>'):
    """Lat/lon corners from ``lat,lon`` (or ``lat lon``) lines; ``#`` comments skipped."""
    try:
        return parse_waypoints(text, where, max_gap_m=None).latlon
    except WaypointError as e:
        raise TrackError(str(e)) from None


def read_boundary(source):
    """The lat/lon corners of a field boundary, (N, 2) degrees, checked.

    ``source``: a path (``.geojson``/``.json`` GeoJSON, ``.kml`` KML, anything else a
    text file of ``lat,lon`` corners), or a list of ``LAT,LON`` strings (corners given on
    the command line), or a single string of them separated by white space. A closing
    corner equal to the first is dropped. See :func:`check_boundary` for the checks.
    """
    if isinstance(source, (list, tuple)) or (isinstance(source, str) and ',' in source
                                             and not os.path.exists(source)):
        tokens = source.split() if isinstance(source, str) else list(source)
        latlon = parse_corners('\n'.join(tokens), 'corners on the command line')
        return check_boundary(latlon, 'corners on the command line')
    path = os.fspath(source)
    ext = os.path.splitext(path)[1].lower()
    text = _read_text(path)
    if ext in ('.geojson', '.json'):
        latlon = parse_geojson_boundary(text, path)
    elif ext == '.kml':
        latlon = parse_kml_boundary(text, path)
    else:
        latlon = parse_corners(text, path)
    return check_boundary(latlon, path)


def check_boundary(latlon, what='field boundary'):
    """Checked corners of a boundary: valid lat/lon, >= 3 distinct corners, a simple polygon.

    The ring is not closed in the result (a last corner equal to the first is dropped).
    Raises :class:`TrackError` naming ``what``: fewer than 3 corners, a zero-area or a
    self-intersecting polygon.
    """
    pts = np.asarray(latlon, dtype=float)
    if pts.ndim == 2 and len(pts) >= 2 and np.all(pts[-1] == pts[0]):
        pts = pts[:-1]
    if pts.ndim != 2 or len(pts) < 3:
        raise TrackError(f'{what}: {len(pts)} corner(s); a field needs at least 3')
    pts = check_points(pts, what)
    frame = LocalFrame.from_points(pts)
    xy = drop_repeats(frame.points_to_local(pts), tol_m=1e-6)
    if len(xy) < 3:
        raise TrackError(f'{what}: fewer than 3 distinct corners')
    poly = Polygon(xy)
    if not poly.is_valid:
        reason = shapely.is_valid_reason(poly)
        raise TrackError(f'{what}: the polygon is not simple ({reason}, metres east/north of '
                         'the first corner); the edges must not cross')
    if poly.area < 1e-6:
        raise TrackError(f'{what}: the polygon has no area (all corners on a line)')
    return pts


# ----------------------------------------------------------------------------- field

@dataclass(frozen=True)
class Field:
    """A field in its local frame: the outer boundary, the headland and the inner field.

    ``boundary_latlon``: (N, 2) corners (degrees, ring not closed); ``frame``: the
    LocalFrame at the first corner; ``outer``/``inner``: shapely Polygons (metres);
    ``headland_m``, ``width_m``: the headland and the swath (implement) width.
    """

    boundary_latlon: np.ndarray
    frame: LocalFrame
    outer: Polygon
    inner: Polygon
    headland_m: float
    width_m: float

    @property
    def boundary_xy(self):
        """(N, 2) corners of the outer boundary in metres (ring not closed)."""
        return np.asarray(self.outer.exterior.coords)[:-1]


def inner_field(boundary_xy, headland_m, what='field'):
    """The inner field: the polygon ``boundary_xy`` (metres) buffered by -``headland_m``.

    Mitred joins keep corners square. Raises :class:`TrackError` when nothing is left or
    the headland splits the field into several parts (each would be its own field).
    """
    if not (math.isfinite(headland_m) and headland_m >= 0):
        raise TrackError(f'{what}: the headland must be >= 0 m, got {headland_m}')
    outer = Polygon(boundary_xy)
    inner = outer.buffer(-headland_m, join_style='mitre') if headland_m > 0 else outer
    if inner.is_empty or inner.area < 1e-6:
        raise TrackError(f'{what}: a headland of {headland_m:g} m leaves nothing of the field')
    if isinstance(inner, MultiPolygon):
        raise TrackError(f'{what}: a headland of {headland_m:g} m splits the field into '
                         f'{len(inner.geoms)} parts; give each part as its own field')
    return inner


def make_field(boundary_latlon, headland_m, width_m, what='field'):
    """A :class:`Field` from checked corners (degrees), headland and width (metres)."""
    if not (isinstance(width_m, (int, float)) and math.isfinite(width_m) and width_m > 0):
        raise TrackError(f'{what}: the swath width must be > 0 m, got {width_m}')
    pts = check_boundary(boundary_latlon, what)
    frame = LocalFrame.from_points(pts)
    xy = drop_repeats(frame.points_to_local(pts), tol_m=1e-6)
    outer = Polygon(xy)
    if not outer.exterior.is_ccw:
        outer = Polygon(xy[::-1])
    return Field(pts, frame, outer, inner_field(xy, float(headland_m), what),
                 float(headland_m), float(width_m))


# ----------------------------------------------------------------------------- swaths

def swath_lines(inner, width_m, angle_rad):
    """The swath centre lines of a polygon at an angle, clipped: a list of lists of pieces.

    One list per line, in order of increasing offset along the normal (left of the swath
    direction); each piece a (2, 2) array [start, end] in the swath direction. The lines
    are ``width_m`` apart, the first ``width_m``/2 inside the polygon; when the extent is
    not a whole number of widths the last line is moved in to ``width_m``/2 from the far
    side (it overlaps its neighbour rather than leave a strip unworked). A polygon
    narrower than ``width_m`` gets one line in its middle. A concave polygon can cut a
    line into several pieces: each is kept (each is a swath).
    """
    d = np.array([math.cos(angle_rad), math.sin(angle_rad)])
    n = np.array([-d[1], d[0]])
    xy = np.asarray(inner.exterior.coords)
    on = xy @ n
    od = xy @ d
    lo, hi = float(on.min()), float(on.max())
    extent = hi - lo
    if extent <= width_m:
        offsets = [lo + 0.5 * extent]
    else:
        # a millimetre is not another swath: corners written to 10 decimals of a degree
        # and read back through the local frame come out a few micrometres wider (a
        # 10 x 6 m field 6.000002 m across: 5 swaths of 0.5 m instead of 4)
        count = int(math.ceil((extent - 1e-3) / width_m))
        offsets = [min(lo + 0.5 * width_m + i * width_m, hi - 0.5 * width_m)
                   for i in range(count)]
    a0, a1 = float(od.min()) - 1.0, float(od.max()) + 1.0
    starts = np.array([o * n + a0 * d for o in offsets])
    ends = np.array([o * n + a1 * d for o in offsets])
    lines = shapely.linestrings(np.stack([starts, ends], axis=1))
    clipped = shapely.intersection(lines, inner)
    out = []
    for g in clipped:
        pieces = []
        for part in getattr(g, 'geoms', [g]):
            if part.geom_type != 'LineString' or part.length < MIN_LENGTH_M:
                continue
            c = np.asarray(part.coords)[[0, -1]]
            if (c[1] - c[0]) @ d < 0:
                c = c[::-1]
            pieces.append(c)
        pieces.sort(key=lambda c: float(c[0] @ d))
        if pieces:
            out.append(pieces)
    return out


def swath_count(inner, width_m, angle_rad):
    """The number of swaths (clipped pieces) at an angle (rad)."""
    return sum(len(p) for p in swath_lines(inner, width_m, angle_rad))


def best_angle(field):
    """The swath angle (rad, ENU, in [0, pi)) that minimises the number of swaths.

    Candidates: the direction of every edge of the boundary and a 1 degree grid. The
    fewest swaths means the fewest turns; among equal counts an edge direction wins over
    a grid angle, the longest edge first (swaths along the longest side, as a farmer
    drives), then the smaller angle.
    """
    xy = np.asarray(field.outer.exterior.coords)
    edges = np.diff(xy, axis=0)
    cands = []
    for (dx, dy) in edges:
        length = math.hypot(dx, dy)
        if length > MIN_LENGTH_M:
            cands.append((math.atan2(dy, dx) % math.pi, length))
    cands += [(math.radians(k), 0.0) for k in range(180)]
    scored = [(swath_count(field.inner, field.width_m, a), -length, a) for a, length in cands]
    best = min(scored)[2] % math.pi
    return 0.0 if math.pi - best < 1e-9 else best      # an edge a rounding error below pi


def _blocks(lines, angle_rad):
    """Group the pieces of consecutive lines into blocks (boustrophedon cells).

    A piece continues the block of a piece of the previous line when the two overlap in
    the swath direction and each overlaps no other piece of the other line; else it
    starts a block. Returns a list of blocks, each a list of pieces in line order.
    """
    d = np.array([math.cos(angle_rad), math.sin(angle_rad)])
    blocks, prev = [], []          # prev: (piece, block index) of the previous line

    def span(c):
        return float(c[0] @ d), float(c[1] @ d)

    for pieces in lines:
        cur = []
        for c in pieces:
            a, b = span(c)
            over = [(p, k) for p, k in prev if min(b, span(p)[1]) > max(a, span(p)[0])]
            k_new = None
            if len(over) == 1:
                pa, pb = span(over[0][0])
                others = [q for q in pieces if q is not c
                          and min(pb, span(q)[1]) > max(pa, span(q)[0])]
                if not others:
                    k_new = over[0][1]
            if k_new is None:
                blocks.append([])
                k_new = len(blocks) - 1
            blocks[k_new].append(c)
            cur.append((c, k_new))
        prev = cur
    return blocks


def _ring_distance(ring, a, b):
    """The shorter distance along a closed ring between the projections of a and b."""
    s = ring.length
    da = ring.project(Point(a))
    db = ring.project(Point(b))
    fwd = (db - da) % s
    return min(fwd, s - fwd)


def _route(blocks, ring):
    """Swaths in driving order: blocks visited greedily, each in serpentine order.

    From where the robot is (the start of the first block's first swath, then each block's
    last swath's end), the next block is the one whose entry (first or last swath, either
    direction) is nearest along the headland ring. Returns a list of (2, 2) arrays.
    """
    def serpentine(block, from_last, reverse_first):
        seq = block[::-1] if from_last else block
        return [c[::-1] if (i % 2 == 1) != reverse_first else c for i, c in enumerate(seq)]

    todo = list(range(len(blocks)))
    order = serpentine(blocks[todo.pop(0)], False, False)
    while todo:
        here = order[-1][1]
        best = None
        for k in todo:
            for from_last in (False, True):
                for rev in (False, True):
                    s = serpentine(blocks[k], from_last, rev)
                    dist = _ring_distance(ring, here, s[0][0])
                    if best is None or dist < best[0] - 1e-9:
                        best = (dist, k, s)
        todo.remove(best[1])
        order += best[2]
    return order


# ----------------------------------------------------------------------------- turns

def _arc(center, radius, a0, a1, step_rad=0.01):
    n = max(2, int(math.ceil(abs(a1 - a0) / step_rad)) + 1)
    t = np.linspace(a0, a1, n)
    return np.column_stack([center[0] + radius * np.cos(t), center[1] + radius * np.sin(t)])


def pivot_turn(ring, a, b):
    """The pivot connector from a to b along the inner field's boundary ring (metres).

    Both ends lie on the ring (they are swath ends); the path is the shorter way along
    it: for neighbouring swaths ending on one side of the inner field, the straight
    headland-side segment between them, two 90 degree corners where the robot turns in
    place. (N, 2) array from a to b.
    """
    s = ring.length
    da, db = ring.project(Point(a)), ring.project(Point(b))
    fwd = (db - da) % s
    if fwd <= s - fwd:
        parts = [(da, min(da + fwd, s))] + ([(0.0, da + fwd - s)] if da + fwd > s else [])
    else:
        back = s - fwd
        parts = [(da, max(da - back, 0.0))] + ([(s, da - back + s)] if da - back < 0 else [])
    pts = [np.asarray(a, float)[None]]
    for s0, s1 in parts:
        if abs(s1 - s0) > 1e-12:
            pts.append(np.asarray(substring(ring, s0, s1).coords))
    pts.append(np.asarray(b, float)[None])
    return drop_repeats(np.vstack(pts), tol_m=1e-9)


def arc_turn(a, heading_rad, b, min_turn_radius_m=DEFAULT_MIN_TURN_RADIUS_M):
    """A U-turn from a (heading ``heading_rad``) to b (heading opposite), beyond the ends.

    In the frame of the swath end (x forward, y towards b), b = (t, L): a semicircle of
    radius L/2 when L/2 >= ``min_turn_radius_m``, else a bulb (omega) turn of three arcs of
    radius r = ``min_turn_radius_m`` (away from b, round, back: it reaches
    sqrt(4r^2 - (L/2 + r)^2) + r beyond the end). When the ends are not level (t != 0, a
    slanted headland side) the nearer end is extended straight by |t| first. (N, 2) array.
    """
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    d = np.array([math.cos(heading_rad), math.sin(heading_rad)])
    v = b - a
    t = float(v @ d)
    lat = v - t * d
    L = float(np.hypot(*lat))
    if L < 1e-6:
        raise TrackError('an arc turn between two ends on one line')
    n = lat / L
    r = float(min_turn_radius_m)
    ext_a = max(t, 0.0)
    if 0.5 * L >= r - 1e-9:
        body = _arc((0.0, 0.5 * L), 0.5 * L, -0.5 * math.pi, 0.5 * math.pi)
    else:
        c1 = np.array([0.0, -r])
        c3 = np.array([0.0, L + r])
        x2 = math.sqrt(4 * r * r - (0.5 * L + r) ** 2)
        c2 = np.array([x2, 0.5 * L])
        t1, t2 = 0.5 * (c1 + c2), 0.5 * (c3 + c2)
        ang = math.atan2(t1[1] - c1[1], t1[0] - c1[0])
        arc1 = _arc(c1, r, 0.5 * math.pi, ang)                     # clockwise, away from b
        g0 = math.atan2(t1[1] - c2[1], t1[0] - c2[0])             # below-behind C2
        g1 = math.atan2(t2[1] - c2[1], t2[0] - c2[0])             # above-behind C2
        arc2 = _arc(c2, r, g0, g0 + (g1 - g0) % (2 * math.pi))    # counter-clockwise, round
        h0 = math.atan2(t2[1] - c3[1], t2[0] - c3[0])
        arc3 = _arc(c3, r, h0, -0.5 * math.pi)                    # clockwise, onto b
        body = np.vstack([arc1, arc2, arc3])
    body = body + np.array([ext_a, 0.0])
    local = np.vstack([[[0.0, 0.0]], body, [[t, L]]])
    return a + local[:, :1] * d + local[:, 1:] * n


# ----------------------------------------------------------------------------- plan

@dataclass(frozen=True)
class FieldPlan:
    """Swaths and turns of a field, in driving order, resampled (metres, local frame).

    ``swaths``: list of (N, 2) arrays, both ends included; ``turns``: list of (M, 2)
    arrays, turn K joining swath K's end to swath K+1's start, their end points excluded
    (those are the swaths'); ``angle_rad``: the swath angle (ENU, CCW from east);
    ``turn``: 'pivot' or 'arc'.
    """

    field: Field
    angle_rad: float
    turn: str
    spacing_m: float
    swaths: list
    turns: list

    def xy(self):
        """The whole track, (N, 2) metres: swath 1, turn 1, swath 2, ..."""
        parts = []
        for k, s in enumerate(self.swaths):
            parts.append(s)
            if k < len(self.turns):
                parts.append(self.turns[k])
        return np.vstack([p for p in parts if len(p)])


def _resampled(xy, spacing_m):
    pts = resample(xy, spacing_m)
    if len(pts) > 2 and math.hypot(*(pts[-1] - pts[-2])) < 1e-6:
        pts = np.delete(pts, -2, axis=0)
    return pts


def _resampled_by_segment(xy, spacing_m):
    """Each straight segment resampled on its own: the corners stay points of the path.

    A pivot connector's corners are where the robot turns in place; resampled as one
    polyline a corner between two samples would become a chord, two 45 degree bends.
    """
    pts = drop_repeats(xy, tol_m=1e-9)
    parts = [_resampled(pts[i:i + 2], spacing_m)[:-1] for i in range(len(pts) - 1)]
    return np.vstack(parts + [pts[-1:]])


def plan_field(field, angle='auto', turn='pivot', min_turn_radius_m=DEFAULT_MIN_TURN_RADIUS_M,
               spacing_m=DEFAULT_SPACING_M, what='field'):
    """Plan a field: swaths at ``angle`` (degrees, or 'auto': :func:`best_angle`) and turns.

    ``turn``: 'pivot' (:func:`pivot_turn` along the inner boundary) or 'arc'
    (:func:`arc_turn` between neighbouring swaths of a block; between blocks, where the
    swaths are not neighbours, the pivot connector). Every turn point must lie inside the
    outer boundary, else :class:`TrackError` naming the two swaths. Returns a
    :class:`FieldPlan`, everything resampled at ``spacing_m``.
    """
    if turn not in TURN_TYPES:
        raise TrackError(f'--turn must be one of {", ".join(TURN_TYPES)}, got {turn!r}')
    if not (isinstance(spacing_m, (int, float)) and math.isfinite(spacing_m) and spacing_m > 0):
        raise TrackError(f'{what}: the point spacing must be > 0 m, got {spacing_m}')
    if not (math.isfinite(min_turn_radius_m) and min_turn_radius_m > 0):
        raise TrackError(f'{what}: min_turn_radius_m must be > 0 m, got {min_turn_radius_m}')
    if isinstance(angle, str):
        if angle != 'auto':
            raise TrackError(f'--angle must be degrees or auto, got {angle!r}')
        angle_rad = best_angle(field)
    else:
        if not math.isfinite(angle):
            raise TrackError(f'--angle must be a finite number of degrees, got {angle}')
        angle_rad = math.radians(float(angle)) % (2 * math.pi)
    lines = swath_lines(field.inner, field.width_m, angle_rad)
    if not lines:
        raise TrackError(f'{what}: no swath fits in the inner field')
    blocks = _blocks(lines, angle_rad)
    ring = field.inner.exterior
    order = _route(blocks, ring)
    outer = field.outer.buffer(_INSIDE_TOL_M)
    turns = []
    for k in range(len(order) - 1):
        a, b = order[k][1], order[k + 1][0]
        heading = math.atan2(*(order[k][1] - order[k][0])[::-1])
        v = b - a
        lateral = abs(-math.sin(heading) * v[0] + math.cos(heading) * v[1])
        # neighbours in a block: at most 1.5 W apart, driven in opposite directions
        adjacent = lateral <= 1.5 * field.width_m and \
            math.cos(math.atan2(*(order[k + 1][1] - order[k + 1][0])[::-1]) - heading) < -0.99
        if turn == 'arc' and adjacent:
            path = arc_turn(a, heading, b, min_turn_radius_m)
        else:
            path = pivot_turn(ring, a, b)
        if len(drop_repeats(path, 1e-9)) < 2:
            dense = path
        elif turn == 'arc' and adjacent:
            dense = _resampled(path, spacing_m)
        else:
            dense = _resampled_by_segment(path, spacing_m)
        inside = shapely.covers(outer, shapely.points(dense))
        if not np.all(inside):
            i = int(np.argmin(inside))
            kind = 'an arc' if turn == 'arc' and adjacent else 'the pivot connector'
            raise TrackError(
                f'{what}: the turn from swath {k + 1} to swath {k + 2} ({kind}) leaves the '
                f'field boundary at x={dense[i, 0]:.2f} m, y={dense[i, 1]:.2f} m (east/north '
                f'of the first corner); it needs a wider headland than {field.headland_m:g} m'
                + (' or a smaller min_turn_radius_m' if kind == 'an arc' else ''))
        turns.append(dense[1:-1])
    swaths = [_resampled(s, spacing_m) for s in order]
    return FieldPlan(field, angle_rad, turn, float(spacing_m), swaths, turns)


@dataclass(frozen=True)
class PlanStats:
    """Lengths of a plan: total, on swaths, on turns (m); swath and turn counts."""

    path_length_m: float
    swath_length_m: float
    turn_length_m: float
    n_swaths: int
    n_turns: int

    def time_s(self, vr_mps):
        """The time to drive the path at the reference speed ``vr_mps`` (path length / v_r)."""
        return self.path_length_m / vr_mps


def _length(xy):
    xy = np.asarray(xy, float)
    return float(np.sum(np.hypot(*np.diff(xy, axis=0).T))) if len(xy) > 1 else 0.0


def plan_stats(plan):
    """The :class:`PlanStats` of a :class:`FieldPlan` (turns measured end to end)."""
    sw = sum(_length(s) for s in plan.swaths)
    total = _length(plan.xy())
    return PlanStats(total, sw, total - sw, len(plan.swaths), len(plan.turns))


# ----------------------------------------------------------------------------- file

def field_track_text(plan):
    """The track file text of a plan (see the module doc for the format)."""
    f = plan.field
    corners = '; '.join(f'{lat:.10f} {lon:.10f}' for lat, lon in f.boundary_latlon)
    out = [f'# field {corners}\n', f'# headland_m {f.headland_m:g} width_m {f.width_m:g}\n']
    for k, s in enumerate(plan.swaths, start=1):
        lat, lon = f.frame.to_geodetic(s[:, 0], s[:, 1])
        out.append(f'# swath {k}\n' + format_waypoints(np.column_stack([lat, lon])))
        if k <= len(plan.turns) and len(plan.turns[k - 1]):
            t = plan.turns[k - 1]
            lat, lon = f.frame.to_geodetic(t[:, 0], t[:, 1])
            out.append(f'# turn {k}\n' + format_waypoints(np.column_stack([lat, lon])))
    return ''.join(out)


def save_field_track(path, plan):
    """Write a plan as a track file, after the checks of the loader point_creator uses.

    Like :func:`p2p_nav_core.geo.tracks.save_track`: a file the loader would refuse is
    never written. Returns the text.
    """
    path = os.fspath(path)
    text = field_track_text(plan)
    try:
        parse_waypoints(text, path)
    except WaypointError as e:
        raise TrackError(f'the track would not load in point_creator: {e.reason}') from None
    write_track_text(path, text)
    return text


def parse_field_header(text):
    """The field of a track file's header: (boundary_latlon or None, headland_m, width_m).

    ``boundary_latlon``: (N, 2) degrees from ``# field``; ``headland_m``, ``width_m``
    from ``# headland_m H width_m W`` (None when absent). A malformed header raises
    :class:`TrackError`.
    """
    boundary, headland, width = None, None, None
    for raw in LINE_END.split(text):
        line = raw.strip()
        if line.startswith('# field '):
            try:
                boundary = np.array([[float(v) for v in c.split()]
                                     for c in line[len('# field '):].split(';')], dtype=float)
            except ValueError:
                raise TrackError(f'track header: "# field" corners are not numbers: '
                                 f'{line[:60]!r}') from None
            if boundary.ndim != 2 or boundary.shape[1] != 2:
                raise TrackError('track header: "# field" needs "lat lon" corners split by ";"')
        elif line.startswith('# headland_m '):
            tok = line[1:].split()
            try:
                kv = dict(zip(tok[::2], (float(v) for v in tok[1::2])))
            except ValueError:
                raise TrackError(f'track header: not numbers in {line!r}') from None
            headland, width = kv.get('headland_m'), kv.get('width_m')
    return boundary, headland, width


@dataclass(frozen=True)
class Section:
    """A ``# swath K`` / ``# turn K`` / ``# line K`` section of a track file.

    ``kind``: 'swath', 'turn' or 'line'; ``number``: K; ``start``, ``stop``: the index
    range [start, stop) of its points in the track as the loader reads it.
    """

    kind: str
    number: int
    start: int
    stop: int


def track_sections(text):
    """The sections of a track file, in file order: a list of :class:`Section`.

    Points are counted as :func:`p2p_nav_core.geo.waypoints.parse_waypoints` counts them
    (a line with anything before its ``#`` is a point), so the ranges index the loaded
    track. Points before the first section marker belong to no section.
    """
    out, n, cur = [], 0, None
    for raw in LINE_END.split(text.lstrip('\ufeff')):
        m = _SECTION.match(raw.strip())
        if m:
            if cur is not None:
                out.append(Section(cur[0], cur[1], cur[2], n))
            cur = (m.group(1), int(m.group(2)), n)
        elif raw.split('#', 1)[0].strip():
            n += 1
    if cur is not None:
        out.append(Section(cur[0], cur[1], cur[2], n))
    return out


# ----------------------------------------------------------------------------- coverage

@dataclass(frozen=True)
class SwathError:
    """Cross-track statistics of one swath after settling: max |e|, RMS (m), samples."""

    number: int
    max_abs_error_m: float
    rms_error_m: float
    n_samples: int


@dataclass(frozen=True)
class Coverage:
    """How well a driven path covered the inner field (areas m^2, fractions 0..1).

    ``skipped_polygons``: list of (N, 2) exterior rings of the unworked parts (those of
    more than 1 mm^2: union round-off leaves zero-area slivers along touching strips);
    ``swaths``: :class:`SwathError` per swath section; ``assigned``: (M,) the section
    index (into the ``sections`` given) of every driven point, -1 without sections.
    """

    inner_area_m2: float
    covered_area_m2: float
    covered_fraction: float
    overlap_area_m2: float
    skipped_area_m2: float
    skipped_polygons: list
    swaths: tuple
    n_turns: int
    assigned: np.ndarray

    def as_dict(self):
        """The figures as plain JSON types (no polygons, no per-point arrays).

        A swath without samples (not driven) has null errors: JSON has no NaN."""
        def number(x):
            return x if math.isfinite(x) else None
        return {'covered_fraction': self.covered_fraction,
                'inner_area_m2': self.inner_area_m2, 'covered_area_m2': self.covered_area_m2,
                'overlap_area_m2': self.overlap_area_m2,
                'skipped_area_m2': self.skipped_area_m2, 'n_turns': self.n_turns,
                'swaths': [{'swath': s.number, 'max_abs_error_m': number(s.max_abs_error_m),
                            'rms_error_m': number(s.rms_error_m), 'n_samples': s.n_samples}
                           for s in self.swaths]}


def assign_points(track_xy, driven_xy, back_m=0.5, ahead_m=5.0):
    """The index of the track point each driven point belongs to, in driving order.

    Neighbouring swaths are only W apart, so the nearest track point alone could put a
    wobble on the wrong swath, and a pivot corner belongs to both a swath and a turn.
    The driven points are taken in order: the first is given its nearest track point;
    each next one the nearest among the track points from ``back_m`` behind to
    ``ahead_m`` ahead (along the track) of the previous one's. Only when even that
    nearest is more than 5 m away (the robot left the track) is the whole track searched.
    Returns an (M,) int array of track indices.
    """
    t = np.asarray(track_xy, float)
    q = np.asarray(driven_xy, float)
    st = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(t, axis=0).T))])
    out = np.empty(len(q), dtype=int)
    cur = None
    for i, p in enumerate(q):
        if cur is not None:
            lo = int(np.searchsorted(st, st[cur] - back_m, 'left'))
            hi = int(np.searchsorted(st, st[cur] + ahead_m, 'right'))
            w = t[lo:hi]
            d2 = np.sum((w - p) ** 2, axis=1)
            j = int(np.argmin(d2))
            if d2[j] <= 25.0:
                cur = lo + j
                out[i] = cur
                continue
        cur = int(np.argmin(np.sum((t - p) ** 2, axis=1)))
        out[i] = cur
    return out


def _pass(q, assigned, k, centre):
    """The driven points of swath section k, extended to its start and end lines.

    The implement goes down where the robot crosses the swath's start line (station 0,
    across the swath) and up where it crosses the end line (station L). The pass is the
    points assigned to section k, extended back through the points of the section before
    (the turn) while they lead up to the start (the station falls going back in time) and
    are past the start line, and forward through those of the section after while the
    station still grows and is short of the end line; a crossing of a line is
    interpolated onto it. A driven corner that turns before the end line ends the pass
    there. None when fewer than two points are left.
    """
    mine = np.nonzero(assigned == k)[0]
    c = drop_repeats(centre, 1e-9)
    if len(mine) == 0 or len(c) < 2:
        return None
    d = (c[-1] - c[0]) / np.hypot(*(c[-1] - c[0]))
    length = float((c[-1] - c[0]) @ d)
    s = (q - c[0]) @ d
    eps = 1e-3     # 1 mm: a lat/lon file rounds positions to ~10 um; progress is more
    j, head = int(mine[0]), []
    while j > 0 and assigned[j - 1] == k - 1 and s[j - 1] < s[j] - eps and s[j] > 0.0:
        if s[j - 1] <= 0.0:
            f = -s[j - 1] / (s[j] - s[j - 1])
            head = [q[j - 1] + f * (q[j] - q[j - 1])]
            break
        j -= 1
    i, tail = int(mine[-1]), []
    while i + 1 < len(q) and assigned[i + 1] == k + 1 and s[i + 1] > s[i] + eps \
            and s[i] < length:
        if s[i + 1] >= length:
            f = (length - s[i]) / (s[i + 1] - s[i])
            tail = [q[i] + f * (q[i + 1] - q[i])]
            break
        i += 1
    pts = np.array(head + list(q[j:i + 1]) + tail, dtype=float).reshape(-1, 2)
    pts = drop_repeats(pts, 1e-9)
    # points on or before the start line (and on or past the end line) but the last
    # (first) one are the turn, driven along the line, not the swath
    sp = (pts - c[0]) @ d
    first = max([0] + [m for m in range(len(pts)) if sp[m] <= eps])
    after = [m for m in range(len(pts)) if sp[m] >= length - eps and m >= first]
    last = min(after) if after else len(pts) - 1
    pts = pts[first:last + 1]
    return pts if len(pts) >= 2 else None


def coverage(boundary_xy, headland_m, width_m, driven_xy, sections=None, track_xy=None,
             settle_m=DEFAULT_SETTLE_M):
    """Coverage of the inner field by a driven path (metres, the field's local frame).

    ``boundary_xy``: (N, 2) outer corners; ``headland_m``, ``width_m``: as planned;
    ``driven_xy``: (M, 2) positions in driving order; ``sections`` (from
    :func:`track_sections`) with ``track_xy`` (the loaded track, same frame): the passes.

    The implement works on swaths (and ``line`` sections) and is lifted on turns (in the
    headland). Each driven point is assigned to a section by :func:`assign_points` (the
    section of its track point, found in driving order); the driven points of one swath
    section are one pass, swept as ``LineString.buffer(W/2, cap_style='flat')``. Without
    sections the whole path is one pass (no overlap can be told). Covered = union of the
    sweeps within the inner field; overlap = sum of each sweep's area within the inner
    field minus the covered area; skipped = inner field less covered. Per swath, the
    cross-track error of its driven points to its centre line (the section's track
    points), those at least ``settle_m`` along it from its start (after the turn).
    """
    inner = inner_field(np.asarray(boundary_xy, float), float(headland_m))
    q = np.asarray(driven_xy, float).reshape(-1, 2)
    assigned = np.full(len(q), -1, dtype=int)
    passes, stats, n_turns = [], [], 0
    if sections:
        if track_xy is None:
            raise TrackError('coverage: sections need the track points (track_xy)')
        t = np.asarray(track_xy, float)
        idx = assign_points(t, q)
        sec_of = np.full(len(t), -1, dtype=int)
        for k, s in enumerate(sections):
            sec_of[s.start:s.stop] = k
        # sections only go forward in driving order: a point near a corner, as near to
        # the turn as to the swath, cannot flip back and forth between them
        assigned = np.maximum.accumulate(sec_of[idx])
        for k, s in enumerate(sections):
            if s.kind == 'turn':
                n_turns += 1
                continue
            centre = t[s.start:s.stop]
            mine = _pass(q, assigned, k, centre)
            if mine is not None:
                passes.append(mine)
            if mine is None or len(drop_repeats(centre, 1e-9)) < 2:
                stats.append(SwathError(s.number, float('nan'), float('nan'), 0))
                continue
            r = Polyline(centre).project_many(mine)
            ok = r['along_track_m'] >= settle_m
            e = r['cross_track_m'][ok]
            stats.append(SwathError(s.number, float(np.max(np.abs(e))) if len(e) else
                                    float('nan'), float(np.sqrt(np.mean(e ** 2))) if len(e)
                                    else float('nan'), int(len(e))))
    elif len(q) >= 2:
        passes.append(q)
    sweeps = [LineString(drop_repeats(p, 1e-9)).buffer(0.5 * width_m, cap_style='flat')
              for p in passes if len(drop_repeats(p, 1e-9)) >= 2]
    inside = [shapely.intersection(s, inner) for s in sweeps]
    union = shapely.union_all(inside) if inside else Polygon()
    covered = float(union.area)
    overlap = max(0.0, float(sum(s.area for s in inside)) - covered)
    skipped = inner.difference(union)
    # not the slivers the union's round-off leaves along the seams of touching strips
    # (1-41 mm^2, zero width: 28 of them on a perfect run): a gap narrower than
    # SLIVER_WIDTH_M is no gap an implement leaves
    polys = [np.asarray(g.exterior.coords) for g in getattr(skipped, 'geoms', [skipped])
             if g.geom_type == 'Polygon' and g.area > 1e-6
             and not g.buffer(-0.5 * SLIVER_WIDTH_M).is_empty]
    return Coverage(float(inner.area), covered, covered / float(inner.area), overlap,
                    float(skipped.area), polys, tuple(stats), n_turns, assigned)
