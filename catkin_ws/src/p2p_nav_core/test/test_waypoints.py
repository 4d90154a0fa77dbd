"""The waypoint/track loader on every real file of the authors and on broken input."""
import numpy as np
import pytest

from p2p_nav_core.geo.waypoints import (WaypointError, format_waypoints, load_waypoints,
                                        parse_waypoints, save_waypoints)

GOOD = ['waypoints/current.waypoint', 'waypoints/line1.csv', 'waypoints/slinger7.waypoint',
        'waypoints/slinger8.waypoint', 'tracks/slinger7.csv', 'tracks/slinger7_new.csv',
        'tracks/slinger8.csv', 'tracks/slinger8_new.csv', 'tracks/track_18mm_line.csv']
GLUED = ['waypoints/heen.waypoint', 'waypoints/terug.waypoint',
         'waypoints/track23-08-2018_11u12.waypoint']


def _reference_points(path):
    """Independent, deliberately naive reading of a good file: non-blank lines, split on
    comma or whitespace."""
    rows = []
    for line in path.read_bytes().decode().splitlines():
        line = line.strip()
        if line:
            rows.append([float(v) for v in line.replace(',', ' ').split()])
    return np.array(rows)


def test_every_shipped_file_is_covered(field_data):
    names = {str(p.relative_to(field_data)) for p in field_data.glob('waypoints/*')}
    names |= {str(p.relative_to(field_data)) for p in field_data.glob('tracks/*')}
    assert names == set(GOOD) | set(GLUED)


@pytest.mark.parametrize('name', GOOD)
def test_good_files_load_with_right_count_and_first_point(field_data, name):
    path = field_data / name
    ref = _reference_points(path)
    track = load_waypoints(path)
    assert len(track) == len(ref)
    assert track.first == (ref[0, 0], ref[0, 1])
    assert np.array_equal(track.latlon, ref)
    # All of them lie on the authors' field in Belgium.
    assert np.all(np.abs(track.latlon[:, 0] - 50.9825) < 0.01)
    assert np.all(np.abs(track.latlon[:, 1] - 3.778) < 0.01)


def test_known_counts(field_data):
    # Counted by hand with `grep -c . FILE` on the upstream files.
    assert len(load_waypoints(field_data / 'tracks/track_18mm_line.csv')) == 952
    assert len(load_waypoints(field_data / 'waypoints/line1.csv')) == 663   # CRLF
    assert len(load_waypoints(field_data / 'waypoints/slinger7.waypoint')) == 2040


@pytest.mark.parametrize('name', GLUED)
def test_glued_files_are_refused_naming_the_line(field_data, name):
    path = field_data / name
    with pytest.raises(WaypointError) as e:
        load_waypoints(path)
    assert e.value.line == 1
    assert e.value.path == str(path)
    assert str(e.value).startswith(f'{path}:1: ')
    assert 'glued' in str(e.value)


def test_glued_line_further_down_names_its_line():
    text = '50.98245 3.77793\n50.98246 3.77794\n\n50.98247-3.77795\n'
    with pytest.raises(WaypointError) as e:
        parse_waypoints(text, 'f.waypoint')
    assert e.value.line == 4


@pytest.mark.parametrize('text', [
    '50.98245 3.77793\n50.98246 3.77794\n',
    '50.98245,3.77793\n50.98246,3.77794\n',
    '50.98245\t3.77793\r\n50.98246\t3.77794\r\n',
    '\ufeff# a comment\n\n50.98245 3.77793  # first\n   \n50.98246 ,  3.77794\n',
])
def test_formats(text):
    t = parse_waypoints(text)
    assert t.latlon.tolist() == [[50.98245, 3.77793], [50.98246, 3.77794]]


@pytest.mark.parametrize('text, line, words', [
    ('50.9 3.7\n91.0 3.7\n', 2, 'latitude 91.0 out of range'),
    ('50.9 3.7\n50.9 -180.5\n', 2, 'longitude -180.5 out of range'),
    ('50.9 3.7\n50.9 abc\n', 2, "longitude 'abc' is not a number"),
    ('50.9 3.7\nnan 3.7\n', 2, 'not a finite number'),
    ('50.9 3.7\n50.9\n', 2, 'expected 2 columns'),
    ('50.9 3.7 12.0\n50.9 3.7\n', 1, 'expected 2 columns'),
    ('0 0\n50.9 3.7\n', 1, '(0, 0)'),
    ('# only\n50.9 3.7\n', 2, 'only one waypoint'),
    ('50.9 3.7\n50.9 3.7009\n', 2, 'more than the allowed 50 m'),   # 63 m east
])
def test_bad_content_is_refused_with_line_and_reason(text, line, words):
    with pytest.raises(WaypointError) as e:
        parse_waypoints(text, 'bad.waypoint')
    assert e.value.line == line
    assert words in str(e.value)
    assert str(e.value).startswith(f'bad.waypoint:{line}: ')


def test_gap_limit_is_configurable():
    text = '50.9 3.7\n50.9 3.7009\n'            # 63.2 m apart
    assert len(parse_waypoints(text, max_gap_m=100.0)) == 2
    assert len(parse_waypoints(text, max_gap_m=None)) == 2


def test_extra_columns_for_logs():
    t = parse_waypoints('50.9,3.7,1.5\n50.9,3.7001,1.6\n', extra_columns=1)
    assert len(t) == 2


def test_empty_binary_missing_files(tmp_path):
    empty = tmp_path / 'empty.waypoint'
    empty.write_text('  \n\n')
    binary = tmp_path / 'bin.waypoint'
    binary.write_bytes(b'\x89PNG\r\n\x1a\n\x00\x00')
    latin = tmp_path / 'latin.waypoint'
    latin.write_bytes(b'50.9 3.7\n50.9 3.7\xe9\n')
    for path, words in [(empty, 'empty file'), (binary, 'binary file'),
                        (latin, 'not UTF-8'), (tmp_path / 'nope', 'cannot read')]:
        with pytest.raises(WaypointError) as e:
            load_waypoints(path)
        assert str(path) in str(e.value) and words in str(e.value)


def test_save_and_reload_round_trip(tmp_path, field_data):
    track = load_waypoints(field_data / 'tracks/slinger8.csv')
    out = tmp_path / 'copy.waypoint'
    save_waypoints(out, track.latlon)
    again = load_waypoints(out)
    assert np.allclose(again.latlon, track.latlon, atol=1e-10)   # 1e-10 deg = 10 um
    assert format_waypoints(track.latlon[:1]).count(' ') == 1      # "lat lon" format


@pytest.mark.parametrize('name', ['field.geojson', 'field.KML', 'field.json'])
def test_a_geojson_or_kml_track_is_refused_with_the_command_that_converts_it(tmp_path, name):
    path = tmp_path / name
    path.write_text('{"type": "LineString", "coordinates": [[3.7, 51.0], [3.71, 51.0]]}')
    with pytest.raises(WaypointError) as e:
        load_waypoints(path)
    assert str(e.value).startswith(str(path))
    assert f'scripts/make_track -o track.csv --from {path}' in str(e.value)
