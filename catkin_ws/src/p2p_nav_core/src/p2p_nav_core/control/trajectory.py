"""Trajectory points for the controller: the authors' point_creator algorithm.

:class:`PointTracker` keeps a window of the next ``arrlength`` points of a track (map
frame, metres). Each :meth:`PointTracker.update` with the robot pose (x, y, theta):

1. Distance d to the *target* = the FIRST point of the window.
2. The window advances (its first point is dropped and the next track point appended):

   * while the robot is within ``d_switch`` of the target (d < d_switch). All points
     inside the circle are skipped in the same call, so after a call the target is at
     least ``d_switch`` away. The authors' point_creator dropped one point per call
     (``max_advance_per_call`` 1), which lets the target fall inside the circle on dense
     tracks and caps how fast it moves on: one track spacing per call (1.8 cm x 20 Hz =
     0.36 m/s on their tracks; their loop called faster than that, docs/twin.md);
   * once, when the distance has "not changed" for ``d_e_switch`` consecutive calls: a call
     counts as unchanged when |d - d_previous| <= ``d_e_tol_m`` (1 mm by default: the
     robot is stuck or not moving) and the heading did not change by more than
     :data:`STAGNANT_TURN_RAD` either (a robot turning in place at a corner is not
     stuck). The first call on a target (also the call that advanced to it) gives the
     reference distance; the ``d_e_switch``-th consecutive unchanged call
     after it advances, and the count restarts. Stagnation never drops the LAST point of the
     track: only reaching it completes the track (with ``end_tolerance_m``, a stall within
     ``d_switch`` of it, short of its end line, does: the robot cannot get any closer).

3. The errors of paper eq. 1, the world offset to the target rotated into the robot frame::

       x_e =  cos(theta) (X_r - X) + sin(theta) (Y_r - Y)     (ahead)
       y_e = -sin(theta) (X_r - X) + cos(theta) (Y_r - Y)     (left)

   and ``theta_e`` = bearing from the robot to the window's LAST point (the look-ahead
   point; near the end of the track the window shrinks, so that is the track's last point)
   minus theta, wrapped to (-pi, pi]. Bearings are ENU (0 = east, CCW positive).

Start anywhere (:func:`nearest_ahead`, :meth:`PointTracker.lock_on`): instead of point 0
the tracker can start from the track point nearest to the robot among those whose track
direction is within ``max_heading_diff_rad`` (90 deg) of the robot's heading, so a robot
placed mid-line, or a point_creator restarted mid-run, drives on instead of back to the start, and a
robot on the return leg of a U-shaped track picks that leg, not the nearer outward one.

End of the track: when the robot comes within ``d_switch`` of the track's last point (the
authors' rule), or, with ``end_tolerance_m`` set, when it is no more than that far before
the last point along the track's last segment (or past it: the end is a line across the
track, so a robot off to one side still finishes), the tracker is complete
(:attr:`PointTracker.complete`) and :meth:`update` raises :class:`TrackComplete` from
then on (also on the call that completes it), until :meth:`reset`.

Corners (``corner_angle_rad`` set): a corner is a vertex of the track simplified by
Douglas-Peucker (shapely, tolerance ``corner_simplify_m``) where the direction turns by more
than ``corner_angle_rad`` (:func:`find_corners`): a 90 deg corner, or each end of the short
link between two parallel lines. A corner is a stop, like the last point: the window ends at
it (the look-ahead does not cut it), it is reached by the same end-line rule across its
incoming direction (or the stall rule), and then the target moves on to the next leg, so
the heading error jumps by the corner's angle and the robot turns in place
(:class:`p2p_nav_core.control.pivot.PivotTurn`, odometry_source) before it drives on. Without
``corner_angle_rad`` the window runs through corners, cutting them by an arc as the
authors' tracker did.
"""
import bisect
import math
from typing import NamedTuple

import numpy as np
from shapely.geometry import LineString

from p2p_nav_core.geo.angles import wrap_angle
from p2p_nav_core.geo.polyline import DEFAULT_CHORD_M, chord_directions

DEFAULT_ARRLENGTH = 30
DEFAULT_D_SWITCH_M = 0.5
DEFAULT_D_E_SWITCH = 100
DEFAULT_D_E_TOL_M = 0.001
DEFAULT_MAX_HEADING_DIFF_RAD = math.pi / 2
#: Where the tracker starts: ``first`` = point 0 (the authors' rule), ``nearest`` = at the
#: first call, the nearest point ahead of the robot (:func:`nearest_ahead`).
START_AT = ('first', 'nearest')
DEFAULT_CORNER_ANGLE_RAD = 0.785          # 45 deg
DEFAULT_CORNER_SIMPLIFY_M = 0.05
#: point_creator's ``~end_tolerance_m``: the last point is reached this far before it along
#: the track [m] (the rest is the robot's stop: 0.2 m/s for ~0.25 s of cycle, drive and
#: motor lag; docs/interfaces.md). :class:`PointTracker`'s own default is None (the
#: authors' rule).
DEFAULT_END_TOLERANCE_M = 0.05
#: point_creator's ``~max_advance_per_call``: at most this many points dropped per call
#: [points]; 0 = no limit (every point within d_switch at once), 1 = the authors' rule.
DEFAULT_MAX_ADVANCE_PER_CALL = 0
#: A call whose heading changed by more than this (rad) is progress, not stagnation.
STAGNANT_TURN_RAD = 0.01


class TrackComplete(Exception):
    """The last point of the track has been reached: there is no target any more."""


class TrackingErrors(NamedTuple):
    """Errors of paper eq. 1 in the robot frame (m, m, rad)."""

    x_e: float
    y_e: float
    theta_e: float


def tracking_errors(x, y, theta, target_xy, lookahead_xy):
    """Paper eq. 1 for the target, and the heading error to the look-ahead point.

    ``x``, ``y``: the robot (m) and ``theta`` its heading (rad, ENU); ``target_xy``,
    ``lookahead_xy``: (x, y) points (m). Returns :class:`TrackingErrors`.
    """
    dx = target_xy[0] - x
    dy = target_xy[1] - y
    c, s = math.cos(theta), math.sin(theta)
    x_e = c * dx + s * dy
    y_e = -s * dx + c * dy
    bearing = math.atan2(lookahead_xy[1] - y, lookahead_xy[0] - x)
    return TrackingErrors(x_e, y_e, wrap_angle(bearing - theta))


def authors_axes(errors):
    """Eq. 1 as the authors' point_creator computed it: x_e and y_e in their axes.

    Their GetPoint request carried the yaw of their IMU driver, 0 at north and CCW
    positive (the Razor's), and point_creator.cpp used it both in eq. 1's rotation and
    against its bearing ``-atan2(dX, dY)``, which is also north-based: so theta_e was
    right, but eq. 1 rotated by a yaw 90 deg short of the ENU heading. Its "x_e" was the
    target's offset to the RIGHT of the robot and its "y_e" the target's distance ahead:
    (x_e, y_e) = (-y_e, x_e) of the ENU eq. 1. Their field logs show it: in every run the
    speed follows the robot's left offset e as v = v_r + k1 e (intercept about v_r, slope
    0.16-0.72 for k1 0.2-0.6, correlation 0.64-0.86; docs/twin.md), which eq. 5's
    k1 sat(x_e) does with this x_e and cannot with the ENU one."""
    return TrackingErrors(-errors.y_e, errors.x_e, errors.theta_e)


def paper_axes(errors):
    """The inverse of :func:`authors_axes`: errors in the authors' axes back to eq. 1's.

    ``errors``: anything with ``x_e``, ``y_e`` and ``theta_e`` (a GetPoint answer)."""
    return TrackingErrors(errors.y_e, -errors.x_e, errors.theta_e)


class LockOn(NamedTuple):
    """Where :func:`nearest_ahead` starts the tracker, and why."""

    index: int                  # the point the tracker starts from
    nearest: int                # the nearest candidate point
    distance_m: float           # from the robot to ``nearest``
    heading_diff_rad: float     # track direction at ``nearest`` minus the robot heading
    behind: bool                # ``nearest`` lay behind the robot: started one further
    candidates: int             # points whose track direction is within the limit


def _check_points(points_xy):
    pts = np.asarray(points_xy, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 1:
        raise ValueError(f'points_xy must be an (N >= 1, 2) array, got shape {pts.shape}')
    if not np.all(np.isfinite(pts)):
        raise ValueError('points_xy must be finite')
    return pts


def nearest_ahead(points_xy, x, y, theta, max_heading_diff_rad=DEFAULT_MAX_HEADING_DIFF_RAD,
                  chord_m=DEFAULT_CHORD_M):
    """The track point to start tracking from for a robot at (x, y, theta); None if none.

    ``points_xy``: (N, 2) m; ``x``, ``y`` (m), ``theta`` (rad, ENU): the robot. The
    candidates are the points whose track direction (towards the track ``chord_m`` ahead:
    :func:`p2p_nav_core.geo.polyline.chord_directions`) differs from ``theta`` by at most
    ``max_heading_diff_rad``: a robot on the return leg of a U does not take the outward
    leg, however near, and a robot facing against the whole track gets None (no point
    ahead: the caller keeps point 0). Of the candidates the nearest one is taken; when it
    lies behind the robot (its offset from the robot points against its track direction)
    the start is the next point, so the robot is never sent back. The tracker's own
    d_switch rule then skips every point within d_switch of the robot, so the first target
    is the first point ahead at least d_switch away, the target it would have had driving
    there from point 0 (with ``max_advance_per_call`` set, one or so point per call
    towards it). Returns :class:`LockOn`.
    """
    pts = _check_points(points_xy)
    if not all(math.isfinite(v) for v in (x, y, theta)):
        raise ValueError(f'pose must be finite, got x={x}, y={y}, theta={theta}')
    if len(pts) < 2:
        return LockOn(0, 0, math.hypot(pts[0, 0] - x, pts[0, 1] - y), 0.0, False, 1)
    _back, ahead = chord_directions(pts, chord_m)
    diff = np.arctan2(ahead[:, 1], ahead[:, 0]) - theta
    diff = np.arctan2(np.sin(diff), np.cos(diff))          # wrapped to [-pi, pi]
    cand = np.nonzero(np.abs(diff) <= max_heading_diff_rad + 1e-12)[0]
    n_cand = int(len(cand))
    if len(cand) > 1:
        # the last point only when it is the one candidate: on a closed loop a robot at
        # the start is as near to the end, and locking on to it would end the run at once;
        # a robot past the end of an open line still ends it (the point before is behind)
        cand = cand[cand != len(pts) - 1]
    if len(cand) == 0:
        return None
    dist = np.hypot(pts[cand, 0] - x, pts[cand, 1] - y)
    k = int(cand[int(np.argmin(dist))])
    off = pts[k] - (x, y)
    behind = bool(off[0] * ahead[k, 0] + off[1] * ahead[k, 1] < 0.0)
    index = min(k + 1, len(pts) - 1) if behind else k
    return LockOn(index, k, float(np.min(dist)), float(diff[k]), behind, n_cand)


def end_direction(pts):
    """The unit direction of a track into its last point, None without one.

    Over a chord (:func:`p2p_nav_core.geo.polyline.chord_directions`), not the last
    segment: on a dense taught track a 2 cm wiggle of the last point would tilt a
    one-segment end line by tens of degrees, and a repeated last point has no segment."""
    if len(pts) < 2:
        return None
    try:
        back, _ahead = chord_directions(pts)
    except ValueError:                      # a track without length
        return None
    d = back[-1]
    return d if np.all(np.isfinite(d)) and math.hypot(d[0], d[1]) > 0.5 else None


class Corner(NamedTuple):
    """A corner of a track (:func:`find_corners`)."""

    index: int                  # the corner's point in the track
    turn_rad: float             # the direction change there, CCW positive
    direction_in: tuple         # unit (x, y) direction of the leg into the corner


def find_corners(points_xy, angle_rad=DEFAULT_CORNER_ANGLE_RAD,
                 simplify_m=DEFAULT_CORNER_SIMPLIFY_M):
    """The corners of a track: where its direction turns by more than ``angle_rad``.

    ``points_xy``: (N, 2) m; ``angle_rad`` in (0, pi); ``simplify_m`` (m) > 0. The track is
    simplified by Douglas-Peucker (shapely's ``simplify``, which keeps a subset of the
    original points), so the digitising noise of a taught track and the many small steps
    of a smooth curve merge into straight legs; a vertex of the simplified track where the
    legs turn by more than ``angle_rad`` is a corner. A curve of radius R simplifies to
    legs turning by about 2 sqrt(2 simplify_m / R) each: with 0.05 m and 45 deg only curves
    tighter than about 0.65 m become corners, so the authors' slinger tracks have none.
    Returns a list of :class:`Corner` in track order.
    """
    pts = _check_points(points_xy)
    if not (math.isfinite(angle_rad) and 0.0 < angle_rad < math.pi):
        raise ValueError(f'angle_rad must be in (0, pi), got {angle_rad!r}')
    if not (math.isfinite(simplify_m) and simplify_m > 0.0):
        raise ValueError(f'simplify_m must be a finite number > 0 (m), got {simplify_m!r}')
    if len(pts) < 3:
        return []
    simple = np.asarray(LineString(pts).simplify(simplify_m, preserve_topology=False).coords)
    # the simplified vertices are original points, in order: find their indices
    index, j = [], 0
    for c in simple:
        while j < len(pts) and not (pts[j, 0] == c[0] and pts[j, 1] == c[1]):
            j += 1
        if j == len(pts):               # cannot happen with shapely's Douglas-Peucker
            raise ValueError('simplified track vertex not among the track points')
        index.append(j)
    corners = []
    for k in range(1, len(simple) - 1):
        a, b = simple[k] - simple[k - 1], simple[k + 1] - simple[k]
        na, nb = math.hypot(a[0], a[1]), math.hypot(b[0], b[1])
        if na < 1e-9 or nb < 1e-9:
            continue
        turn = math.atan2(a[0] * b[1] - a[1] * b[0], a[0] * b[0] + a[1] * b[1])
        if abs(turn) > angle_rad and 0 < index[k] < len(pts) - 1:
            corners.append(Corner(index[k], turn, (float(a[0] / na), float(a[1] / na))))
    return corners


class PointTracker:
    """A window of the next ``arrlength`` track points (see the module doc).

    ``points_xy``: the track, (N, 2) metres in the map frame; ``d_switch`` (m);
    ``d_e_switch``: a number of calls; ``d_e_tol_m`` (m); ``end_tolerance_m`` (m, or None
    for the authors' end within ``d_switch``): why a clean end needs it: within d_switch
    (0.5 m) the robot stopped 0.4 m short of the end of every line. ``corner_angle_rad``
    (rad, or None: no corners, the authors' tracker) and ``corner_simplify_m`` (m): the
    corners where the robot stops and turns (module doc, :func:`find_corners`).
    ``max_advance_per_call``: at most this many points dropped per :meth:`update` by the
    d_switch and stagnation rules (0: no limit; 1: the authors' point_creator).
    ``authors_axes``: :meth:`update` returns eq. 1 in the authors' axes
    (:func:`authors_axes`; False: the paper's). ``start_at``: ``'first'`` starts at point 0;
    ``'nearest'`` locks on (:meth:`lock_on`) at the first call after creation or
    :meth:`reset`: :meth:`lock_on_first_call`, which :meth:`update` makes itself and
    point_creator makes first to log the LockOn.
    """

    def __init__(self, points_xy, arrlength=DEFAULT_ARRLENGTH, d_switch=DEFAULT_D_SWITCH_M,
                 d_e_switch=DEFAULT_D_E_SWITCH, d_e_tol_m=DEFAULT_D_E_TOL_M,
                 end_tolerance_m=None, corner_angle_rad=None,
                 corner_simplify_m=DEFAULT_CORNER_SIMPLIFY_M,
                 max_advance_per_call=DEFAULT_MAX_ADVANCE_PER_CALL, authors_axes=False,
                 start_at='first'):
        pts = _check_points(points_xy)
        self.authors_axes = bool(authors_axes)
        if start_at not in START_AT:
            raise ValueError(f'start_at must be one of {", ".join(START_AT)}, got '
                             f'{start_at!r}')
        self.start_at = start_at
        if isinstance(max_advance_per_call, bool) or \
                int(max_advance_per_call) != max_advance_per_call or max_advance_per_call < 0:
            raise ValueError(f'max_advance_per_call must be an integer >= 0 (points; 0 = no '
                             f'limit), got {max_advance_per_call!r}')
        self.max_advance_per_call = int(max_advance_per_call)
        if isinstance(arrlength, bool) or int(arrlength) != arrlength or arrlength < 1:
            raise ValueError(f'arrlength must be an integer >= 1, got {arrlength!r}')
        if not (math.isfinite(d_switch) and d_switch > 0.0):
            raise ValueError(f'd_switch must be a finite number > 0 (m), got {d_switch!r}')
        if isinstance(d_e_switch, bool) or int(d_e_switch) != d_e_switch or d_e_switch < 1:
            raise ValueError(f'd_e_switch must be an integer >= 1 (calls), got {d_e_switch!r}')
        if not (math.isfinite(d_e_tol_m) and d_e_tol_m >= 0.0):
            raise ValueError(f'd_e_tol_m must be a finite number >= 0 (m), got {d_e_tol_m!r}')
        if end_tolerance_m is not None and not (math.isfinite(end_tolerance_m)
                                                and end_tolerance_m >= 0.0):
            raise ValueError(f'end_tolerance_m must be a finite number >= 0 (m) or None, got '
                             f'{end_tolerance_m!r}')
        self.points = pts
        self.end_tolerance_m = None if end_tolerance_m is None else float(end_tolerance_m)
        # the direction of the last segment (the end line is across it); a one-point track
        # has none and keeps the d_switch rule
        self._end_dir = end_direction(pts)
        self.corner_angle_rad = None if not corner_angle_rad else float(corner_angle_rad)
        self.corners = ([] if self.corner_angle_rad is None else
                        find_corners(pts, self.corner_angle_rad, corner_simplify_m))
        # the stops: every corner, then the last point (its index is len - 1)
        self._stops = np.array([c.index for c in self.corners] + [len(pts) - 1])
        self._stop_list = self._stops.tolist()      # searched by bisect at every step
        self._corner_dirs = {c.index: np.array(c.direction_in) for c in self.corners}
        self.arrlength = int(arrlength)
        self.d_switch = float(d_switch)
        self.d_e_switch = int(d_e_switch)
        self.d_e_tol_m = float(d_e_tol_m)
        self.reset()

    def reset(self):
        """Back to the first point of the track (start_at ``nearest``: locks on again)."""
        self._lock_pending = self.start_at == 'nearest'
        self._index = 0
        self._complete = False
        self._same = 0
        self._d_prev = None
        self._theta_prev = None

    def lock_on_first_call(self, x, y, theta):
        """With start_at ``nearest``, :meth:`lock_on` at the first call: (now, its LockOn).

        ``now`` is True at the first call after creation or :meth:`reset` only (its LockOn
        may be None: no point ahead); every other call, and every call with start_at
        ``first``, returns (False, None)."""
        if not self._lock_pending:
            return False, None
        self._lock_pending = False
        return True, self.lock_on(x, y, theta)

    def lock_on(self, x, y, theta, max_heading_diff_rad=DEFAULT_MAX_HEADING_DIFF_RAD):
        """Start from the point :func:`nearest_ahead` gives for the pose instead of point 0.

        ``x``, ``y`` (m), ``theta`` (rad, ENU): the robot. Returns its :class:`LockOn`, or
        None (no point ahead; the tracker stays where it was). The stagnation count
        restarts; the next :meth:`update` applies the d_switch rule from there.
        """
        lock = nearest_ahead(self.points, x, y, theta, max_heading_diff_rad)
        if lock is not None and not self._complete:
            self._index = lock.index
            self._same = 0
            self._d_prev = None
        return lock

    def set_points(self, points_xy):
        """Replace the track by one of as many points (a shifted copy), keeping the target.

        ``points_xy``: (N, 2) m, N the current number of points. The target index, the
        stagnation count and completion stay: the target moves with its point, no point is
        searched again (point_creator's live ``~line_offset_m``).
        """
        pts = _check_points(points_xy)
        if pts.shape != self.points.shape:
            raise ValueError(f'points_xy must keep the shape {self.points.shape}, got '
                             f'{pts.shape}')
        self.points = pts
        # the corners stay where they were: a sideways shift keeps the legs' directions
        self._end_dir = end_direction(pts)

    # --- state -----------------------------------------------------------------------
    @property
    def complete(self):
        """True once the last point has been reached."""
        return self._complete

    @property
    def index(self):
        """Index in ``points`` of the current target (the window's first point)."""
        return self._index

    @property
    def target(self):
        """(x, y) of the current target; after completion the track's last point."""
        return tuple(float(c) for c in self.points[self._index])

    @property
    def next_stop_index(self):
        """Index of the next stop at or after the target: a corner or the last point."""
        return self._stop_list[bisect.bisect_left(self._stop_list, self._index)]

    def stop_direction(self, index):
        """Unit (x, y) direction into the stop at ``index``; its end line is across it.

        None for the last point of a track without a direction."""
        d = self._corner_dirs.get(index)
        if d is None and index == len(self.points) - 1:
            d = self._end_dir
        return None if d is None else (float(d[0]), float(d[1]))

    @property
    def stops(self):
        """Every stop, [(index, direction or None)], the last point last."""
        return [(int(i), self.stop_direction(int(i))) for i in self._stops]

    @property
    def lookahead_index(self):
        """Index of the window's last point (the window ends at the next stop)."""
        return min(self._index + self.arrlength - 1, len(self.points) - 1,
                   self.next_stop_index)

    @property
    def lookahead(self):
        """(x, y) of the window's last point (the heading reference)."""
        return tuple(float(c) for c in self.points[self.lookahead_index])

    @property
    def window(self):
        """The points of the current window, an (M, 2) array (M <= arrlength)."""
        return self.points[self._index:self.lookahead_index + 1]

    @property
    def stagnant_calls(self):
        """Consecutive calls so far whose distance to the target did not change."""
        return self._same

    # --- update ----------------------------------------------------------------------
    def _distance(self, x, y):
        tx, ty = self.points[self._index]
        return math.hypot(tx - x, ty - y)

    def _advance(self):
        self._index += 1
        self._same = 0
        self._d_prev = None

    def _is_last(self):
        return self._index == len(self.points) - 1

    def _at_stop(self):
        return self._index == self.next_stop_index

    def remaining_to_stop_m(self, x, y):
        """How far (m) the robot at (x, y) is before the next stop, along its direction.

        Negative once past it, NaN without a direction."""
        i = self.next_stop_index
        d = self.stop_direction(i)
        if d is None:
            return float('nan')
        sx, sy = self.points[i]
        return -float((x - sx) * d[0] + (y - sy) * d[1])

    def remaining_m(self, x, y):
        """How far (m) the robot at (x, y) is before the last point, along the track.

        Measured along the last segment's direction, negative once past the point; NaN
        without a direction (a one-point track)."""
        if self._end_dir is None:
            return float('nan')
        ex, ey = self.points[-1]
        return -float((x - ex) * self._end_dir[0] + (y - ey) * self._end_dir[1])

    def _reached_stop(self, d, x, y):
        """Whether the target, a stop (a corner or the last point), counts as reached
        (module docstring)."""
        if self.end_tolerance_m is None or self.stop_direction(self._index) is None:
            return d < self.d_switch
        return self.remaining_to_stop_m(x, y) <= self.end_tolerance_m

    def update(self, x, y, theta):
        """Advance the window for the pose and return :class:`TrackingErrors`.

        ``x``, ``y``: the robot (m); ``theta``: its heading (rad, ENU). Raises
        :class:`TrackComplete` when the last point is (or was) reached, and ``ValueError``
        for a non-finite pose (the state is then left unchanged).
        """
        if not all(math.isfinite(v) for v in (x, y, theta)):
            raise ValueError(f'pose must be finite, got x={x}, y={y}, theta={theta}')
        if self._complete:
            raise TrackComplete('the last point of the track was already reached')
        if self._lock_pending:
            self.lock_on_first_call(x, y, theta)
        d = self._distance(x, y)
        first = self._index
        turned = (self._theta_prev is not None
                  and abs(wrap_angle(theta - self._theta_prev)) > STAGNANT_TURN_RAD)
        self._theta_prev = theta
        if d >= self.d_switch and not self._at_stop():
            if self._d_prev is not None and abs(d - self._d_prev) <= self.d_e_tol_m \
                    and not turned:
                self._same += 1
            else:
                self._same = 0
            self._d_prev = d
            if self._same >= self.d_e_switch:
                self._advance()
                d = self._distance(x, y)
        if self._at_stop() and self.end_tolerance_m is not None and d < self.d_switch:
            # within d_switch of a stop but short of its end line: a robot that cannot
            # move any more (its speed cap in the DAC dead band) gets past it after
            # d_e_switch calls without progress, as the authors' rule would have
            if self._d_prev is not None and abs(d - self._d_prev) <= self.d_e_tol_m \
                    and not turned:
                self._same += 1
            else:
                self._same = 0
            self._d_prev = d
            if self._same >= self.d_e_switch and not self._reached_stop(d, x, y):
                if self._is_last():
                    self._complete = True
                    raise TrackComplete(
                        f'stalled {d:.3f} m from the last point of the track (within '
                        f'd_switch {self.d_switch:g} m, {self.d_e_switch} calls without '
                        f'progress), {self.remaining_m(x, y):.3f} m short of its end line')
                self._advance()                 # past the corner it cannot reach
                d = self._distance(x, y)
        while True:
            if self._at_stop():
                if not self._reached_stop(d, x, y):
                    break
                if not self._is_last():         # a corner: on to the next leg
                    self._advance()
                    d = self._distance(x, y)
                    continue
                self._complete = True
                if self.end_tolerance_m is None or self._end_dir is None:
                    raise TrackComplete('reached the last point of the track '
                                        f'({d:.3f} m < d_switch {self.d_switch:g} m)')
                raise TrackComplete(
                    f'reached the last point of the track ({self.remaining_m(x, y):+.3f} m '
                    f'before it along the track, end_tolerance_m {self.end_tolerance_m:g}; '
                    f'{d:.3f} m from it)')
            if d >= self.d_switch:
                break
            if self.max_advance_per_call and \
                    self._index - first >= self.max_advance_per_call:
                break           # the authors' rule: the rest at the next calls
            self._advance()
            d = self._distance(x, y)
        if self._d_prev is None:
            self._d_prev = d
        lookahead = self.lookahead
        direction = self.stop_direction(self._index) if self._at_stop() else None
        if direction is not None and (self.end_tolerance_m is not None
                                      or not self._is_last()):
            # aiming at the stop itself would swing the heading error as the robot closes
            # in on it (a 2 cm offset 5 cm short is 22 deg): aim along the track beyond it
            lookahead = (float(self.points[self._index][0] + self.d_switch * direction[0]),
                         float(self.points[self._index][1] + self.d_switch * direction[1]))
        e = tracking_errors(x, y, theta, self.points[self._index], lookahead)
        return authors_axes(e) if self.authors_axes else e
