"""The fleet's names, parallel tracks, shared datum and table (p2p_nav_core.sim.fleet)."""
import math

import numpy as np
import pytest

from p2p_nav_core.geo.geodesy import LocalFrame
from p2p_nav_core.sim.fleet import (DATUM_NODES, datum_params, fleet_summary, format_fleet,
                                    parallel_tracks, real_time_factor, robot_names,
                                    summary_row)


def _line(frame, heading_rad, length_m=10.0, step_m=0.5):
    s = np.arange(0.0, length_m + 1e-9, step_m)
    x, y = s * math.cos(heading_rad), s * math.sin(heading_rad)
    lat, lon = frame.to_geodetic(x, y)
    return np.column_stack([lat, lon])


def test_robot_names():
    assert robot_names(3) == ['robot1', 'robot2', 'robot3']
    for bad in (0, -1, 2.0, True, '3'):
        with pytest.raises(ValueError):
            robot_names(bad)


def test_parallel_tracks_are_copies_to_the_left_spacing_apart():
    frame = LocalFrame(50.98, 3.78)
    heading = math.radians(127.4)               # the field line's direction
    base = _line(frame, heading)
    tracks = parallel_tracks(base, 4, 2.0)
    assert len(tracks) == 4
    np.testing.assert_array_equal(tracks[0], base)
    left = np.array([-math.sin(heading), math.cos(heading)])
    xy0 = frame.points_to_local(base)
    for k, t in enumerate(tracks):
        assert t.shape == base.shape            # point for point
        d = frame.points_to_local(t) - xy0
        # every point moved k * 2 m along the left normal (mm: the local frame's own scale)
        np.testing.assert_allclose(d @ left, 2.0 * k, atol=1e-3)
        np.testing.assert_allclose(d @ np.array([math.cos(heading), math.sin(heading)]), 0.0,
                                   atol=1e-3)


def test_parallel_tracks_refuse_bad_spacing():
    base = _line(LocalFrame(50.98, 3.78), 0.0)
    for bad in (0.0, -2.0, float('nan'), '2'):
        with pytest.raises(ValueError):
            parallel_tracks(base, 2, bad)
    assert len(parallel_tracks(base, 1, 2.0)) == 1


def test_datum_params_give_every_node_of_every_robot_the_one_datum():
    p = datum_params(['robot1', 'robot2'], 50.5, 3.5)
    assert sorted(p) == ['robot1', 'robot2']
    for robot in p.values():
        assert sorted(robot) == sorted(DATUM_NODES)
        assert all(v == {'datum_lat': 50.5, 'datum_lon': 3.5} for v in robot.values())


def test_real_time_factor():
    assert real_time_factor(60.0, 30.0) == 2.0
    assert real_time_factor(60.0, 0.0) is None
    assert real_time_factor(None, 30.0) is None


def test_fleet_summary_and_table():
    good = {'finished': True, 'reason': 'complete', 'time_s': 44.1,
            'cross_track': {'max_abs_error_m': 0.1, 'rms_error_m': 0.07}}
    stuck = {'finished': False, 'reason': 'stuck', 'time_s': None,
             'cross_track': {'max_abs_error_m': 0.3, 'rms_error_m': 0.2}}
    rows = [summary_row('robot1', good), summary_row('robot2', stuck),
            summary_row('robot3', None)]
    assert rows[2] == {'robot': 'robot3', 'finished': False, 'reason': 'no summary',
                       'time_s': None, 'max_m': None, 'rms_m': None}
    s = fleet_summary(rows, 90.0, 100.0, 1.0)
    assert s['robots'] == 3 and s['finished'] == 1 and s['all_finished'] is False
    assert s['real_time_factor'] == 0.9
    assert s['max_m_range'] == [0.1, 0.3] and s['rms_m_range'] == [0.07, 0.2]
    lines = format_fleet(s)
    assert lines[2].split()[:5] == ['robot1', 'yes', '44.1', '0.100', '0.070']
    assert lines[3].split()[1] == 'NO' and lines[4].split()[-2:] == ['no', 'summary']
    assert 'finished 1 of 3' in lines[-1] and 'real-time factor 0.900' in lines[-1]
    assert fleet_summary(rows[:1], 1.0, 1.0, 3.0)['all_finished'] is True
