"""point_creator.track: waypoint file -> map points (no ROS master needed)."""
import math

import numpy as np
import pytest

from p2p_nav_core.geo.geodesy import LocalFrame
from p2p_nav_core.geo.waypoints import WaypointError, save_waypoints
from point_creator.track import load_map_track, path_yaws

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
