"""The reference path around the robot, for controllers that steer by the path's geometry.

The paper's controllers see only eq. 1's errors to one target point. Pure pursuit, Stanley,
the integral SMC and MPC need more: the signed distance to the path, the path's direction
where the robot is, and its curvature ahead. :class:`PathTracker` gives them a
:class:`PathPreview` every cycle (``ControlInput.path``).

Why a tracker and not a plain projection onto the whole path: a field's swaths lie 0.5 m
apart, so a robot 0.26 m off one line is nearer to the next one, and a U-turn brings the
path back beside itself. The tracker projects only onto the stretch from a little behind
its last station to ``window_m`` ahead, so the station only moves along the path as the
robot does. The first call (and the first after :meth:`PathTracker.reset`) searches the
whole path.

Curvature is the change of direction over a chord (``curvature_chord_m``, 0.5 m), not per
segment: a track resampled every 2 cm has heading steps of noise that 1/0.02 m would turn
into large curvatures. A corner of angle a shows as a / chord over one chord.
"""
import bisect
from dataclasses import dataclass
import math
from typing import NamedTuple

import numpy as np

from p2p_nav_core.geo.angles import wrap_angle
from p2p_nav_core.geo.polyline import Polyline

DEFAULT_WINDOW_M = 2.0          # how far ahead of the last station the projection looks (m)
DEFAULT_BEHIND_M = 0.3          # how far behind it (m): a robot pushed back stays on its leg
DEFAULT_CURVATURE_CHORD_M = 0.5
#: a windowed projection farther than this from the robot (m) means the robot left the
#: window (a jump of the estimate, a teleop drive): search the whole path again
RELOCK_DISTANCE_M = 1.0
#: a point within 1 cm of a vertex is that vertex's (station_of): the squared distance (m^2)
VERTEX_MATCH_M2 = 1e-4
#: the cell of station_of's vertex grid (m): more than the 1 cm of VERTEX_MATCH_M2, so a
#: vertex that near a point lies in the point's cell or one of its eight neighbours
_VERTEX_CELL_M = 0.02
#: coordinates beyond this (m) stay out of the grid (x / cell would overflow near 1e308);
#: such a vertex is never within 1 cm of a point inside it
_VERTEX_GRID_MAX_M = 1e300


class Projection(NamedTuple):
    """A map point's foot on the path (:meth:`PathTracker.project_near`)."""

    station_m: float            # arc length of the foot (m)
    cross_track_m: float        # signed distance of the point, left of travel positive (m)
    heading_rad: float          # the path's direction at the foot (rad, ENU)


@dataclass(frozen=True)
class PathPreview:
    """Where the robot is on the path, and the path ahead of it (map frame, REP 103)."""

    x_m: float                  # the robot's estimated position (m)
    y_m: float
    theta_rad: float            # its heading (rad, ENU)
    station_m: float            # arc length of its projection (m)
    cross_track_m: float        # signed distance, left of travel positive (m)
    heading_error_rad: float    # path direction at the projection minus the heading (rad)
    curvature_1pm: float        # path curvature at the projection (1/m, left positive)
    length_m: float             # the whole path's length (m)
    tracker: 'PathTracker'      # the path itself, for the look-ups below
    horizon_m: float = math.inf     # the look-ups go no further (m): the stop ahead
    floor_m: float = -math.inf      # ... nor back before the start of the robot's leg (m)

    @property
    def remaining_m(self):
        """Arc length from the projection to the end of the path (m)."""
        return max(self.length_m - self.station_m, 0.0)

    def _clamp(self, station_m):
        return min(station_m, self.horizon_m)

    def point_at(self, station_m):
        """The path's point (x, y, map frame, m) at arc length ``station_m``.

        Clamped to the path and the horizon."""
        return self.tracker.point_at(self._clamp(station_m))

    def heading_at(self, station_m):
        """The path's direction (rad, ENU) at arc length ``station_m`` (clamped)."""
        return self.tracker.heading_at(min(station_m, self.horizon_m - 1e-6))

    def curvature_at(self, station_m):
        """The path's curvature (1/m, left positive) at arc length ``station_m`` (clamped)."""
        return self.tracker.curvature_at(self._clamp(station_m))

    def max_abs_curvature(self, from_m, to_m):
        """The largest |curvature| (1/m) on the path between two arc lengths (m).

        No further than the horizon."""
        return self.tracker.max_abs_curvature(self._clamp(from_m), self._clamp(to_m))

    def to_robot(self, x_m, y_m):
        """A map-frame point as (ahead, left) of the robot (m), eq. 1's frame."""
        dx, dy = x_m - self.x_m, y_m - self.y_m
        c, s = math.cos(self.theta_rad), math.sin(self.theta_rad)
        return c * dx + s * dy, -s * dx + c * dy

    def project(self, x_m, y_m):
        """Another map point (m) projected onto the path near the robot's station.

        E.g. Stanley's front axle; the tracker's station does not change
        (:meth:`PathTracker.project_near`). Returns a :class:`Projection`."""
        return self.tracker.project_near(x_m, y_m, self.station_m, self.horizon_m,
                                         self.floor_m)

    def point_ahead(self, distance_m):
        """Coulter's goal point: the path ``distance_m`` (m) from the robot, ahead of it.

        The first path point beyond the projection that lies that far from the robot, in
        the robot frame (ahead, left); the path's end when the whole rest is nearer."""
        return self.to_robot(*self.tracker.point_at_distance(
            self.x_m, self.y_m, self.station_m, distance_m, self.horizon_m))


class PathTracker:
    """Follows the robot's station along one path (module doc).

    ``points_xy``: (N, 2) m, the path; ``window_m``, ``behind_m``: the stretch the projection
    searches around the last station (m); ``curvature_chord_m``: the chord of the curvature
    (m).
    """

    def __init__(self, points_xy, window_m=DEFAULT_WINDOW_M, behind_m=DEFAULT_BEHIND_M,
                 curvature_chord_m=DEFAULT_CURVATURE_CHORD_M, stops_xy=()):
        for name, value in (('window_m', window_m), ('behind_m', behind_m),
                            ('curvature_chord_m', curvature_chord_m)):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f'PathTracker: {name} must be a finite number > 0 (m), '
                                 f'got {value!r}')
        self.polyline = Polyline(points_xy)
        self.window_m, self.behind_m = float(window_m), float(behind_m)
        self.curvature_chord_m = float(curvature_chord_m)
        pl = self.polyline
        # the stations as floats: a scalar search by bisect costs a tenth of numpy's
        # searchsorted, and the tracker searches a dozen times per cycle
        self._st = pl.stations.tolist()
        self._seg_heading = np.arctan2(pl._d[:, 1], pl._d[:, 0])
        self._seg_mid = pl.stations[:-1] + 0.5 * pl._len
        # _nearest's segment arrays, each contiguous (a column of an (N, 2) array is not,
        # and numpy's arithmetic on it is slower), and the squared lengths
        self._ax, self._ay = pl.points[:-1, 0].copy(), pl.points[:-1, 1].copy()
        self._dx, self._dy = pl._d[:, 0].copy(), pl._d[:, 1].copy()
        self._len2 = pl._len ** 2
        # station_of's grid: (cell x, cell y) -> the vertices in it, ascending
        self._px, self._py = pl.points[:, 0].tolist(), pl.points[:, 1].tolist()
        self._cells = {}
        for i, (x, y) in enumerate(zip(self._px, self._py)):
            if abs(x) < _VERTEX_GRID_MAX_M and abs(y) < _VERTEX_GRID_MAX_M:
                self._cells.setdefault(self._cell(x, y), []).append(i)
        self.set_stops(stops_xy)
        self.reset()

    def set_stops(self, stops_xy):
        """Set the points where the robot stops and turns in place, (x, y) m on the path.

        point_creator's stop_points: every corner, and the last point.

        They split the path into legs: the curvature is measured within a leg (a chord
        across a corner would show the turn in place as a bend to drive), and a preview
        given its leg (:meth:`leg_for`) projects onto that leg alone and looks no further
        than the stop ahead, so a goal point or a prediction does not cut the corner before
        the robot reaches it, and the robot turned in place at a corner is on the next leg.
        The stops are taken in their order along the path, each found at or after the one
        before (a closed track's last point is its first point too); the last point of the
        path is its end.
        """
        pl = self.polyline
        self._target_station = None     # leg_for's (target, its station): legs change now
        st, prev = [], 0.0
        for x, y in stops_xy:
            prev = self.station_of(x, y, from_m=prev)
            st.append(prev)
        if len(pl.points) and st and math.hypot(*(np.asarray(stops_xy[-1], float)
                                                   - pl.points[-1])) < 1e-6:
            st[-1] = pl.length_m
        self.stop_stations = np.array(sorted(set(st)), dtype=float)
        self._stops = self.stop_stations.tolist()      # for leg_for's scalar bisection
        bounds = np.concatenate([[0.0], self.stop_stations, [pl.length_m]])
        s = pl.stations
        # each vertex's leg: from the last stop before it to the first stop at or after it
        hi = bounds[np.clip(np.searchsorted(bounds, s, side='left'), 1, len(bounds) - 1)]
        lo = bounds[np.clip(np.searchsorted(bounds, s, side='left') - 1, 0, len(bounds) - 1)]
        lo = np.minimum(lo, s)
        half = 0.5 * self.curvature_chord_m
        eps = 1e-9
        # curvature at every vertex: the direction change across a chord centred on it,
        # within its leg; the span is between the two segments' middles, where their
        # directions are measured
        ia = self._segment_many(np.maximum(np.minimum(s + half, hi - eps), 0.0))
        ib = self._segment_many(np.minimum(np.maximum(s - half, lo + eps), pl.length_m))
        span = self._seg_mid[ia] - self._seg_mid[ib]
        turn = np.angle(np.exp(1j * (self._seg_heading[ia] - self._seg_heading[ib])))
        self._curvature = np.where(span > 0.0, turn / np.maximum(span, 1e-9), 0.0)
        # the same as floats, for the scalar look-ups of every cycle (curvature_at's
        # docstring); _abs_k for max_abs_curvature's slices
        self._k = self._curvature.tolist()
        self._abs_k = np.abs(self._curvature).tolist()

    @staticmethod
    def _cell(x_m, y_m):
        """The (column, row) of station_of's grid cell that holds the point (m)."""
        return math.floor(x_m / _VERTEX_CELL_M), math.floor(y_m / _VERTEX_CELL_M)

    def _matching_vertex(self, x_m, y_m, first):
        """The vertex within 1 cm of a point (m), at or after index ``first``, or None.

        Searched in the grid cells around the point, not along the whole path: the vertex
        of least squared distance (the first of equal ones), computed with the same float
        operations as the scan over every vertex, so it is the scan's answer whenever that
        answer is within 1 cm (``VERTEX_MATCH_M2``)."""
        if not (abs(x_m) < _VERTEX_GRID_MAX_M and abs(y_m) < _VERTEX_GRID_MAX_M):
            return None                 # NaN, inf or beyond the grid: the scan decides
        cx, cy = self._cell(x_m, y_m)
        px, py, cells = self._px, self._py, self._cells
        best, best_d2 = None, math.inf
        for i in sorted(j for gx in (cx - 1, cx, cx + 1) for gy in (cy - 1, cy, cy + 1)
                        for j in cells.get((gx, gy), ()) if j >= first):
            dx, dy = px[i] - x_m, py[i] - y_m
            d2 = dx * dx + dy * dy
            if d2 < best_d2:
                best, best_d2 = i, d2
        return best if best_d2 <= VERTEX_MATCH_M2 else None

    def station_of(self, x_m, y_m, from_m=None):
        """The station (m) of the path's vertex nearest to (``x_m``, ``y_m``) (m).

        A point of the path (a stop, point_creator's target) gets its own station. With
        ``from_m`` (m) the vertices at or after it are searched first, and the whole path
        only when none of them is within 1 cm: where the path passes a point twice (a
        closed track's start and end), the pass ahead is the one meant.

        A vertex within 1 cm is found in a grid of the vertices (every cycle asks for the
        target's, a vertex); only a point that is not that near one scans the path."""
        pl = self.polyline
        first = 0
        if from_m is not None:
            # the vertices at or after from_m: a tail of the ascending stations
            first = bisect.bisect_left(self._st, from_m - 1e-9)
        i = self._matching_vertex(float(x_m), float(y_m), first)
        if i is not None:
            return float(pl.stations[i])
        d2 = (pl.points[:, 0] - x_m) ** 2 + (pl.points[:, 1] - y_m) ** 2
        return float(pl.stations[int(np.argmin(d2))])

    def leg_for(self, target_xy):
        """(start, end) stations (m) of the leg the robot is on.

        The leg between the stops around the target point (x, y m; point_creator's
        target): the end is the first stop at or after the target, the start the stop
        before it; the whole path without stops or without a target (None)."""
        if target_xy is None or not len(self.stop_stations):
            return 0.0, self.length_m
        from_m = None if self.station_m is None else self.station_m - self.behind_m
        cached = self._target_station
        # the target is rebuilt from each answer, so "the same" is to a micrometre
        if (cached is not None and from_m is not None and cached[1] >= from_m - 1e-9
                and abs(cached[0][0] - target_xy[0]) < 1e-6
                and abs(cached[0][1] - target_xy[1]) < 1e-6):
            s = cached[1]                   # the same target, still ahead: the same vertex
        else:
            s = self.station_of(*target_xy, from_m=from_m)
            self._target_station = (tuple(target_xy), s)
        # the first stop at or after the target (within a micrometre) and the one before
        i = bisect.bisect_left(self._stops, s - 1e-6)
        return (self._stops[i - 1] if i > 0 else 0.0,
                self._stops[i] if i < len(self._stops) else self.length_m)

    def horizon_for(self, target_xy):
        """The station (m) of the stop the robot heads for (the end of :meth:`leg_for`)."""
        return self.leg_for(target_xy)[1]

    def reset(self):
        """Forget the station: the next :meth:`preview` searches the whole path."""
        self.station_m = None
        self._target_station = None

    @property
    def length_m(self):
        """The path's length (m)."""
        return self.polyline.length_m

    def _segment_many(self, stations):
        return np.clip(np.searchsorted(self.polyline.stations, stations, side='right') - 1,
                       0, len(self._seg_heading) - 1)

    def _heading_many(self, stations):
        return self._seg_heading[self._segment_many(stations)]

    def point_at(self, station_m):
        """The path's point (x, y) at arc length ``station_m`` (m), clamped to the path."""
        pl = self.polyline
        s = min(max(float(station_m), 0.0), pl.length_m)
        i = min(max(bisect.bisect_right(self._st, s) - 1, 0), len(pl._len) - 1)
        t = (s - pl.stations[i]) / pl._len[i]
        return (float(pl.points[i, 0] + t * pl._d[i, 0]),
                float(pl.points[i, 1] + t * pl._d[i, 1]))

    def heading_at(self, station_m):
        """The direction (rad, ENU) of the segment at arc length ``station_m`` (m)."""
        return float(self._heading_many(np.array([float(station_m)]))[0])

    def curvature_at(self, station_m):
        """Curvature (1/m, left positive) at arc length ``station_m`` (m).

        Interpolated between the vertices, as numpy.interp does it (slope times the
        offset from the vertex before, plus its value: the same float operations, so the
        same result to the bit on x86-64, tested) but without its dispatch, which cost more
        than the look-up; the tracker asks for it several times a cycle. NaN gives NaN, as
        from numpy.interp."""
        st, k = self._st, self._k
        s = min(max(float(station_m), 0.0), self.polyline.length_m)
        if s != s:
            return s
        j = bisect.bisect_right(st, s) - 1          # >= 0: s >= 0 = st[0]
        if j >= len(st) - 1:
            return k[-1]
        if st[j] == s:
            return k[j]
        return (k[j + 1] - k[j]) / (st[j + 1] - st[j]) * (s - st[j]) + k[j]

    def max_abs_curvature(self, from_m, to_m):
        """The largest |curvature| (1/m) between two arc lengths (m), ends included."""
        lo, hi = sorted((float(from_m), float(to_m)))
        # the vertices in [lo, hi]: a slice of the ascending stations
        inside = self._abs_k[bisect.bisect_left(self._st, lo):bisect.bisect_right(self._st, hi)]
        ends = max(abs(self.curvature_at(lo)), abs(self.curvature_at(hi)))
        return float(max(max(inside, default=0.0), ends))

    def point_at_distance(self, x_m, y_m, from_station_m, distance_m, until_m=math.inf):
        """The first path point beyond a station at a distance from a point (x, y in m).

        Beyond ``from_station_m`` (m), ``distance_m`` (m) from (``x_m``, ``y_m``): found on
        the vertices and refined on the segment; the point at ``until_m`` (the path's
        end by default) when all of the path up to it is nearer."""
        pl = self.polyline
        i0 = min(max(bisect.bisect_right(self._st, from_station_m) - 1, 0), len(pl._len) - 1)
        last = (len(pl.points) if math.isinf(until_m)
                else bisect.bisect_right(self._st, until_m + 1e-9))
        pts = pl.points[i0 + 1:last]
        d = np.hypot(pts[:, 0] - x_m, pts[:, 1] - y_m)
        beyond = np.nonzero(d >= distance_m)[0]
        if not len(beyond):
            return self.point_at(until_m)
        j = i0 + int(beyond[0])                # segment j ends at the first vertex beyond
        a, seg = pl.points[j], pl._d[j]
        # |a + t seg - p| = distance on the segment: the larger root of a quadratic
        w = a - np.array([x_m, y_m])
        qa = float(seg @ seg)
        qb = 2.0 * float(w @ seg)
        qc = float(w @ w) - distance_m ** 2
        disc = max(qb * qb - 4.0 * qa * qc, 0.0)
        t = min(max((-qb + math.sqrt(disc)) / (2.0 * qa), 0.0), 1.0)
        return float(a[0] + t * seg[0]), float(a[1] + t * seg[1])

    def _leg_range(self, horizon_m=math.inf, floor_m=-math.inf):
        """The (first, end) segment indices of the leg [``floor_m``, ``horizon_m``] (m).

        The segments that start before the horizon and end after the floor, found by
        bisection (the stations ascend) instead of a scan per cycle; first >= end when
        there is none."""
        st = self._st       # st[1:] and st[:-1] searched in place
        return (bisect.bisect_right(st, floor_m + 1e-9, 1) - 1,
                bisect.bisect_left(st, horizon_m - 1e-9, 0, max(len(st) - 1, 0)))

    def _leg(self, horizon_m=math.inf, floor_m=-math.inf):
        """The leg's (first, end) segment indices, all of the path's when it has none."""
        lo, hi = self._leg_range(horizon_m, floor_m)
        return (lo, hi) if lo < hi else (0, len(self.polyline.stations) - 1)

    def _window(self, station_m, horizon_m=math.inf, floor_m=-math.inf):
        """The (first, end) segment indices of the stretch around ``station_m`` (m).

        From ``behind_m`` before it to ``window_m`` after it, within the leg
        [``floor_m``, ``horizon_m``] (m); the leg's segments when none of them is there,
        all of the path's when the leg has none."""
        st = self._st       # st[1:] and st[:-1] searched in place
        lo, hi = self._leg_range(horizon_m, floor_m)
        if lo >= hi:
            return 0, len(st) - 1
        w_lo = bisect.bisect_left(st, station_m - self.behind_m, 1) - 1
        w_hi = bisect.bisect_right(st, station_m + self.window_m, 0, max(len(st) - 1, 0))
        lo2, hi2 = max(lo, w_lo), min(hi, w_hi)
        return (lo2, hi2) if lo2 < hi2 else (lo, hi)

    def _nearest(self, q, segs):
        """The nearest of the segments ``segs`` = (first, end) to the point ``q`` (x, y m).

        Returns (segment, its parameter, the point's offset (x, y m) from the segment's
        start, the distance m)."""
        lo, hi = segs
        ax, ay, dx, dy = self._ax[lo:hi], self._ay[lo:hi], self._dx[lo:hi], self._dy[lo:hi]
        qx, qy = q[0], q[1]
        wx, wy = qx - ax, qy - ay
        t = np.minimum(np.maximum((wx * dx + wy * dy) / self._len2[lo:hi], 0.0), 1.0)
        ex, ey = qx - (ax + t * dx), qy - (ay + t * dy)
        d2 = ex * ex + ey * ey
        k = int(np.argmin(d2))
        return lo + k, float(t[k]), (wx[k], wy[k]), math.sqrt(float(d2[k]))

    def project_near(self, x_m, y_m, station_m, horizon_m=math.inf, floor_m=-math.inf):
        """A map point (m) projected onto the stretch around ``station_m`` (m).

        The stretch is the one :meth:`preview` searches (``behind_m`` before the station to
        ``window_m`` after it; the whole path when it holds no segment), so a point beside
        the next swath still lands on this one; not beyond ``horizon_m`` (m, the stop
        ahead: a point past a corner lands on the corner). Returns a :class:`Projection`; unlike
        :meth:`preview` it leaves the tracker's station alone.
        """
        if not (math.isfinite(x_m) and math.isfinite(y_m) and math.isfinite(station_m)):
            raise ValueError(f'point and station must be finite, got {x_m}, {y_m}, '
                             f'{station_m}')
        seg, t, w, dist = self._nearest((float(x_m), float(y_m)),
                                        self._window(station_m, horizon_m, floor_m))
        d = self.polyline._d[seg]
        cross = d[0] * w[1] - d[1] * w[0]
        return Projection(station_m=float(self.polyline.stations[seg]
                                          + t * self.polyline._len[seg]),
                          cross_track_m=math.copysign(dist, cross) if dist > 0.0 else 0.0,
                          heading_rad=float(self._seg_heading[seg]))

    def _signed_offset(self, seg, t, w, dist, first, last):
        """The signed cross-track (m, left positive) of a point ``w`` from segment ``seg``'s
        start, at parameter ``t`` and distance ``dist``: clamped to the start of the leg's
        first segment or to the end of its last, the perpendicular distance to the
        segment's line (a robot 3 cm short of the corner it turned at is as far from the new
        leg as it is beside it, not 3 cm off)."""
        d, ln = self.polyline._d[seg], self.polyline._len[seg]
        cross = float(d[0] * w[1] - d[1] * w[0])
        if (t <= 0.0 and seg == first) or (t >= 1.0 and seg == last):
            return cross / ln
        return math.copysign(dist, cross) if dist > 0.0 else 0.0

    def preview(self, x_m, y_m, theta_rad, horizon_m=math.inf, floor_m=-math.inf):
        """The :class:`PathPreview` of a pose (m, m, rad); updates the station.

        ``floor_m``, ``horizon_m``: the leg the robot is on (:meth:`leg_for`): the robot is
        projected onto it alone, and the preview's look-ups stay short of its end."""
        if not (math.isfinite(x_m) and math.isfinite(y_m) and math.isfinite(theta_rad)):
            raise ValueError(f'pose must be finite, got {x_m}, {y_m}, {theta_rad}')
        pl = self.polyline
        q = (float(x_m), float(y_m))
        horizon = min(float(horizon_m), pl.length_m)
        # the robot's whole leg: searched at the start, and when the window lost it
        everything = self._leg(horizon, floor_m)
        segs = (everything if self.station_m is None
                else self._window(self.station_m, horizon, floor_m))
        seg, t, w, dist = self._nearest(q, segs)
        if dist > RELOCK_DISTANCE_M and segs[1] - segs[0] < everything[1] - everything[0]:
            seg, t, w, dist = self._nearest(q, everything)
        station = float(pl.stations[seg] + t * pl._len[seg])
        self.station_m = station
        return PathPreview(
            x_m=float(x_m), y_m=float(y_m), theta_rad=float(theta_rad), station_m=station,
            cross_track_m=self._signed_offset(seg, t, w, dist, everything[0],
                                              everything[1] - 1),
            heading_error_rad=wrap_angle(float(self._seg_heading[seg]) - theta_rad),
            curvature_1pm=self.curvature_at(station), length_m=pl.length_m, tracker=self,
            horizon_m=horizon, floor_m=float(floor_m))
