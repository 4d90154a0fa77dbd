"""PathTracker.project_near / PathPreview.project: another point's foot near the station.

Stanley projects its front axle, 0.5 m ahead of the robot, with it; the expectations are
worked by hand on an L-shaped path and on two parallel swaths 0.5 m apart.
"""
import math

import pytest

from p2p_nav_core.control.path import PathTracker


def test_a_point_left_of_a_straight_path():
    tr = PathTracker([(0.0, 0.0), (10.0, 0.0)])
    p = tr.project_near(3.0, 0.2, 2.5)
    assert p.station_m == pytest.approx(3.0)
    assert p.cross_track_m == pytest.approx(0.2)          # left of travel: positive
    assert p.heading_rad == pytest.approx(0.0)
    assert tr.project_near(3.0, -0.2, 2.5).cross_track_m == pytest.approx(-0.2)


def test_the_station_of_the_tracker_does_not_move():
    tr = PathTracker([(0.0, 0.0), (10.0, 0.0)])
    pv = tr.preview(2.0, -0.1, 0.0)
    assert tr.station_m == pytest.approx(2.0)
    p = pv.project(2.5, -0.1)                             # the front axle, 0.5 m ahead
    assert (p.station_m, p.cross_track_m) == pytest.approx((2.5, -0.1))
    assert tr.station_m == pytest.approx(2.0)


def test_past_a_corner_the_point_lands_on_the_next_leg():
    # east 5 m, then north: (5.1, 0.5) is 0.1 m right of the northbound leg, 0.5 m up it
    tr = PathTracker([(0.0, 0.0), (5.0, 0.0), (5.0, 5.0)])
    p = tr.project_near(5.1, 0.5, 4.8)
    assert p.station_m == pytest.approx(5.5)
    assert p.cross_track_m == pytest.approx(-0.1)
    assert p.heading_rad == pytest.approx(math.pi / 2)


def test_the_window_keeps_a_point_on_its_own_swath():
    # out east on y = 0, back west on y = 0.5: (4, 0.3) is nearer the return swath (0.2 m)
    # but the stretch around station 4 holds only the outward one: 0.3 m left of it
    tr = PathTracker([(0.0, 0.0), (10.0, 0.0), (10.0, 0.5), (0.0, 0.5)])
    p = tr.project_near(4.0, 0.3, 4.0)
    assert (p.station_m, p.cross_track_m) == pytest.approx((4.0, 0.3))
    assert p.heading_rad == pytest.approx(0.0)


def test_a_non_finite_point_is_refused():
    tr = PathTracker([(0.0, 0.0), (10.0, 0.0)])
    with pytest.raises(ValueError, match='finite'):
        tr.project_near(float('nan'), 0.0, 0.0)
