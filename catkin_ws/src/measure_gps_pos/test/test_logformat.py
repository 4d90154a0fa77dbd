"""Unit tests (no ROS master) of the measure_gps_pos log format: the written file reads the
same as the authors' field logs and loads back with p2p_nav_core.geo.waypoints.load_waypoints."""
import math
import pathlib

import numpy as np
import pytest

from p2p_nav_core.geo.waypoints import load_waypoints
from measure_gps_pos.logformat import FixLog, format_fix_line, loggable

REPO = pathlib.Path(__file__).resolve().parents[4]
AUTHORS_LOG = REPO / 'data' / 'field-data' / 'logs' / 'line1.1.log'


def test_line_format_by_hand():
    assert format_fix_line(50.982449595, 3.77793531333) == '50.982449595,3.77793531333\n'
    assert format_fix_line(-33.5, -70.25) == '-33.5,-70.25\n'
    # stamp column: secs.nsecs, all nine nanosecond digits, no float rounding
    assert format_fix_line(50.9, 3.7, 1534241730, 5) == '50.9,3.7,1534241730.000000005\n'
    # never exponent notation (repr(0.00001) is '1e-05')
    assert format_fix_line(1e-05, 3.7) == '0.00001,3.7\n'


def test_lines_read_the_same_as_the_authors_log():
    lines = AUTHORS_LOG.read_text().splitlines()[:50]
    for line in lines:
        lat, lon = (float(x) for x in line.split(','))
        assert format_fix_line(lat, lon) == line + '\n'


@pytest.mark.parametrize('status, lat, lon, ok', [
    (2, 50.98, 3.77, True), (0, 50.98, 3.77, True),
    (-1, 50.98, 3.77, False), (2, math.nan, 3.77, False), (2, 50.98, math.nan, False),
    (2, 91.0, 3.77, False), (2, 50.98, 181.0, False), (-2, 50.98, 3.77, False)])
def test_loggable(status, lat, lon, ok):
    assert loggable(status, lat, lon) is ok


@pytest.mark.parametrize('with_stamp, extra', [(False, 0), (True, 1)])
def test_written_file_loads_back(tmp_path, with_stamp, extra):
    path = tmp_path / 'run.log'
    log = FixLog(str(path), with_stamp=with_stamp)
    fixes = [(50.982449595 + 1e-6 * i, 3.77793531333 + 2e-6 * i) for i in range(20)]
    for i, (lat, lon) in enumerate(fixes):
        assert log.write(2, lat, lon, 1534241730 + i // 10, (i % 10) * 100_000_000)
        # flushed per line: another reader sees it before close
        assert len(path.read_text().splitlines()) == i + 1
        if i == 4:
            assert not log.write(-1, math.nan, math.nan, 1534241730, 0)   # NO_FIX
            assert not log.write(2, math.nan, 3.77, 1534241730, 0)         # NaN
    log.close()
    assert (log.written, log.skipped) == (20, 2)
    track = load_waypoints(path, extra_columns=1)
    np.testing.assert_array_equal(track.latlon, np.array(fixes))   # exact round trip
    text = path.read_text().splitlines()
    assert len(text[0].split(',')) == 2 + extra
    if with_stamp:
        assert text[13].split(',')[2] == '1534241731.300000000'
    else:
        load_waypoints(path)   # plain lat,lon: loads without extra columns too


def test_appends(tmp_path):
    path = tmp_path / 'run.log'
    for _ in range(2):
        log = FixLog(str(path))
        log.write(0, 50.9, 3.7)
        log.close()
    assert path.read_text() == '50.9,3.7\n50.9,3.7\n'
