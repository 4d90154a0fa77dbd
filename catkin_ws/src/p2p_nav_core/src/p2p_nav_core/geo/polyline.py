"""Planar polylines in the map frame: resampling and signed cross-track distance.

Sign convention: a point to the LEFT of the direction of travel has a POSITIVE
cross-track distance (REP 103: x forward, y left), as in the paper's error plots
("positive left, negative right").
"""
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.strtree import STRtree

#: Above this many segments :meth:`Polyline.project_many` finds each point's nearest
#: segment with an R-tree (shapely's STRtree) instead of against every segment: a whole
#: field (850 m at 2 cm, 42,000 segments) against a run's 180,000 positions took minutes.
BRUTE_FORCE_MAX_SEGMENTS = 2000


def _as_points(points):
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f'expected an (N, 2) array of x, y points, got shape {pts.shape}')
    if not np.all(np.isfinite(pts)):
        raise ValueError('polyline points must be finite')
    return pts


def drop_repeats(points, tol_m=1e-9):
    """Remove consecutive points closer than ``tol_m`` (zero-length segments).

    ``points``: (N, 2) x, y metres.
    """
    pts = _as_points(points)
    if len(pts) == 0:
        return pts
    keep = np.ones(len(pts), dtype=bool)
    keep[1:] = np.hypot(*np.diff(pts, axis=0).T) > tol_m
    return pts[keep]


def resample(points, spacing_m, keep=()):
    """Points every ``spacing_m`` metres along the polyline (the paper's ``d_traject``).

    ``points``: (N, 2) x, y metres. The first and the last point of the input are kept;
    the last interval may be shorter. ``keep``: indices of input points that must stay
    points of the result too (a track's corners: resampled through, a corner becomes a
    chord); each piece between two kept points (or an end) is then cut into equal
    intervals of at most ``spacing_m``, so that no point sits just before a kept one (a
    line offset, applied point by point, would fold the track back there).
    """
    if not spacing_m > 0:
        raise ValueError(f'spacing_m must be > 0, got {spacing_m}')
    pts_in = np.asarray(points, dtype=float)
    cuts = sorted({int(i) for i in keep if 0 < int(i) < len(pts_in) - 1})
    if cuts:
        pieces = []
        for a, b in zip([0] + cuts, cuts + [len(pts_in) - 1]):
            piece = pts_in[a:b + 1]
            if len(drop_repeats(piece)) < 2:
                continue                    # a kept point repeated: nothing between
            r = _resample_one(piece, spacing_m, even=True)
            pieces.append(r if not pieces else r[1:])
        if not pieces:
            raise ValueError('a polyline needs at least two distinct points')
        return np.vstack(pieces)
    return _resample_one(pts_in, spacing_m)


def _resample_one(points, spacing_m, even=False):
    pts = drop_repeats(points)
    if len(pts) < 2:
        raise ValueError('a polyline needs at least two distinct points')
    seg = np.hypot(*np.diff(pts, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    total = s[-1]
    if even:
        stations = np.linspace(0.0, total, max(1, int(np.ceil(total / spacing_m - 1e-9))) + 1)
    else:
        n = int(np.floor(total / spacing_m + 1e-9))
        stations = np.arange(n + 1) * spacing_m
        if total - stations[-1] > 1e-9 * max(1.0, total):
            stations = np.append(stations, total)
    x = np.interp(stations, s, pts[:, 0])
    y = np.interp(stations, s, pts[:, 1])
    return np.column_stack([x, y])


@dataclass(frozen=True)
class Projection:
    """Where a point lies relative to a polyline."""

    cross_track_m: float      # signed distance, left of travel positive
    along_track_m: float      # arc length of the closest point from the start
    segment: int              # index of the closest segment
    closest: tuple            # (x, y) of the closest point on the polyline
    before_start: bool        # projects before the first point
    after_end: bool           # projects beyond the last point


class Polyline:
    """An open polyline with arc length, projection and signed cross-track distance.

    ``points``: (N, 2) x, y metres, at least two distinct ones (repeats are dropped).
    """

    def __init__(self, points):
        pts = drop_repeats(points)
        if len(pts) < 2:
            raise ValueError('a polyline needs at least two distinct points')
        self.points = pts
        self._d = np.diff(pts, axis=0)
        self._len = np.hypot(self._d[:, 0], self._d[:, 1])
        self.stations = np.concatenate([[0.0], np.cumsum(self._len)])
        self._tree = None           # STRtree of the segments, built on first need

    @property
    def length_m(self):
        """Total arc length of the polyline (m)."""
        return float(self.stations[-1])

    def heading_at(self, segment):
        """Heading (rad, ENU, CCW from east) of a segment."""
        dx, dy = self._d[segment]
        return float(np.arctan2(dy, dx))

    def project_many(self, xy):
        """Vectorised projection of (M, 2) points (x, y metres).

        Returns a dict of arrays: ``cross_track_m``, ``along_track_m``, ``segment``,
        ``closest_x``, ``closest_y`` (the closest point on the polyline), ``before_start``,
        ``after_end``.
        """
        q = np.atleast_2d(np.asarray(xy, dtype=float))
        if len(self._len) > BRUTE_FORCE_MAX_SEGMENTS and len(q) and np.all(np.isfinite(q)):
            return self._project_indexed(q)
        a = self.points[:-1]                              # (S, 2)
        d = self._d                                       # (S, 2)
        l2 = self._len ** 2
        w = q[:, None, :] - a[None, :, :]                 # (M, S, 2)
        t_raw = (w[..., 0] * d[:, 0] + w[..., 1] * d[:, 1]) / l2
        t = np.clip(t_raw, 0.0, 1.0)
        cx = a[None, :, 0] + t * d[None, :, 0]
        cy = a[None, :, 1] + t * d[None, :, 1]
        dist2 = (q[:, None, 0] - cx) ** 2 + (q[:, None, 1] - cy) ** 2
        seg = np.argmin(dist2, axis=1)
        rows = np.arange(len(q))
        return self._result(q, seg, w[rows, seg], t_raw[rows, seg])

    def _project_indexed(self, q):
        """:meth:`project_many` through an R-tree of the segments (long polylines): the
        nearest segment of each point, the lowest index of exactly equidistant ones, as
        the brute force's argmin takes."""
        if self._tree is None:
            self._tree = STRtree(shapely.linestrings(
                np.stack([self.points[:-1], self.points[1:]], axis=1)))
        pairs = self._tree.query_nearest(shapely.points(q), all_matches=True)
        seg = np.full(len(q), len(self._len), dtype=np.intp)
        np.minimum.at(seg, pairs[0], pairs[1])
        w = q - self.points[:-1][seg]
        d = self._d[seg]
        t_raw = (w[:, 0] * d[:, 0] + w[:, 1] * d[:, 1]) / self._len[seg] ** 2
        return self._result(q, seg, w, t_raw)

    def _result(self, q, seg, ws, tr):
        """The projection's arrays from each point's segment, offset from its start and
        raw parameter along it."""
        ts = np.clip(tr, 0.0, 1.0)
        ds = self._d[seg]
        cx = self.points[seg, 0] + ts * ds[:, 0]
        cy = self.points[seg, 1] + ts * ds[:, 1]
        dist = np.hypot(q[:, 0] - cx, q[:, 1] - cy)
        cross = ds[:, 0] * ws[:, 1] - ds[:, 1] * ws[:, 0]
        # At a vertex the closest point is shared by two segments; the sign is that of the
        # side of the polyline the point is on, taken from the segment found closest.
        sign = np.where(cross >= 0.0, 1.0, -1.0)
        along = self.stations[seg] + ts * self._len[seg]
        before = (seg == 0) & (tr < 0.0)
        after = (seg == len(self._len) - 1) & (tr > 1.0)
        return {
            'cross_track_m': sign * dist,
            'along_track_m': along,
            'segment': seg,
            'closest_x': cx,
            'closest_y': cy,
            'before_start': before,
            'after_end': after,
        }

    def project(self, x, y):
        """Project one point (``x``, ``y`` in metres); returns a :class:`Projection`."""
        r = self.project_many([[x, y]])
        return Projection(float(r['cross_track_m'][0]), float(r['along_track_m'][0]),
                          int(r['segment'][0]),
                          (float(r['closest_x'][0]), float(r['closest_y'][0])),
                          bool(r['before_start'][0]), bool(r['after_end'][0]))

    def cross_track(self, x, y):
        """Signed cross-track distance (m) of one point (left of travel positive).

        ``x``, ``y``: the point (m).
        """
        return self.project(x, y).cross_track_m


DEFAULT_CHORD_M = 0.2       # chord of the local track direction (m)
DEFAULT_MAX_MITRE = 2.0     # cap of the corner factor 1 / cos(half turn): turns <= 120 deg


def _at_stations(pts, stations, s):
    """Points at arc lengths ``s`` (clamped to the polyline) by linear interpolation."""
    s = np.clip(s, 0.0, stations[-1])
    return np.column_stack([np.interp(s, stations, pts[:, 0]),
                            np.interp(s, stations, pts[:, 1])])


def _unit(v):
    n = np.hypot(v[:, 0], v[:, 1])
    out = np.zeros_like(v)
    ok = n > 1e-12
    out[ok] = v[ok] / n[ok, None]
    return out, ok


def chord_directions(points, chord_m=DEFAULT_CHORD_M):
    """Unit directions of the track into and out of each of its points, over a chord.

    ``points``: (N, 2) x, y metres, kept as they are (repeats included). Returns
    (back, ahead), two (N, 2) arrays: ``back[i]`` points from the track ``chord_m`` before
    point i to point i, ``ahead[i]`` from point i to the track ``chord_m`` after it (arc
    length along the polyline). A chord rather than the neighbouring point, so that the
    digitising noise of a dense taught track (2 cm steps) does not turn the direction; on a
    track of sparse points (segments longer than the chord) both are the directions of the
    two segments that meet at the point. At the first point (nothing before) ``back`` is
    ``ahead``, at the last ``ahead`` is ``back``. Raises ValueError for a track without
    length (no direction anywhere).
    """
    pts = _as_points(points)
    if not (np.isfinite(chord_m) and chord_m > 0):
        raise ValueError(f'chord_m must be > 0, got {chord_m}')
    if len(pts) < 2:
        raise ValueError('a track needs at least two distinct points to have a direction')
    stations = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    if stations[-1] <= 1e-9:
        raise ValueError('a track needs at least two distinct points to have a direction')
    back, ok_b = _unit(pts - _at_stations(pts, stations, stations - chord_m))
    ahead, ok_a = _unit(_at_stations(pts, stations, stations + chord_m) - pts)
    back[~ok_b] = ahead[~ok_b]          # the first point(s): nothing before them
    ahead[~ok_a] = back[~ok_a]          # the last point(s): nothing after them
    return back, ahead


def offset_points(points, offset_m, chord_m=DEFAULT_CHORD_M, max_mitre=DEFAULT_MAX_MITRE):
    """Every point of a track shifted sideways by ``offset_m`` (LEFT positive), one for one.

    ``points``: (N, 2) x, y metres; returns an (N, 2) array, point i the shift of point i
    (so an index into the track stays valid: point_creator keeps its target). The rule:

    * each point moves along the bisector of the track's left normals into and out of it
      (:func:`chord_directions` over ``chord_m``), by ``offset_m / cos(phi / 2)``, phi the
      turn between those two directions (a mitred corner: each straight part moves by
      exactly ``offset_m``, and the corner point lies ``offset_m`` from both sides);
    * on a straight part (phi = 0) that is exactly ``offset_m`` along the left normal;
    * the factor ``1 / cos(phi / 2)`` is capped at ``max_mitre`` (2: turns up to 120 deg
      are exact; a sharper one, a hairpin, would throw its corner point far out), so no
      point moves by more than ``max_mitre * |offset_m|``;
    * a point where the track reverses (the two normals cancel) moves along the normal of
      the way in, by ``offset_m``.

    Unlike shapely's ``offset_curve`` (p2p_nav_core.geo.tracks.offset_line, for making
    parallel tracks), no point is added or dropped and the inside of a tight bend is not
    cut, so a live shift moves the target by the change of the offset (times the corner
    factor), never to another place of the track. Raises ValueError for a track without
    length.
    """
    pts = _as_points(points)
    if not np.isfinite(offset_m):
        raise ValueError(f'offset_m must be finite, got {offset_m}')
    if not max_mitre >= 1.0:
        raise ValueError(f'max_mitre must be >= 1, got {max_mitre}')
    if offset_m == 0.0:
        return pts.copy()
    back, ahead = chord_directions(pts, chord_m)
    n_in = np.column_stack([-back[:, 1], back[:, 0]])     # left normals
    n_out = np.column_stack([-ahead[:, 1], ahead[:, 0]])
    bis, ok = _unit(n_in + n_out)
    bis[~ok] = n_in[~ok]
    # cos(phi / 2) = the bisector's projection on either normal
    cos_half = np.einsum('ij,ij->i', bis, n_in)
    factor = np.where(ok, 1.0 / np.maximum(cos_half, 1.0 / max_mitre), 1.0)
    return pts + offset_m * factor[:, None] * bis
