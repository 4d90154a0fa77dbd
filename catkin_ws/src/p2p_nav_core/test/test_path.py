"""PathTracker / PathPreview: where the robot is on the path, worked out by hand."""
import bisect
import math
import platform

import numpy as np
import pytest

from p2p_nav_core.control.path import PathTracker


def line(length_m=10.0, spacing_m=0.02, y_m=0.0):
    s = np.linspace(0.0, length_m, int(round(length_m / spacing_m)) + 1)
    return np.column_stack([s, np.full_like(s, y_m)])


def arc(radius_m, n=600):
    th = np.linspace(-math.pi / 2, math.pi / 2, n)
    return np.column_stack([radius_m * np.cos(th), radius_m * np.sin(th)])


def test_straight_line_station_offset_and_heading_error():
    p = PathTracker(line()).preview(2.0, 0.1, 0.1)
    assert p.station_m == pytest.approx(2.0)
    assert p.cross_track_m == pytest.approx(0.1)            # left of the path: positive
    assert p.heading_error_rad == pytest.approx(-0.1)       # path east, robot 0.1 rad left
    assert p.curvature_1pm == pytest.approx(0.0, abs=1e-9)
    assert p.remaining_m == pytest.approx(8.0)
    right = PathTracker(line()).preview(3.0, -0.2, 0.0)
    assert right.cross_track_m == pytest.approx(-0.2)


def test_robot_frame_and_goal_point():
    p = PathTracker(line()).preview(2.0, -0.3, 0.0)
    # the goal 0.5 m from the robot on the path: ahead sqrt(0.5^2 - 0.3^2) = 0.4, left 0.3
    ahead, left = p.point_ahead(0.5)
    assert ahead == pytest.approx(0.4, abs=1e-9)
    assert left == pytest.approx(0.3, abs=1e-9)
    # the robot turned 90 deg left: the same goal is to its right
    q = PathTracker(line()).preview(2.0, -0.3, math.pi / 2)
    a2, l2 = q.point_ahead(0.5)
    assert (a2, l2) == pytest.approx((0.3, -0.4), abs=1e-9)
    # past the end: the end point
    end = PathTracker(line()).preview(9.9, 0.0, 0.0).point_ahead(2.0)
    assert end == pytest.approx((0.1, 0.0), abs=1e-9)


def test_curvature_of_an_arc_is_one_over_the_radius():
    t = PathTracker(arc(2.0))
    p = t.preview(2.1, 0.0, math.pi / 2)                  # 0.1 m outside, i.e. right of it
    assert p.cross_track_m == pytest.approx(-0.1, abs=1e-3)
    assert p.curvature_1pm == pytest.approx(0.5, rel=0.01)  # CCW: left, positive
    assert t.max_abs_curvature(0.0, t.length_m) == pytest.approx(0.5, rel=0.01)
    cw = PathTracker(arc(2.0)[::-1])
    assert cw.curvature_at(3.0) == pytest.approx(-0.5, rel=0.01)


def test_curvature_look_ups_are_numpy_interp_to_the_bit():
    # curvature_at interpolates as numpy.interp does, without its dispatch: the same
    # floats at vertices, between them, at both ends and beyond them (clamped); the
    # largest |curvature| of a span is the slice's and the two ends' largest. To the bit
    # on x86-64; elsewhere numpy's C may fuse the multiply-add, a last bit apart.
    def exact(v):
        return v if platform.machine() in ('x86_64', 'AMD64') else pytest.approx(v, rel=1e-15,
                                                                                 abs=1e-300)
    pts = np.vstack([arc(2.0), arc(2.0)[1:, ::-1] * [1.0, -1.0] + [0.0, 4.0]])
    t = PathTracker(pts)
    stations = np.concatenate([t.polyline.stations, np.random.default_rng(3).uniform(
        -1.0, t.length_m + 1.0, 2000), [0.0, t.length_m]])
    for s in stations:
        want = float(np.interp(min(max(s, 0.0), t.length_m), t.polyline.stations,
                               t._curvature))
        assert t.curvature_at(s) == exact(want)
    assert math.isnan(t.curvature_at(math.nan))            # as from numpy.interp
    for lo, hi in ((0.0, t.length_m), (1.0, 1.3), (3.3, 3.31), (5.0, 2.0)):
        a, b = sorted((lo, hi))
        inside = t._curvature[(t.polyline.stations >= a) & (t.polyline.stations <= b)]
        want = max(np.abs(inside).max(initial=0.0), abs(t.curvature_at(a)),
                   abs(t.curvature_at(b)))
        assert t.max_abs_curvature(lo, hi) == exact(want)


def test_a_corner_is_its_angle_over_the_chord():
    pts = np.vstack([line(5.0), line(5.0)[1:, ::-1] + [5.0, 0.0]])   # east, then north
    t = PathTracker(pts, curvature_chord_m=0.5)
    assert t.curvature_at(5.0) == pytest.approx((math.pi / 2) / 0.5, rel=0.05)
    assert t.curvature_at(4.0) == pytest.approx(0.0, abs=1e-9)
    assert t.max_abs_curvature(3.0, 4.5) == pytest.approx(0.0, abs=1e-9)


def test_the_window_keeps_the_station_on_its_own_swath():
    # a U-turn: east along y = 0, back west along y = 0.5 m
    east = line(8.0)
    west = line(8.0, y_m=0.5)[::-1]
    pts = np.vstack([east, [[8.0, 0.25]], west])
    t = PathTracker(pts)
    p = t.preview(2.0, 0.0, 0.0)
    assert p.station_m == pytest.approx(2.0)
    # 0.3 m left of the first swath: nearer to the second one, but the station stays
    p = t.preview(2.1, 0.3, 0.0)
    assert p.station_m == pytest.approx(2.1)
    assert p.cross_track_m == pytest.approx(0.3)
    # a tracker that searches the whole path takes the nearer swath
    whole = PathTracker(pts).preview(2.1, 0.3, 0.0)
    assert whole.station_m > 8.0
    t.reset()
    assert t.preview(2.1, 0.3, 0.0).station_m > 8.0


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match='window_m'):
        PathTracker(line(), window_m=0.0)
    with pytest.raises(ValueError, match='pose must be finite'):
        PathTracker(line()).preview(math.nan, 0.0, 0.0)
    with pytest.raises(ValueError):
        PathTracker([[0.0, 0.0]])


def corner_path():
    """10 m east, then 10 m north, 2 cm apart: the corner at station 10."""
    east = line(10.0)
    north = np.column_stack([np.full(500, 10.0), np.linspace(0.02, 10.0, 500)])
    return np.vstack([east, north])


def test_stops_split_the_curvature_into_legs():
    plain = PathTracker(corner_path())
    assert plain.max_abs_curvature(9.0, 11.0) > 2.0          # the corner seen as a bend
    legs = PathTracker(corner_path(), stops_xy=[(10.0, 0.0), (10.0, 10.0)])
    assert legs.stop_stations.tolist() == pytest.approx([10.0, 20.0])
    assert legs.max_abs_curvature(0.0, 20.0) == pytest.approx(0.0, abs=1e-9)


def test_the_horizon_keeps_the_preview_short_of_the_stop_ahead():
    t = PathTracker(corner_path(), stops_xy=[(10.0, 0.0), (10.0, 10.0)])
    # the target is still on the first leg: the horizon is the corner
    h = t.horizon_for((9.5, 0.0))
    assert h == pytest.approx(10.0)
    p = t.preview(9.8, 0.1, 0.0, horizon_m=h)
    assert p.station_m == pytest.approx(9.8)
    # a goal 0.6 m away would be past the corner: it is the corner itself
    assert p.point_ahead(0.6) == pytest.approx(p.to_robot(10.0, 0.0), abs=1e-9)
    assert p.point_at(12.0) == pytest.approx((10.0, 0.0))
    # a point beside the next leg projects onto the corner, not onto that leg
    assert t.project_near(10.3, 1.0, 9.8, h).station_m == pytest.approx(10.0)
    # once the target is on the next leg, so is the horizon, and the robot's station
    h2 = t.horizon_for((10.0, 0.5))
    assert h2 == pytest.approx(20.0)
    p2 = t.preview(10.02, 0.3, math.pi / 2, horizon_m=h2)
    assert p2.station_m == pytest.approx(10.3, abs=0.03)
    # 2 cm east of the north leg: right of its direction of travel, negative
    assert p2.cross_track_m == pytest.approx(-0.02, abs=0.01)


def test_after_a_turn_in_place_the_robot_is_on_the_next_leg():
    t = PathTracker(corner_path(), stops_xy=[(10.0, 0.0), (10.0, 10.0)])
    t.preview(9.9, 0.0, 0.0, t.horizon_for((9.96, 0.0)))      # approaching the corner
    # the robot stopped 3 cm short of the corner (and 1 cm south of the line) and turned
    # to face north; the target is now on the north leg: the leg is [10, 20]
    floor, horizon = t.leg_for((10.0, 0.5))
    assert (floor, horizon) == pytest.approx((10.0, 20.0))
    p = t.preview(9.97, -0.01, math.pi / 2, horizon, floor)
    assert p.station_m == pytest.approx(10.0)                      # the leg's start
    assert p.heading_error_rad == pytest.approx(0.0, abs=1e-9)     # not -90 deg
    # 3 cm west of the north leg's line, facing north: 3 cm left of it (its perpendicular
    # distance, not the 3.16 cm to the leg's first point)
    assert p.cross_track_m == pytest.approx(0.03, abs=1e-9)
    # without the floor the old leg would hold it, facing 90 deg off
    old = PathTracker(corner_path(), stops_xy=[(10.0, 0.0), (10.0, 10.0)])
    old.preview(9.9, 0.0, 0.0, 10.0)
    q = old.preview(9.97, -0.01, math.pi / 2, 20.0)
    assert q.heading_error_rad == pytest.approx(-math.pi / 2, abs=0.01)


def test_a_closed_track_keeps_its_stops_in_order():
    # a 4 x 4 m square, back to its start: the last stop is the end, not station 0
    sq = [(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0), (0.0, 0.0)]
    from p2p_nav_core.geo.polyline import resample
    pts = resample(np.array(sq), 0.02, keep=range(len(sq)))
    t = PathTracker(pts, stops_xy=sq[1:])
    assert t.stop_stations.tolist() == pytest.approx([4.0, 8.0, 12.0, 16.0])
    # the target on the last leg: the horizon is the end, and the start point counts as
    # the end once the robot is past the middle of the track
    t.preview(1.0, 3.0, -math.pi / 2)                     # on the last leg, heading south
    assert t.leg_for((0.0, 1.0)) == pytest.approx((12.0, 16.0))


def test_an_empty_leg_searches_the_whole_path_not_the_window():
    # a stop at station 0 and the target on it: leg_for gives the empty leg (0, 0); the
    # preview then projects onto the whole path, as without a leg, not onto the window
    # around the last station (5 m: 4.7 .. 7 m), which would put a robot at 7.5 m at 7 m
    xy = [(0.1 * i, 0.0) for i in range(101)]
    tr = PathTracker(xy, stops_xy=[(0.0, 0.0), (10.0, 0.0)])
    tr.preview(5.0, 0.1, 0.0)
    assert tr.leg_for((0.0, 0.0)) == (0.0, 0.0)
    p = tr.preview(7.5, 0.1, 0.0, 0.0, 0.0)
    assert p.station_m == pytest.approx(7.5)


def _scanned_station(tracker, x, y, from_m=None):
    """station_of as a scan over every vertex (the tail from from_m first), its old code."""
    pl = tracker.polyline
    if from_m is not None:
        i0 = bisect.bisect_left(pl.stations.tolist(), from_m - 1e-9)
        if i0 < len(pl.stations):
            pts = pl.points[i0:]
            d2 = (pts[:, 0] - x) ** 2 + (pts[:, 1] - y) ** 2
            k = int(np.argmin(d2))
            if d2[k] <= 1e-4:
                return float(pl.stations[i0 + k])
    d2 = (pl.points[:, 0] - x) ** 2 + (pl.points[:, 1] - y) ** 2
    return float(pl.stations[int(np.argmin(d2))])


def test_the_station_of_a_point_is_the_scans_to_the_bit():
    # station_of finds a vertex within 1 cm in a grid of 2 cm cells: the same answer as a
    # scan of every vertex, on a closed track (its end on its start), a U-turn whose legs
    # lie 1.5 cm apart, points on, near and between vertices and across cell borders
    rng = np.random.default_rng(7)
    square = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0], [0.0, 0.0]])
    closed = np.concatenate([np.linspace(square[i], square[i + 1], 201)[:-1]
                             for i in range(4)] + [square[-1:]])
    u_turn = np.concatenate([line(2.0, 0.018), line(2.0, 0.018, y_m=0.015)[::-1]])
    for path in (closed, u_turn, arc(1.3)):
        t = PathTracker(path)
        pts = t.polyline.points
        for _ in range(400):
            i = int(rng.integers(len(pts)))
            x, y = pts[i] + rng.normal(0.0, rng.choice([1e-7, 3e-3, 8e-3, 0.03]), 2)
            from_m = rng.choice([None, 0.0, float(t.polyline.stations[i]) - 0.3,
                                 t.length_m + 1.0])
            assert t.station_of(x, y, from_m=from_m) == _scanned_station(t, x, y, from_m)
        for x, y in ((1e-9, -1e-9), (0.0, 0.0), (0.01, 0.0), (0.02, 0.0), (50.0, 50.0)):
            assert t.station_of(x, y) == _scanned_station(t, x, y)
    # a closed track's shared start and end: the pass ahead of from_m
    t = PathTracker(closed)
    assert t.station_of(0.0, 0.0) == 0.0
    assert t.station_of(0.0, 0.0, from_m=10.0) == pytest.approx(t.length_m)
    # a point that is no number, or too far for the grid, finds no vertex in it: the
    # scan's answer (NaN from_m too)
    with np.errstate(over='ignore', invalid='ignore'):     # the scans' squares of 1e307
        for x, y, from_m in ((math.nan, 0.0, None), (math.inf, 0.0, 1.0),
                             (0.0, 0.0, math.nan), (1e307, -1e307, None)):
            assert t.station_of(x, y, from_m) == _scanned_station(t, x, y, from_m)
        # a vertex that far stays out of the grid; a point at it is found by the scan
        far = PathTracker(np.array([[0.0, 0.0], [1.0, 0.0], [1e307, 0.0]]))
        assert far.station_of(1e307, 0.0) == far.length_m
        assert far.station_of(1.0, 0.0) == 1.0
