"""Planar polylines in the map frame: resampling and signed cross-track distance.

Sign convention: a point to the LEFT of the direction of travel has a POSITIVE
cross-track distance (REP 103: x forward, y left), as in the paper's error plots
("positive left, negative right").
"""
from dataclasses import dataclass

import numpy as np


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


def resample(points, spacing_m):
    """Points every ``spacing_m`` metres along the polyline (the paper's ``d_traject``).

    ``points``: (N, 2) x, y metres. The first and the last point of the input are kept;
    the last interval may be shorter.
    """
    if not spacing_m > 0:
        raise ValueError(f'spacing_m must be > 0, got {spacing_m}')
    pts = drop_repeats(points)
    if len(pts) < 2:
        raise ValueError('a polyline needs at least two distinct points')
    seg = np.hypot(*np.diff(pts, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    total = s[-1]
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
        ts = t[rows, seg]
        dist = np.sqrt(dist2[rows, seg])
        ws = w[rows, seg]
        ds = d[seg]
        cross = ds[:, 0] * ws[:, 1] - ds[:, 1] * ws[:, 0]
        # At a vertex the closest point is shared by two segments; the sign is that of the
        # side of the polyline the point is on, taken from the segment found closest.
        sign = np.where(cross >= 0.0, 1.0, -1.0)
        along = self.stations[seg] + ts * self._len[seg]
        tr = t_raw[rows, seg]
        before = (seg == 0) & (tr < 0.0)
        after = (seg == len(self._len) - 1) & (tr > 1.0)
        return {
            'cross_track_m': sign * dist,
            'along_track_m': along,
            'segment': seg,
            'closest_x': cx[rows, seg],
            'closest_y': cy[rows, seg],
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
