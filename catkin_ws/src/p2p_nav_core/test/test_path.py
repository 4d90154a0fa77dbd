"""PathTracker / PathPreview: where the robot is on the path, worked out by hand."""
import math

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
