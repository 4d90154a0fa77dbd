"""point_creator.track: waypoint file -> map points (no ROS master needed)."""
import math
import pathlib

import numpy as np
import pytest

from p2p_nav_core.control.trajectory import find_corners
from p2p_nav_core.geo.geodesy import LocalFrame
from p2p_nav_core.geo.waypoints import WaypointError, save_waypoints
from point_creator.track import field_drawing, load_map_track, path_yaws

DATUM = (51.0, 3.7)
LOCAL = [(0.0, 0.0), (2.0, 0.0), (4.0, 0.0), (4.0, 2.0), (4.0, 4.0)]


@pytest.fixture
def square_file(tmp_path):
    frame = LocalFrame(*DATUM)
    latlon = [frame.to_geodetic(x, y) for x, y in LOCAL]
    path = tmp_path / 'l.waypoint'
    save_waypoints(path, latlon)
    return path


def test_first_point_is_the_datum(square_file):
    t = load_map_track(square_file)
    assert t.frame.datum_lat == pytest.approx(DATUM[0], abs=1e-9)
    assert t.frame.datum_lon == pytest.approx(DATUM[1], abs=1e-9)
    # 10 decimals of a degree are ~1e-5 m
    assert np.allclose(t.points_xy, LOCAL, atol=1e-4)
    assert t.n_file_points == 5


def test_explicit_datum_shifts_the_points(square_file):
    # a datum 2 m west of the first point: every x grows by 2
    lat, lon = LocalFrame(*DATUM).to_geodetic(-2.0, 0.0)
    t = load_map_track(square_file, datum_lat=lat, datum_lon=lon)
    assert np.allclose(t.points_xy, [(x + 2.0, y) for x, y in LOCAL], atol=1e-3)


def test_resampling(square_file):
    # 8 m of track every 0.5 m: stations 0, 0.5, ..., 8.0 -> 17 points
    t = load_map_track(square_file, d_traject=0.5)
    assert len(t.points_xy) == 17
    assert np.allclose(t.points_xy[1], (0.5, 0.0), atol=1e-4)
    assert np.allclose(t.points_xy[-1], (4.0, 4.0), atol=1e-4)


def test_resampling_keeps_the_corners(square_file):
    # every 0.3 m: a plain resample has stations 3.9 and 4.2, so the corner (4, 0) becomes
    # the chord (3.9, 0)-(4, 0.2): bends of atan2(0.2, 0.1) = 63 deg and 27 deg; the robot
    # would stop for the first and cut the rest (at a station 0.15 m before the corner,
    # two bends of 45 deg, and the 45 deg rule misses both)
    plain = load_map_track(square_file, d_traject=0.3).points_xy
    assert not np.any(np.all(np.abs(plain - (4.0, 0.0)) < 1e-4, axis=1))
    assert [round(math.degrees(c.turn_rad)) for c in find_corners(plain, math.radians(45))] \
        == [63]
    t = load_map_track(square_file, d_traject=0.3, corner_angle_rad=math.radians(45))
    k = int(np.argmin(np.hypot(*(t.points_xy - (4.0, 0.0)).T)))
    assert np.allclose(t.points_xy[k], (4.0, 0.0), atol=1e-4)
    # each 4 m leg on its own, 14 equal intervals of 4 / 14 m: 15 points, twice, the corner
    # shared
    assert len(t.points_xy) == 29
    assert np.allclose(t.points_xy[k - 1], (4.0 - 4.0 / 14, 0.0), atol=1e-4)
    assert np.allclose(t.points_xy[k + 1], (4.0, 4.0 / 14), atol=1e-4)
    corners = find_corners(t.points_xy, math.radians(45))
    assert [c.index for c in corners] == [k]
    assert corners[0].turn_rad == pytest.approx(math.pi / 2, abs=1e-3)


def test_kept_corners_take_a_line_offset_inside_the_turn(square_file):
    # point_creator offsets the resampled points one for one (line_offset_m): 0.2 m to the
    # inside of the left turn must leave one 90 deg corner, at (3.8, 0.2), not a fold
    from p2p_nav_core.geo.polyline import offset_points
    t = load_map_track(square_file, d_traject=0.3, corner_angle_rad=math.radians(45))
    off = offset_points(t.points_xy, 0.2)
    corners = find_corners(off, math.radians(45))
    assert len(corners) == 1
    assert corners[0].turn_rad == pytest.approx(math.pi / 2, abs=0.05)
    assert np.allclose(off[corners[0].index], (3.8, 0.2), atol=0.02)


def test_errors(square_file, tmp_path):
    with pytest.raises(ValueError, match='together'):
        load_map_track(square_file, datum_lat=51.0)
    with pytest.raises(ValueError, match='d_traject'):
        load_map_track(square_file, d_traject=-1.0)
    bad = tmp_path / 'bad.waypoint'
    bad.write_text('51.0 3.7\n50.98248481905635-3.7779334581744775\n')
    with pytest.raises(WaypointError, match=r'bad\.waypoint:2:'):
        load_map_track(bad)


def test_path_yaws():
    # east, east, north, north (last keeps the last segment's heading)
    assert path_yaws(LOCAL) == pytest.approx([0.0, 0.0, math.pi / 2, math.pi / 2, math.pi / 2])
    # a repeated point keeps the previous heading
    assert path_yaws([(0, 0), (0, 1), (0, 1), (-1, 1)]) == pytest.approx(
        [math.pi / 2, math.pi / 2, math.pi, math.pi])


FIELD_TRACK = pathlib.Path(__file__).resolve().parents[2] / 'p2p_nav' / 'test' / 'tracks' / \
    'field_10x6.txt'


def test_field_drawing_of_a_field_track():
    # the 10 x 6 m field, 2 m headland (p2p_nav/test/sim_field.test): in the frame of its
    # first corner the inner field is x 2..8, y 2..4 and swath 1 starts at (8, 3.75),
    # going west; the map frame's origin is that first waypoint, so the inner field is
    # x -6..0, y -1.75..0.25 there, and the outline x -8..2, y -3.75..2.25
    t = load_map_track(FIELD_TRACK)
    drawing = field_drawing(FIELD_TRACK.read_text(), t.frame)
    kinds = [k for k, _ in drawing]
    assert kinds == ['field', 'inner', 'turn', 'turn', 'turn']
    outline, inner = drawing[0][1], drawing[1][1]
    assert np.allclose(outline[0], outline[-1])           # closed
    assert outline[:, 0].min() == pytest.approx(-8.0, abs=1e-3)
    assert outline[:, 1].max() == pytest.approx(2.25, abs=1e-3)
    assert (inner[:, 0].min(), inner[:, 0].max()) == (pytest.approx(-6.0, abs=1e-3),
                                                      pytest.approx(0.0, abs=1e-3))
    assert (inner[:, 1].min(), inner[:, 1].max()) == (pytest.approx(-1.75, abs=1e-3),
                                                      pytest.approx(0.25, abs=1e-3))
    # each turn: 0.5 m along the headland side, from a swath's end to the next one's start
    for _kind, xy in drawing[2:]:
        assert np.hypot(*(xy[-1] - xy[0])) == pytest.approx(0.5, abs=1e-3)


def test_no_drawing_without_a_field_header(square_file):
    t = load_map_track(square_file)
    assert field_drawing(square_file.read_text(), t.frame) == []
