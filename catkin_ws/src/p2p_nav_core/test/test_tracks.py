"""Track making (p2p_nav_core.geo.tracks and scripts/make_track), ROS-free."""
import json
import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from p2p_nav_core.geo.geodesy import LocalFrame
from p2p_nav_core.geo.polyline import Polyline
from p2p_nav_core.geo.tracks import (TrackError, ab_line, build_lines, check_line_xy, connectors,
                                     format_track,
                                     geojson_text, offset_line, parse_csv, parse_geojson, parse_kml,
                                     read_track, save_track, segments_cross, teach_line)
from p2p_nav_core.geo.waypoints import load_waypoints
from p2p_nav_core.runs.run import evaluate_run, load_log

REPO = pathlib.Path(__file__).resolve().parents[4]
MAKE = REPO / 'scripts' / 'make_track'
A = (50.9824501559, 3.7779337071)          # the first point of the authors' line track


def make(*args):
    return subprocess.run([sys.executable, str(MAKE), *map(str, args)],
                          capture_output=True, text=True, timeout=120)


def point_at(frame, east_m, north_m):
    return frame.to_geodetic(east_m, north_m)


def blocks(path, kind='line'):
    """The lines of a make_track file: lists of (lat, lon) per '# line K' block.

    ``kind='turn'``: the connectors instead, the '# turn K' blocks."""
    out, cur = [], None
    for raw in pathlib.Path(path).read_text().splitlines():
        if raw.startswith(f'# {kind} '):
            assert int(raw.split()[2]) == len(out) + 1
            cur = []
            out.append(cur)
        elif raw.startswith('#'):
            cur = None
        elif raw.strip() and cur is not None:
            cur.append([float(v) for v in raw.split()])
    return [np.array(b) for b in out]


# ----------------------------------------------------------------------------- AB lines

def test_ab_line_20m_at_2cm_has_1001_points_within_1mm(tmp_path):
    f = LocalFrame(*A)
    # B 20 m from A on a bearing of 30 degrees north of east
    b = point_at(f, 20 * math.cos(math.radians(30)), 20 * math.sin(math.radians(30)))
    out = tmp_path / 'ab.waypoint'
    r = make('-o', out, '--ab', *A, *b, '--spacing', 0.02)
    assert r.returncode == 0, r.stderr
    text = out.read_text()
    assert '#' not in text                          # one line: the plain authors' format
    pts = load_waypoints(out).latlon
    assert len(pts) == 1001                         # 20 m / 0.02 m = 1000 intervals
    xy = f.points_to_local(pts)
    ab = Polyline([[0.0, 0.0], f.to_local(*b)])
    r2 = ab.project_many(xy)
    assert np.max(np.abs(r2['cross_track_m'])) < 0.001
    assert np.hypot(*xy[0]) < 0.001 and np.hypot(*(xy[-1] - ab.points[-1])) < 0.001
    steps = np.hypot(*np.diff(xy, axis=0).T)
    assert np.allclose(steps, 0.02, atol=1e-4)      # file rounding: 1e-10 deg ~ 1e-5 m


def test_ab_line_extension_past_b():
    f = LocalFrame(*A)
    b = point_at(f, 0.0, 10.0)                       # 10 m due north
    ends = ab_line(*A, *b, extend_m=2.5)
    xy = f.points_to_local(ends)
    assert xy[1] == pytest.approx([0.0, 12.5], abs=1e-6)
    lines = build_lines(ends, spacing_m=0.5)
    assert len(lines[0]) == 26                       # 12.5 / 0.5 + 1


def test_bad_ab_lines_are_refused():
    with pytest.raises(TrackError, match='same point'):
        ab_line(*A, *A)
    with pytest.raises(TrackError, match='latitude'):
        ab_line(91.0, 3.0, 50.0, 3.0)
    with pytest.raises(TrackError, match='longitude'):
        ab_line(50.0, 3.0, 50.0, 181.0)
    with pytest.raises(TrackError, match='extension'):
        ab_line(*A, 50.98255, 3.7780, extend_m=-1.0)


# ----------------------------------------------------------------------------- GeoJSON, KML, CSV

def test_geojson_round_trip(tmp_path, field_data):
    track = load_waypoints(field_data / 'tracks/slinger8.csv').latlon
    gj = tmp_path / 's8.geojson'
    r = make('-o', gj, '--from', field_data / 'tracks/slinger8.csv', '--spacing', 0)
    assert r.returncode == 0, r.stderr
    obj = json.loads(gj.read_text())
    assert obj['type'] == 'Feature' and obj['geometry']['type'] == 'LineString'
    assert obj['geometry']['coordinates'][0] == pytest.approx([track[0, 1], track[0, 0]])
    back = read_track(gj)
    assert np.array_equal(back, track)               # exact: full-precision floats
    wp = tmp_path / 's8.waypoint'
    assert make('-o', wp, '--from', gj, '--spacing', 0).returncode == 0
    assert np.allclose(load_waypoints(wp).latlon, track, atol=1e-10, rtol=0)
    gj2 = tmp_path / 'again.geojson'
    assert make('-o', gj2, '--from', gj, '--spacing', 0).returncode == 0
    assert gj2.read_text() == gj.read_text()


def test_geojson_shapes_and_feature_choice():
    line = [[3.0, 50.0], [3.0001, 50.0001, 12.5]]     # [lon, lat(, alt)]
    want = np.array([[50.0, 3.0], [50.0001, 3.0001]])
    for obj in ({'type': 'LineString', 'coordinates': line},
                {'type': 'Feature', 'properties': {}, 'geometry':
                 {'type': 'LineString', 'coordinates': line}},
                {'type': 'FeatureCollection', 'features': [
                    {'type': 'Feature', 'geometry': {'type': 'Point', 'coordinates': [3, 50]}},
                    {'type': 'Feature', 'geometry': {'type': 'LineString',
                                                     'coordinates': line}}]}):
        assert np.array_equal(parse_geojson(json.dumps(obj)), want)
    multi = json.dumps({'type': 'MultiLineString', 'coordinates': [line, line[::-1]]})
    with pytest.raises(TrackError, match='2 LineStrings.*--feature'):
        parse_geojson(multi)
    assert np.array_equal(parse_geojson(multi, index=2), want[::-1])
    with pytest.raises(TrackError, match='no LineString'):
        parse_geojson(json.dumps({'type': 'Point', 'coordinates': [3, 50]}))
    with pytest.raises(TrackError, match='not valid JSON'):
        parse_geojson('{"type": ')


def test_geojson_of_parallel_lines_is_a_feature_collection():
    lines = [np.array([[50.0, 3.0], [50.001, 3.0]]), np.array([[50.001, 3.001], [50.0, 3.001]])]
    obj = json.loads(geojson_text(lines))
    assert obj['type'] == 'FeatureCollection'
    assert [f['properties']['line'] for f in obj['features']] == [1, 2]
    assert np.array_equal(parse_geojson(json.dumps(obj), index=2), lines[1])


KML = """<?xml version="1.0" encoding="UTF-8"?>
<kml xmlns="http://www.opengis.net/kml/2.2"><Document><Placemark><name>row</name>
<LineString><tessellate>1</tessellate><coordinates>
  3.7779337071,50.9824501559,0 3.7780337071,50.9825501559,0
  3.7781337071,50.9825501559,0
</coordinates></LineString></Placemark></Document></kml>
"""


def test_kml_linestring(tmp_path):
    p = tmp_path / 'row.kml'
    p.write_text(KML)
    pts = read_track(p)
    assert pts.shape == (3, 2)
    assert pts[0] == pytest.approx([50.9824501559, 3.7779337071])
    assert pts[2] == pytest.approx([50.9825501559, 3.7781337071])
    with pytest.raises(TrackError, match='not valid KML'):
        parse_kml('<kml><Document>')
    with pytest.raises(TrackError, match='no LineString'):
        parse_kml('<kml xmlns="http://www.opengis.net/kml/2.2"><Point><coordinates>3,50'
                  '</coordinates></Point></kml>')


def test_csv_with_and_without_header(tmp_path, field_data):
    p = tmp_path / 'h.csv'
    p.write_text('name,longitude,latitude\na,3.0,50.0\nb,3.0001,50.0001\n')
    assert np.array_equal(read_track(p), [[50.0, 3.0], [50.0001, 3.0001]])
    assert np.array_equal(read_track(field_data / 'tracks/track_18mm_line.csv'),
                          load_waypoints(field_data / 'tracks/track_18mm_line.csv').latlon)
    with pytest.raises(TrackError, match='names no lat'):
        parse_csv('x,y\n1,2\n3,4\n')
    with pytest.raises(TrackError, match=r'<csv>:3: no number'):
        parse_csv('lat,lon\n50,3\n50.1,oops\n')
    # the file's own line numbers, past comments and blank lines (was 'row 7' for line 9)
    with pytest.raises(TrackError, match=r'^h.csv:9: no number in the lat/lon columns'):
        parse_csv('lat,lon\n# notes\n\n50,3\n50,3.1\n50,3.2\n50,3.3\n50,3.4\n50.1,abc\n',
                  'h.csv')
    # one column named, a sniffer could not tell its delimiter: a TrackError, not csv.Error
    with pytest.raises(TrackError, match=r'^h.csv:1: the header \[.lat.\] names no'):
        parse_csv('lat\n50.98,3.77\n', 'h.csv')
    # a comment after a row, as the waypoint loader takes it; quotes; spaces; CR LF
    for text in ('lat,lon # WGS84\n50,3 # start\n50.0001,3.0001\n',
                 '"lat","lon"\n"50","3"\n"50.0001","3.0001"\n',
                 'lon lat\n3   50\n3.0001 50.0001\n',
                 'lat lon # by a tool, v2\n50 3\n50.0001 3.0001\n',
                 'lat; lon\r\n50; 3\r\n50.0001; 3.0001\r\n'):
        assert np.array_equal(parse_csv(text), [[50.0, 3.0], [50.0001, 3.0001]]), text
    # a '#' in a name is no comment; the delimiter is the header's first outside quotes
    for text in ('name,lat,lon\nPoint #1,50,3\n"Plot #2",50.0001,3.0001\n',
                 '"name, note";lat;lon\nA;50;3\nB;50.0001;3.0001\n'):
        assert np.array_equal(parse_csv(text), [[50.0, 3.0], [50.0001, 3.0001]]), text
    with pytest.raises(TrackError, match='a header and no points'):
        parse_csv('lat,lon\n# nothing\n')


def test_an_output_that_cannot_be_written_is_named(tmp_path):
    # a missing folder: one line naming it, exit 1, no traceback (an AB line and a field)
    out = tmp_path / 'nodir' / 'ab.csv'
    b = point_at(LocalFrame(*A), 0.0, 20.0)
    r = make('-o', out, '--ab', *A, *b)
    assert r.returncode == 1 and 'Traceback' not in r.stderr, r.stderr
    assert f'{out}: cannot write: No such file or directory' in r.stderr
    f = LocalFrame(*A)
    corners = [point_at(f, x, y) for x, y in ((0, 0), (20, 0), (20, 10), (0, 10))]
    r = make('-o', out, '--field', *[f'{lat!r},{lon!r}' for lat, lon in corners],
             '--width', 1, '--headland', 2)
    assert r.returncode == 1 and 'Traceback' not in r.stderr, r.stderr
    assert f'{out}: cannot write' in r.stderr


# ----------------------------------------------------------------------------- parallel lines

def test_parallel_4_width_half_metre(tmp_path):
    f = LocalFrame(*A)
    b = point_at(f, 0.0, 20.0)                       # 20 m due north: right of it is east
    out = tmp_path / 'field.waypoint'
    r = make('-o', out, '--ab', *A, *b, '--parallel', 4, '--width', 0.5)
    assert r.returncode == 0, r.stderr
    lines = blocks(out)
    turns = blocks(out, 'turn')
    assert len(lines) == 4 and len(turns) == 3
    # the loader skips '#'; the 0.5 m connectors at 0.02 m have 24 interior points each
    assert [len(t) for t in turns] == [24, 24, 24]
    assert len(load_waypoints(out)) == sum(len(x) for x in lines) + 3 * 24
    assert 'turns in place' in r.stderr
    base = Polyline(f.points_to_local(lines[0]))
    for k, line in enumerate(lines):
        xy = f.points_to_local(line)
        ct = base.project_many(xy)['cross_track_m']
        # line k is k * 0.5 m to the RIGHT of line 1 (negative cross-track), every point
        assert np.allclose(ct, -0.5 * k, atol=1e-3), k
        assert len(line) == 1001
    # serpentine: lines 2 and 4 run back south, each starts next to the previous line's end
    for k in range(1, 4):
        end_prev = f.to_local(*lines[k - 1][-1])
        start = f.to_local(*lines[k][0])
        assert math.hypot(start[0] - end_prev[0], start[1] - end_prev[1]) == \
            pytest.approx(0.5, abs=1e-3)
    north = [f.to_local(*ln[-1])[1] - f.to_local(*ln[0])[1] for ln in lines]
    assert north == pytest.approx([20.0, -20.0, 20.0, -20.0], abs=1e-3)
    # each connector runs straight east from line k's end to line k+1's start, 0.02 m steps
    for k, t in enumerate(turns):
        xy = f.points_to_local(t)
        end_prev = f.to_local(*lines[k][-1])
        assert np.allclose(xy[:, 1], end_prev[1], atol=1e-3)
        assert np.allclose(xy[:, 0] - end_prev[0], 0.02 * np.arange(1, 25), atol=1e-3)


def test_parallel_to_the_left_and_on_a_curve(field_data):
    track = load_waypoints(field_data / 'tracks/slinger7.csv').latlon
    lines = build_lines(track, spacing_m=0.1, parallel=3, width_m=0.5, side='left')
    f = LocalFrame.from_points(track)
    base = Polyline(f.points_to_local(track))        # the given line, as given
    for k, line in enumerate(lines):
        r = base.project_many(f.points_to_local(line))
        ok = ~(r['before_start'] | r['after_end'])
        ct = r['cross_track_m'][ok]
        # every point of line k is k * 0.5 m to the left; where the offset cut the corner
        # of a bend tighter than the offset it is further away, never nearer (< 1 cm more)
        assert np.median(ct) == pytest.approx(0.5 * k, abs=1e-3)
        assert np.all(ct >= 0.5 * k - 1e-3) and np.all(ct <= 0.5 * k + 0.01)
        assert segments_cross(f.points_to_local(line)) is None


def test_inner_offset_of_a_corner_has_its_loop_trimmed():
    # an L: 10 m east then 10 m north; 1 m to the left (inside) the offset of the raw
    # mitred vertices of a dense L (points every 0.1 m) makes a loop at the corner, which
    # the offset must cut
    xs = np.arange(0.0, 10.01, 0.1)
    ell = np.vstack([np.column_stack([xs, 0 * xs]), np.column_stack([0 * xs[1:] + 10, xs[1:]])])
    trimmed = offset_line(ell, 1.0)
    assert segments_cross(trimmed) is None
    d = np.min(np.hypot(trimmed[:, None, 0] - ell[None, :, 0],
                        trimmed[:, None, 1] - ell[None, :, 1]), axis=1)
    assert np.all(d >= 1.0 - 1e-9)
    # the inner corner lands at (9, 1), the mitre point of the two offset legs
    assert np.min(np.hypot(trimmed[:, 0] - 9.0, trimmed[:, 1] - 1.0)) < 1e-6


# ----------------------------------------------------------------------------- teach and repeat

def test_teach_and_repeat_from_a_log(tmp_path, field_data):
    out = tmp_path / 'taught.waypoint'
    log = field_data / 'logs/slinger7.1.log'
    r = make('-o', out, '--from-run', log)
    assert r.returncode == 0, r.stderr
    taught = load_waypoints(out).latlon
    xy = LocalFrame.from_points(taught).points_to_local(taught)
    steps = np.hypot(*np.diff(xy, axis=0).T)
    # 0.02 m along the line; a chord across a vertex of the thinned run is a little shorter
    assert np.all(steps[:-1] <= 0.02 + 1e-4) and np.median(steps) == pytest.approx(0.02, abs=1e-5)
    # the run follows its own taught track to within the chords of the 0.2 m thinning
    ev = evaluate_run(taught, load_log(log))
    assert ev.stats.max_abs_error_m < 0.05
    assert ev.stats.covered_fraction > 0.95


def test_teach_thins_standstill_noise():
    f = LocalFrame(*A)
    rng = np.random.default_rng(1)
    still = rng.normal(0, 0.01, (50, 2))                # 5 s standing, 1 cm GPS noise
    drive = np.column_stack([np.arange(0, 5.0, 0.03), np.zeros(167)])
    xy = np.vstack([still, drive, drive[-1] + rng.normal(0, 0.01, (50, 2))])
    lat, lon = f.to_geodetic(xy[:, 0], xy[:, 1])
    line = teach_line(np.column_stack([lat, lon]), 0.2)
    out = build_lines(line, 0.02)[0]
    assert segments_cross(f.points_to_local(out)) is None
    with pytest.raises(TrackError, match='moved less'):
        teach_line(np.column_stack([lat[:50], lon[:50]]), 0.2)


# ----------------------------------------------------------------------------- refusals

def test_self_crossing_and_zero_length_are_refused():
    figure8 = [[0, 0], [10, 10], [10, 0], [0, 10]]
    assert segments_cross(np.array(figure8, float)) == (0, 2)
    with pytest.raises(TrackError, match='crosses itself'):
        check_line_xy(figure8)
    with pytest.raises(TrackError, match='crosses itself'):
        check_line_xy([[0, 0], [10, 0], [5, 0]])        # retraces itself
    with pytest.raises(TrackError, match='crosses itself'):
        check_line_xy([[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]])   # a closed loop
    assert segments_cross(np.array([[0, 0], [10, 0], [10, 10], [0, 10], [0, 1]], float)) is None
    with pytest.raises(TrackError, match='zero-length'):
        check_line_xy([[1, 1], [1, 1], [1, 1]])
    with pytest.raises(TrackError, match='zero-length'):
        check_line_xy([[1, 1], [1.001, 1]])


@pytest.mark.parametrize('content, message', [
    ('50.98,3.77\n', 'only one waypoint'),
    ('50.98,3.77\n50.98,3.77\n', 'zero-length'),
    ('91.0,3.77\n50.98,3.77\n', 'out of range'),
    ('50.98,3.77\n50.98,190.0\n', 'out of range'),
    ('', 'empty'),
])
def test_make_track_refuses_bad_files(tmp_path, content, message):
    p = tmp_path / 'bad.csv'
    p.write_text(content)
    r = make('-o', tmp_path / 'out.waypoint', '--from', p)
    assert r.returncode == 1
    assert message in r.stderr
    assert not (tmp_path / 'out.waypoint').exists()


def test_make_track_refuses_a_self_crossing_geojson(tmp_path):
    f = LocalFrame(*A)
    xy = np.array([[0, 0], [10, 10], [10, 0], [0, 10]], float)
    lat, lon = f.to_geodetic(xy[:, 0], xy[:, 1])
    p = tmp_path / 'eight.geojson'
    p.write_text(json.dumps({'type': 'LineString',
                             'coordinates': [[b, a] for a, b in zip(lat, lon)]}))
    r = make('-o', tmp_path / 'o.waypoint', '--from', p)
    assert r.returncode == 1 and 'crosses itself' in r.stderr


def test_bad_options_are_refused(tmp_path):
    f = LocalFrame(*A)
    b = point_at(f, 0.0, 20.0)
    r = make('-o', tmp_path / 'o', '--ab', *A, *b, '--parallel', 3)
    assert r.returncode == 1 and '--width' in r.stderr
    r = make('-o', tmp_path / 'o', '--ab', *A, *b, '--spacing', -1)
    assert r.returncode == 1 and '--spacing' in r.stderr
    r = make('-o', tmp_path / 'o', '--ab', *A, *b, '--parallel', 0)
    assert r.returncode == 1 and '--parallel' in r.stderr
    r = make('-o', tmp_path / 'o', '--ab', *A, *b, '--spacing', 0, '--parallel', 2,
             '--width', 60)
    assert r.returncode == 1 and 'would not load' in r.stderr   # 60 m jump between lines
    with pytest.raises(TrackError, match='at least two'):
        build_lines([[50.0, 3.0]])


def test_format_marks_each_line():
    lines = [np.array([[50.0, 3.0], [50.001, 3.0]]), np.array([[50.001, 3.0001], [50.0, 3.0001]])]
    text = format_track(lines)
    assert text.splitlines()[0] == '# line 1' and text.splitlines()[3] == '# line 2'
    # the connector: line 1's end to line 2's start, 0.0001 deg of longitude = 7.0 m at
    # 50 deg N, at 2 m: 3 interior points
    turns = connectors(lines, 2.0)
    assert [len(t) for t in turns] == [3]
    assert np.allclose(turns[0][:, 0], 50.001, atol=1e-9)
    text = format_track(lines, turns)
    assert text.splitlines()[3] == '# turn 1' and text.splitlines()[7] == '# line 2'
    assert connectors(lines, 0)[0].shape == (0, 2)      # spacing 0: the bare jump
    assert format_track(lines[:1]) == '50.0000000000 3.0000000000\n50.0010000000 3.0000000000\n'


def test_save_track_geojson_by_extension(tmp_path):
    lines = [np.array([[50.0, 3.0], [50.001, 3.0]])]
    save_track(tmp_path / 'x.json', lines)
    assert json.loads((tmp_path / 'x.json').read_text())['type'] == 'Feature'


def test_a_long_track_names_its_only_crossing():
    # 6,000 segments of a spiral opening outwards (simple), then a last segment straight
    # back across the middle: the pair found is (the segment crossed first, the last one)
    t = np.linspace(0.0, 12 * math.pi, 6001)
    xy = np.column_stack([(1 + t) * np.cos(t), (1 + t) * np.sin(t)])
    assert segments_cross(xy) is None
    crossed = np.vstack([xy, [[0.0, 0.0]]])
    i, j = segments_cross(crossed)
    assert j == len(crossed) - 2
    assert i < j - 1


def test_antenna_to_base_moves_a_taught_line_under_the_centre():
    # a line taught northwards with the antenna 0.3 m ahead and 0.2 m left of the centre:
    # the centre was 0.3 m south and 0.2 m east (right of a robot facing north)
    from p2p_nav_core.geo.tracks import antenna_to_base
    f = LocalFrame(50.98, 3.78)
    lat, lon = f.to_geodetic(np.zeros(21), np.arange(21) * 0.5)
    base = antenna_to_base(np.column_stack([lat, lon]), 0.3, 0.2)
    xy = f.points_to_local(base)
    assert np.allclose(xy[:, 0], 0.2, atol=1e-6)
    assert np.allclose(xy[:, 1], np.arange(21) * 0.5 - 0.3, atol=1e-6)
    same = antenna_to_base(np.column_stack([lat, lon]), 0.0, 0.0)
    assert np.allclose(same, np.column_stack([lat, lon]))
