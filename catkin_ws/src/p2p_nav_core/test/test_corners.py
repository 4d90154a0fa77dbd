"""Corners of a track (p2p_nav_core.control.trajectory): found, and stopped at, hand-worked."""
import math

import numpy as np
import pytest

from p2p_nav_core.control.trajectory import PointTracker, TrackComplete, find_corners
from p2p_nav_core.geo.polyline import resample

# an L: (0, 0) -> (4, 0) -> (4, 4), resampled at 0.1 m: the corner is point 40, the end 80
L_TRACK = resample(np.array([(0.0, 0.0), (4.0, 0.0), (4.0, 4.0)]), 0.1)


def tracker(points=L_TRACK, **kw):
    args = dict(arrlength=30, d_switch=0.5, end_tolerance_m=0.05, corner_angle_rad=0.785)
    args.update(kw)
    return PointTracker(points, **args)


def drive_east(t, to_x):
    """Calls along the first leg, 0.02 m past every 0.1 m point, up to ``to_x``."""
    for x in np.arange(0.02, to_x + 1e-9, 0.1):
        e = t.update(float(x), 0.0, 0.0)
    return e


def test_an_l_has_one_corner_at_its_vertex():
    assert len(L_TRACK) == 81 and tuple(L_TRACK[40]) == pytest.approx((4.0, 0.0))
    (c,) = find_corners(L_TRACK)
    assert c.index == 40
    assert c.turn_rad == pytest.approx(math.pi / 2)       # left turn: CCW positive
    assert c.direction_in == pytest.approx((1.0, 0.0))


def test_the_link_between_two_parallel_lines_has_two_corners():
    # 3 m east, 0.5 m north, 3 m west: two right-angle left turns 0.5 m apart
    u = resample(np.array([(0.0, 0.0), (3.0, 0.0), (3.0, 0.5), (0.0, 0.5)]), 0.02)
    corners = find_corners(u)
    assert [c.index for c in corners] == [150, 175]
    assert [c.turn_rad for c in corners] == pytest.approx([math.pi / 2, math.pi / 2])
    assert corners[1].direction_in == pytest.approx((0.0, 1.0))


def test_smooth_curves_and_noise_are_not_corners():
    # a circle of 2 m radius at 2 cm steps: Douglas-Peucker legs turn by about
    # 2 sqrt(2 * 0.05 / 2) = 0.45 rad < 0.785: no corner
    a = np.linspace(0.0, 2 * math.pi, 629)
    circle = np.column_stack([2.0 * np.cos(a), 2.0 * np.sin(a)])
    assert find_corners(circle) == []
    # a straight line with 1 cm of digitising noise: none
    rng = np.random.default_rng(1)
    line = np.column_stack([np.arange(0, 10, 0.02), rng.normal(0, 0.01, 500)])
    assert find_corners(line) == []
    # a 0.3 m radius curve is tight enough to be a corner (legs of ~0.4 m, > 45 deg)
    tight = np.column_stack([0.3 * np.cos(a), 0.3 * np.sin(a)])[:160]
    assert len(find_corners(tight)) >= 1


def test_the_window_ends_at_the_corner_instead_of_cutting_it():
    # robot (1.02, 0) facing east: points to (1.5, 0) are within d_switch, the target is
    # (1.6, 0) = point 16; the window would reach point 45 = (4, 0.5) and aim
    # atan2(0.5, 2.98) = 0.166 rad inside the corner; it stops at the corner: theta_e = 0
    t = tracker()
    e = drive_east(t, 1.02)
    assert t.index == 16 and t.lookahead_index == 40
    assert e == pytest.approx((0.58, 0.0, 0.0), abs=1e-9)
    authors = PointTracker(L_TRACK, arrlength=30, d_switch=0.5)
    assert drive_east(authors, 1.02).theta_e == pytest.approx(math.atan2(0.5, 2.98))


def test_the_corner_is_a_stop_then_the_target_moves_to_the_next_leg():
    t = tracker()
    drive_east(t, 3.62)
    # 0.3 m before the corner: every point to it is inside d_switch, but the corner is a
    # stop: it stays the target, aimed beyond along the incoming leg (4.5, 0)
    e = t.update(3.7, 0.0, 0.0)
    assert t.index == 40 and t.next_stop_index == 40
    assert e == pytest.approx((0.3, 0.0, 0.0), abs=1e-9)
    assert t.remaining_to_stop_m(3.7, 0.0) == pytest.approx(0.3)
    # 0.03 m before it: within end_tolerance_m, on to the next leg, whose points within
    # d_switch are skipped: (4, 0.5) = point 45 is hypot(0.03, 0.5) = 0.5009 m away;
    # the look-ahead is point 74 = (4, 3.4): theta_e = atan2(3.4, 0.03) = 1.561973
    e = t.update(3.97, 0.0, 0.0)
    assert not t.complete and t.index == 45 and t.next_stop_index == 80
    assert e == pytest.approx((0.03, 0.5, math.atan2(3.4, 0.03)), abs=1e-9)
    assert e.theta_e > 1.0      # the robot turns in place here (PivotTurn's default)


def test_a_robot_stalled_short_of_a_corner_gets_past_it():
    t = tracker(d_e_switch=3)
    drive_east(t, 3.62)
    t.update(3.7, 0.0, 0.0)
    for _ in range(3):
        t.update(3.8, 0.0, 0.0)     # 0.2 m short, no progress
    assert t.index == 40
    t.update(3.8, 0.0, 0.0)
    assert t.index > 40 and not t.complete


def test_stops_list_the_corners_then_the_end():
    t = tracker()
    (i0, d0), (i1, d1) = t.stops
    assert (i0, i1) == (40, 80)
    assert d0 == pytest.approx((1.0, 0.0)) and d1 == pytest.approx((0.0, 1.0))


def test_the_last_point_still_completes_the_track():
    t = tracker()
    drive_east(t, 3.92)
    t.update(3.97, 0.0, 0.0)
    for y in np.arange(0.1, 3.9, 0.1):
        t.update(4.0, float(y), math.pi / 2)
    with pytest.raises(TrackComplete):
        t.update(4.0, 3.96, math.pi / 2)


def test_no_corners_without_corner_angle_rad():
    t = PointTracker(L_TRACK, arrlength=30, d_switch=0.5, end_tolerance_m=0.05)
    assert t.corners == [] and t.stops == [(80, pytest.approx((0.0, 1.0)))]


def test_turning_in_place_at_a_corner_is_not_stagnation():
    # the robot at the corner's end line turns in place for many calls (distance to the
    # next target unchanged, heading changing): the target is not dropped
    t = tracker(d_e_switch=3)
    drive_east(t, 3.92)
    t.update(3.97, 0.0, 0.0)
    assert t.index == 45
    for k in range(20):
        t.update(3.97, 0.0, 0.05 * (k + 1))          # 0.05 rad per call: turning
    assert t.index == 45
    for _ in range(4):
        t.update(3.97, 0.0, 1.0)                     # standing still: stagnation again
    assert t.index == 46
