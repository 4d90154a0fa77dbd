"""Whole fields (p2p_nav_core.geo.field), ROS-free; expectations worked out by hand.

The main case is the issue's field: 30 m x 20 m, 0.5 m swaths, 2 m headland, so the inner
field is 26 m x 16 m (x 2..28, y 2..18 east/north of the first corner) = 416 m^2.
"""
import json
import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from shapely.geometry import LineString, Point, Polygon

from p2p_nav_core.geo import field as F
from p2p_nav_core.geo.geodesy import LocalFrame
from p2p_nav_core.geo.tracks import TrackError
from p2p_nav_core.geo.waypoints import load_waypoints, parse_waypoints

DATUM = (50.9824501559, 3.7779337071)          # the first point of the authors' line track
FRAME = LocalFrame(*DATUM)
RECT = [[0, 0], [30, 0], [30, 20], [0, 20]]
L_SHAPE = [[0, 0], [30, 0], [30, 10], [10, 10], [10, 20], [0, 20]]
U_SHAPE = [[0, 0], [30, 0], [30, 20], [20, 20], [20, 8], [10, 8], [10, 20], [0, 20]]


def latlon(xy):
    xy = np.asarray(xy, dtype=float)
    lat, lon = FRAME.to_geodetic(xy[:, 0], xy[:, 1])
    return np.column_stack([lat, lon])


def field(xy=RECT, headland_m=2.0, width_m=0.5):
    return F.make_field(latlon(xy), headland_m, width_m)


@pytest.fixture(scope='module')
def rect_pivot():
    return F.plan_field(field(), 'auto', 'pivot')


def left_of_travel(xy, offset_m):
    """The path moved ``offset_m`` to the left of its direction of travel."""
    d = np.gradient(xy, axis=0)
    d /= np.hypot(*d.T)[:, None]
    return xy + offset_m * np.column_stack([-d[:, 1], d[:, 0]])


# ----------------------------------------------------------------------------- boundary

def test_inner_field_of_the_rectangle_is_26_by_16():
    f = field()
    assert f.inner.bounds == pytest.approx((2.0, 2.0, 28.0, 18.0), abs=1e-6)
    assert f.inner.area == pytest.approx(26 * 16, abs=1e-4)
    assert f.boundary_xy[0] == pytest.approx([0.0, 0.0], abs=1e-9)   # frame at corner 1


def test_boundary_formats_give_the_same_corners(tmp_path):
    ll = latlon(RECT)
    ring = [[lon, lat] for lat, lon in ll] + [[ll[0, 1], ll[0, 0]]]    # closed, lon first
    gj = tmp_path / 'f.geojson'
    gj.write_text(json.dumps({'type': 'FeatureCollection', 'features': [
        {'type': 'Feature', 'properties': {},
         'geometry': {'type': 'Polygon', 'coordinates': [ring]}}]}))
    kml = tmp_path / 'f.kml'
    coords = ' '.join(f'{float(lon)!r},{float(lat)!r},0' for lon, lat in ring)
    kml.write_text('<?xml version="1.0"?><kml xmlns="http://www.opengis.net/kml/2.2">'
                   '<Placemark><Polygon><outerBoundaryIs><LinearRing><coordinates>'
                   f'{coords}</coordinates></LinearRing></outerBoundaryIs></Polygon>'
                   '</Placemark></kml>')
    txt = tmp_path / 'corners.txt'
    txt.write_text('# my field\n' + ''.join(f'{float(lat)!r},{float(lon)!r}\n' for lat, lon in ll))
    cli = [f'{float(lat)!r},{float(lon)!r}' for lat, lon in ll]
    for src in (gj, kml, txt, cli, ' '.join(cli)):
        got = F.read_boundary(src if not hasattr(src, 'suffix') else str(src))
        assert got.shape == (4, 2), src                   # the closing corner dropped
        assert np.allclose(got, ll, atol=1e-12), src


def test_bad_boundaries_are_refused(tmp_path):
    with pytest.raises(TrackError, match='at least 3'):
        F.check_boundary(latlon([[0, 0], [10, 0]]), 'two.txt')
    with pytest.raises(TrackError, match=r'bowtie\.txt: the polygon is not simple'):
        F.check_boundary(latlon([[0, 0], [10, 10], [10, 0], [0, 10]]), 'bowtie.txt')
    with pytest.raises(TrackError, match='no area'):
        F.check_boundary(latlon([[0, 0], [10, 0], [20, 0]]))
    with pytest.raises(TrackError, match='leaves nothing'):
        field(headland_m=10.0)                             # 20 m wide: 2 x 10 m headland
    # two 10 m squares joined by a 2 m wide neck: a 2 m headland cuts the neck
    with pytest.raises(TrackError, match='splits the field into 2 parts'):
        field([[0, 0], [10, 0], [10, 4], [14, 4], [14, 0], [24, 0], [24, 10], [14, 10],
               [14, 6], [10, 6], [10, 10], [0, 10]])
    with pytest.raises(TrackError, match='width must be > 0'):
        field(width_m=0.0)
    holed = tmp_path / 'holed.geojson'
    sq = [[3.0, 50.0], [3.001, 50.0], [3.001, 50.001], [3.0, 50.001], [3.0, 50.0]]
    holed.write_text(json.dumps({'type': 'Polygon', 'coordinates': [sq, sq]}))
    with pytest.raises(TrackError, match=r'holed\.geojson: .*hole'):
        F.read_boundary(str(holed))
    line = tmp_path / 'line.geojson'
    line.write_text(json.dumps({'type': 'LineString', 'coordinates': sq}))
    with pytest.raises(TrackError, match='no Polygon'):
        F.read_boundary(str(line))
    with pytest.raises(TrackError, match='corners on the command line'):
        F.read_boundary(['50.0,3.0', '50.0,3.001', 'x,y'])


# ----------------------------------------------------------------------------- swaths

def test_auto_angle_runs_along_the_long_side_with_32_swaths(rect_pivot):
    p = rect_pivot
    # along x (30 m side): 16 m / 0.5 m = 32 swaths; along y it would be 26 / 0.5 = 52
    assert math.degrees(p.angle_rad) == pytest.approx(0.0, abs=1e-6)
    assert F.swath_count(p.field.inner, 0.5, math.pi / 2) == 52
    assert len(p.swaths) == 32 and len(p.turns) == 31
    for k, s in enumerate(p.swaths):
        y = 2.25 + 0.5 * k                                 # first and last 0.25 m inside
        assert np.allclose(s[:, 1], y, atol=1e-6), k
        xs = (2.0, 28.0) if k % 2 == 0 else (28.0, 2.0)    # serpentine
        assert s[0, 0] == pytest.approx(xs[0], abs=1e-6)
        assert s[-1, 0] == pytest.approx(xs[1], abs=1e-6)
        assert len(s) == 1301                              # 26 m at 0.02 m
    st = F.plan_stats(p)
    # 32 x 26 m of swaths + 31 x 0.5 m of straight connectors
    assert st.swath_length_m == pytest.approx(832.0, abs=1e-6)
    assert st.path_length_m == pytest.approx(847.5, abs=1e-6)
    assert st.time_s(0.3) == pytest.approx(2825.0, abs=1e-4)


def test_given_angle_and_a_width_that_does_not_divide():
    # 90 deg: swaths run north, 26 m / 0.5 = 52 of them, each 16 m, the first on the
    # east side (the lines are laid out to the left of the swath direction, here west)
    p = F.plan_field(field(), 90.0)
    assert len(p.swaths) == 52
    assert np.allclose([s[0, 0] for s in p.swaths], 27.75 - 0.5 * np.arange(52), atol=1e-6)
    assert np.allclose([F._length(s) for s in p.swaths], 16.0, atol=1e-6)
    # 16 m / 0.6 m = 26.7: 27 swaths 0.6 m apart from y = 2.3, the last moved in to 17.7
    p = F.plan_field(field(width_m=0.6), 0.0)
    ys = [s[0, 1] for s in p.swaths]
    assert len(ys) == 27
    assert ys[:26] == pytest.approx(2.3 + 0.6 * np.arange(26), abs=1e-6)
    assert ys[26] == pytest.approx(17.7, abs=1e-6)


def test_l_shaped_field():
    f = field(L_SHAPE)
    assert f.inner.area == pytest.approx(26 * 6 + 6 * 10, abs=1e-4)
    p = F.plan_field(f)
    assert math.degrees(p.angle_rad) == pytest.approx(0.0, abs=1e-6)
    lengths = [F._length(s) for s in p.swaths]
    # y 2.25 .. 7.75: 12 swaths of 26 m; y 8.25 .. 17.75 in the 6 m arm: 20 of 6 m
    assert lengths == pytest.approx([26.0] * 12 + [6.0] * 20, abs=1e-6)
    assert F.plan_stats(p).turn_length_m == pytest.approx(31 * 0.5, abs=1e-6)


def test_concave_field_splits_lines_into_blocks():
    f = field(U_SHAPE)
    p = F.plan_field(f, 0.0)
    lengths = [round(F._length(s), 6) for s in p.swaths]
    # inner: y 2..6 across (8 lines of 26 m), then two arms x 2..8 and 22..28 up to y 18:
    # 24 lines cut in two = 48 swaths of 6 m
    assert len(p.swaths) == 56 and sorted(lengths) == [6.0] * 48 + [26.0] * 8
    notch = Polygon([[10, 8], [20, 8], [20, 20], [10, 20]])
    long_turns = []
    for k, t in enumerate(p.turns):
        path = LineString(np.vstack([p.swaths[k][-1], t, p.swaths[k + 1][0]]))
        assert not notch.buffer(-1e-6).intersects(path), k      # never across the notch
        assert f.outer.buffer(1e-6).covers(path), k
        if path.length > 1.0:
            long_turns.append(path.length)
    # the bottom's 8th swath ends west at x 2, next to the left arm's first (0.5 m); the
    # left arm's 24th ends at (2, 17.75), and the right arm is entered at (22, 6.25) round
    # the notch: 0.25 up + 6 east + 12 down + 14 east + 0.25 up = 32.5 m (exactly: the
    # corners are kept as points, where the robot pivots; resampled as one line they
    # would be cut, 0.006 m shorter each)
    assert long_turns == pytest.approx([32.5], abs=1e-6)
    # each arm is driven as one block: its 24 swaths follow each other
    arm = [k for k, s in enumerate(p.swaths) if s[0, 0] > 20.0 or s[-1, 0] > 20.0]
    arm = [k for k in arm if F._length(p.swaths[k]) < 7]
    assert arm == list(range(arm[0], arm[0] + 24))


# ----------------------------------------------------------------------------- turns

def test_pivot_turns_run_along_the_headland_side(rect_pivot):
    outer = rect_pivot.field.outer.buffer(1e-6)
    for k, t in enumerate(rect_pivot.turns):
        x = 28.0 if k % 2 == 0 else 2.0                    # east end after odd swaths
        assert np.allclose(t[:, 0], x, atol=1e-6)
        # between swath k's y and swath k+1's, interior points every 0.02 m: 24 of them
        assert len(t) == 24
        assert np.allclose(t[:, 1], 2.25 + 0.5 * k + 0.02 * np.arange(1, 25), atol=1e-6)
        assert all(outer.covers(Point(q)) for q in t)


def test_arc_turn_semicircle_when_half_width_is_above_the_radius():
    p = F.plan_field(field(), 0.0, 'arc', min_turn_radius_m=0.25)
    t = p.turns[0]                                         # swath 1 ends at (28, 2.25)
    r = np.hypot(t[:, 0] - 28.0, t[:, 1] - 2.5)
    assert np.allclose(r, 0.25, atol=1e-4)                 # chord sag at 0.02 m: 0.2 mm
    assert t[:, 0].max() == pytest.approx(28.25, abs=1e-3)
    # pi * 0.25 per turn, 31 turns
    assert F.plan_stats(p).turn_length_m == pytest.approx(31 * math.pi * 0.25, abs=0.01)
    assert p.turns[1][:, 0].min() == pytest.approx(1.75, abs=1e-3)   # west end: beyond x=2


def test_bulb_turn_when_the_swath_is_narrower_than_the_turning_circle():
    # W/2 = 0.25 < r = 0.5: three arcs of 0.5 m; the middle centre sqrt((2r)^2 -
    # (W/2 + r)^2) = sqrt(1 - 0.5625) = 0.6614 m beyond the end, reach 1.1614 m; turned
    # angle 2 * (90 - atan2(0.75, 0.6614)) + 180 + 2 * (that) = 345.6 deg -> 3.016 m
    p = F.plan_field(field(), 0.0, 'arc', min_turn_radius_m=0.5)
    t = p.turns[0]
    assert t[:, 0].max() == pytest.approx(28.0 + 1.1614, abs=1e-3)
    assert t[:, 1].min() == pytest.approx(2.0, abs=1e-3)   # swings 0.25 m out, then round
    assert t[:, 1].max() == pytest.approx(3.0, abs=1e-3)
    assert F.plan_stats(p).turn_length_m / 31 == pytest.approx(3.016, abs=0.002)
    # a 1 m headland cannot hold a 1.16 m bulb: refused, naming the swaths
    with pytest.raises(TrackError, match='turn from swath 1 to swath 2 .*min_turn_radius_m'):
        F.plan_field(field(headland_m=1.0), 0.0, 'arc', min_turn_radius_m=0.5)
    with pytest.raises(TrackError, match='--turn'):
        F.plan_field(field(), 0.0, 'loop')


# ----------------------------------------------------------------------------- file

def test_track_file_round_trip(tmp_path, rect_pivot):
    out = tmp_path / 'field.waypoint'
    text = F.save_field_track(out, rect_pivot)
    lines = text.splitlines()
    assert lines[0].startswith('# field ') and lines[1] == '# headland_m 2 width_m 0.5'
    assert lines[2] == '# swath 1'
    track = load_waypoints(out)                            # point_creator's loader
    boundary, headland, width = F.parse_field_header(text)
    assert np.allclose(boundary, latlon(RECT), atol=1e-9) and (headland, width) == (2, 0.5)
    secs = F.track_sections(text)
    assert [(s.kind, s.number) for s in secs[:3]] == [('swath', 1), ('turn', 1), ('swath', 2)]
    assert len(secs) == 63 and secs[-1].stop == len(track)
    xy = FRAME.points_to_local(track.latlon)
    swaths = [s for s in secs if s.kind == 'swath']
    turns = [s for s in secs if s.kind == 'turn']
    for s, want in zip(swaths, rect_pivot.swaths):
        assert np.allclose(xy[s.start:s.stop], want, atol=1e-6)
    for s, want in zip(turns, rect_pivot.turns):
        assert np.allclose(xy[s.start:s.stop], want, atol=1e-6)
    assert F.parse_field_header('50 3\n50.1 3\n') == (None, None, None)
    with pytest.raises(TrackError, match='not numbers'):
        F.parse_field_header('# field 50 x; 50 3\n')
    parse_waypoints(text)                                  # the gap checks pass


# ----------------------------------------------------------------------------- coverage

def _coverage(plan, driven):
    text = F.field_track_text(plan)
    track_xy = np.vstack([plan.xy()])
    return F.coverage(plan.field.boundary_xy, plan.field.headland_m, plan.field.width_m,
                      driven, F.track_sections(text), track_xy)


def test_coverage_of_the_perfect_path_is_complete(rect_pivot):
    c = _coverage(rect_pivot, rect_pivot.xy())
    assert c.inner_area_m2 == pytest.approx(416.0, abs=1e-4)
    assert c.covered_fraction == pytest.approx(1.0, abs=1e-9)
    assert c.overlap_area_m2 == pytest.approx(0.0, abs=1e-6)
    assert c.skipped_area_m2 == pytest.approx(0.0, abs=1e-6)
    assert c.n_turns == 31 and len(c.swaths) == 32
    # 26 m at 0.02 m = 1301 points, those from 1 m on: 1251
    assert all(s.max_abs_error_m == 0.0 and s.n_samples == 1251 for s in c.swaths)


def test_a_perfect_run_through_lat_lon_lists_no_skipped_area(rect_pivot):
    # the plan's points written as a log's fixes (lat/lon to 1e-10 deg) and read back:
    # the union of the touching strips leaves zero-width slivers along their seams
    # (118 of them listed, 0.0015 m^2 in all, before), none of them a gap
    lat, lon = FRAME.to_geodetic(rect_pivot.xy()[:, 0], rect_pivot.xy()[:, 1])
    back = FRAME.points_to_local(np.c_[np.round(lat, 10), np.round(lon, 10)])
    c = _coverage(rect_pivot, back)
    assert c.skipped_area_m2 < 0.01 and c.skipped_polygons == []


def test_a_swath_not_driven_has_null_errors_in_json(rect_pivot):
    # the first half of the plan driven: the swaths after it have no samples, and their
    # errors are null in JSON (NaN is no JSON: a strict parser refused the whole line)
    xy = rect_pivot.xy()
    c = _coverage(rect_pivot, xy[:len(xy) // 2])
    undriven = [s for s in c.as_dict()['swaths'] if s['n_samples'] == 0]
    assert undriven and all(s['max_abs_error_m'] is None and s['rms_error_m'] is None
                            for s in undriven)
    json.dumps(c.as_dict(), allow_nan=False)
    # the half not driven is one real gap, listed
    assert len([g for g in c.skipped_polygons if Polygon(g).area > 1.0]) >= 1


def test_coverage_of_a_path_0p1_m_north_skips_a_strip(rect_pivot):
    c = _coverage(rect_pivot, rect_pivot.xy() + [0.0, 0.1])
    # every strip 0.1 m north: they still touch; the bottom 26 m x 0.1 m is unworked
    assert c.skipped_area_m2 == pytest.approx(2.6, abs=1e-6)
    assert c.covered_fraction == pytest.approx(1.0 - 2.6 / 416.0, abs=1e-9)
    assert c.overlap_area_m2 == pytest.approx(0.0, abs=1e-6)
    # the strip (union round-off may hang a zero-width spike on it)
    strip = [Polygon(g) for g in c.skipped_polygons if Polygon(g).area > 1e-3]
    assert len(strip) == 1 and strip[0].area == pytest.approx(2.6, abs=1e-6)
    assert strip[0].bounds[:3] == pytest.approx((2, 2, 28), abs=1e-6)
    for s in c.swaths:
        assert s.max_abs_error_m == pytest.approx(0.1, abs=1e-9)
        assert s.rms_error_m == pytest.approx(0.1, abs=1e-9)


def test_overlap_of_two_passes_left_of_travel():
    # 30 x 5 m, 2 m headland: inner 26 x 1 m, two swaths at y 2.25 (east) and 2.75 (west).
    # 0.1 m left of travel: swath 1 -> y 2.35 (sweeps 2.1..2.6), swath 2 -> 2.65 (2.4..2.9)
    # overlap 26 x 0.2 = 5.2 m^2, skipped 26 x 0.1 at each side = 5.2 m^2
    p = F.plan_field(field([[0, 0], [30, 0], [30, 5], [0, 5]]), 0.0, 'arc',
                     min_turn_radius_m=0.25)
    c = _coverage(p, left_of_travel(p.xy(), 0.1))
    assert len(p.swaths) == 2
    # within 0.005 m^2: the offset of a swath's end point is diagonal (the gradient there
    # mixes the swath and the turn), which moves the end of its strip by under 0.02 m,
    # under 0.02 x 0.5 = 0.01 m^2 per end; measured 5.19895 m^2
    assert c.overlap_area_m2 == pytest.approx(5.2, abs=0.005)
    assert c.skipped_area_m2 == pytest.approx(5.2, abs=0.005)
    assert c.covered_fraction == pytest.approx(0.8, abs=0.005 / 26)
    assert sum(Polygon(g).area > 0.01 for g in c.skipped_polygons) == 2   # the two strips


def test_slanted_headland_sides_leave_triangles_at_the_strip_ends():
    # a trapezoid, sides slanted 5 m in 20 m (1/4): with a 3 m headland the inner field is
    # y 3..17, 14 / 0.5 = 28 swaths. A strip's flat end is square to the swath, the inner
    # side slanted: each end leaves a triangle of legs W/2 = 0.25 m and 0.25 / 4 m,
    # 0.5 x 0.25 x 0.0625 = 0.0078125 m^2, 56 ends = 0.4375 m^2; measured 0.43870 (the
    # pivot connector runs along the slanted side, and a pass may start on its last
    # 0.02 m step): within 0.002 m^2
    p = F.plan_field(field([[0, 0], [30, 0], [25, 20], [5, 20]], headland_m=3.0), 'auto')
    assert len(p.swaths) == 28
    c = _coverage(p, p.xy())
    assert c.skipped_area_m2 == pytest.approx(0.4375, abs=0.002)
    assert c.overlap_area_m2 == pytest.approx(0.0, abs=1e-6)
    outer = p.field.outer.buffer(1e-6)
    assert all(outer.covers(Point(q)) for t in p.turns for q in t)


def test_points_are_assigned_in_driving_order(rect_pivot):
    """A wobble 0.3 m towards the next swath stays on its swath (its nearest track point
    would be swath 2's, 0.2 m away, against 0.3 m from its own)."""
    xy = rect_pivot.xy().copy()
    xy[600:650, 1] += 0.3                                  # mid swath 1 (y 2.25 -> 2.55)
    c = _coverage(rect_pivot, xy)
    assert np.all(c.assigned[600:650] == 0)
    assert c.swaths[0].max_abs_error_m == pytest.approx(0.3, abs=1e-9)
    assert c.swaths[1].max_abs_error_m == pytest.approx(0.0, abs=1e-9)
    assert np.all(np.diff(c.assigned) >= 0)


# ----------------------------------------------------------------------------- make_track

REPO = pathlib.Path(__file__).resolve().parents[4]


def run(script, *args):
    return subprocess.run([sys.executable, str(REPO / 'scripts' / script), *map(str, args)],
                          capture_output=True, text=True, timeout=120)


def test_make_track_field_from_corners_and_geojson(tmp_path):
    ll = latlon(RECT)
    out = tmp_path / 'field.waypoint'
    r = run('make_track', '--field', *[f'{float(lat)!r},{float(lon)!r}' for lat, lon in ll],
            '--width', 0.5, '--headland', 2, '-o', out)
    assert r.returncode == 0, r.stderr
    # 847.5 m at 0.3 m/s = 2825 s
    assert '32 swaths at 0.0 deg' in r.stdout and '31 pivot turns' in r.stdout
    assert 'path 847.5 m' in r.stdout and '2825 s' in r.stdout
    text = out.read_text()
    assert len(load_waypoints(out)) == sum(s.stop - s.start for s in F.track_sections(text))
    gj = tmp_path / 'f.geojson'
    gj.write_text(json.dumps({'type': 'Feature', 'geometry': {
        'type': 'Polygon', 'coordinates': [[[lon, lat] for lat, lon in ll]]}}))
    r = run('make_track', '--field', gj, '--width', 0.5, '--headland', 2, '--angle', 90,
            '--turn', 'arc', '--min-turn-radius-m', 0.25, '-o', tmp_path / 'f90.waypoint')
    assert r.returncode == 0, r.stderr
    assert '52 swaths at 90.0 deg' in r.stdout and '51 arc turns' in r.stdout
    r = run('make_track', '--field', gj, '--width', 0.5, '-o', tmp_path / 'x.waypoint')
    assert r.returncode == 1 and '--headland' in r.stderr
    r = run('make_track', '--field', gj, '--width', 0.5, '--headland', 1, '--turn', 'arc',
            '-o', tmp_path / 'x.waypoint')
    assert r.returncode == 1 and 'f.geojson: the turn from swath 1 to swath 2' in r.stderr
    assert not (tmp_path / 'x.waypoint').exists()
    r = run('make_track', '--field', gj, '--width', 0.5, '--headland', 2, '--spacing', 0,
            '-o', tmp_path / 'x.waypoint')
    assert r.returncode == 1 and '--spacing > 0' in r.stderr


# ----------------------------------------------------------------------------- evaluate_run

def test_evaluate_run_field_on_a_synthetic_log(tmp_path):
    """A 10 m x 6 m field, 0.5 m swaths, 2 m headland: inner 6 m x 2 m = 12 m^2, 4 swaths
    of 6 m and 3 pivot turns of 0.5 m = 25.5 m. The log drives the track 0.1 m north of it
    at 0.3 m/s (0.02 m / 0.3 m/s between positions): the bottom 6 m x 0.1 m strip is
    skipped (0.6 m^2, 95 % covered), the strips still touch (no overlap), every swath is
    0.1 m off; 1276 positions over 85 s = 25.5 m / 0.3 m/s."""
    ll = latlon([[0, 0], [10, 0], [10, 6], [0, 6]])
    track = tmp_path / 'small.waypoint'
    r = run('make_track', '--field', *[f'{float(lat)!r},{float(lon)!r}' for lat, lon in ll],
            '--width', 0.5, '--headland', 2, '-o', track)
    assert r.returncode == 0, r.stderr
    xy = FRAME.points_to_local(load_waypoints(track).latlon) + [0.0, 0.1]
    lat, lon = FRAME.to_geodetic(xy[:, 0], xy[:, 1])
    stamps = 1000.0 + np.arange(len(xy)) * 0.02 / 0.3
    log = tmp_path / 'small.log'
    log.write_text(''.join(f'{a:.10f},{b:.10f},{s:.4f}\n' for a, b, s in zip(lat, lon, stamps)))
    # the boundary and the widths from the track's header
    r = run('evaluate_run', '--track', track, '--log', log, '--json')
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)['field']
    # the written lat/lon round positions to ~10 um: areas within 1e-3 m^2
    assert d['inner_area_m2'] == pytest.approx(12.0, abs=1e-3)
    assert d['skipped_area_m2'] == pytest.approx(0.6, abs=1e-3)
    assert d['covered_fraction'] == pytest.approx(0.95, abs=1e-4)
    assert d['overlap_area_m2'] == pytest.approx(0.0, abs=1e-3)
    assert d['n_turns'] == 3 and len(d['swaths']) == 4
    assert d['total_time_s'] == pytest.approx(85.0, abs=1e-3)
    assert d['path_length_m'] == pytest.approx(25.5, abs=1e-3)
    for s in d['swaths']:
        assert s['max_abs_error_m'] == pytest.approx(0.1, abs=1e-4)
        # 6 m at 0.02 m = 301 points, 251 from 1 m on (250 when 1 m lands a hair short)
        assert s['n_samples'] in (250, 251)
    # given on the command line, a 1 m headland: inner 8 m x 4 m; the same 4 swaths cover
    # y 2.1..4.1 of y 1..5 over x 2..8: 32 - 6 x 2 = 20 m^2 skipped
    plot = tmp_path / 'run.png'
    r = run('evaluate_run', '--track', track, '--log', log, '--field',
            *[f'{float(a)!r},{float(b)!r}' for a, b in ll], '--headland', 1, '--plot', plot)
    assert r.returncode == 0, r.stderr
    assert 'covered 37.50% of the inner field' in r.stdout and 'skipped 20.00 m^2' in r.stdout
    assert '| 4 | 0.100 | 0.100 |' in r.stdout and '3 turns; total time 85.0 s' in r.stdout
    field_png = tmp_path / 'run_field.png'
    assert field_png.stat().st_size > 10000 and field_png.read_bytes()[:4] == b'\x89PNG'
    # the run after the corners, or after a boundary file: a run, not one more corner
    # (nargs='+' took it: 'no run given')
    corner_file = tmp_path / 'corners.txt'
    corner_file.write_text(''.join(f'{float(a)!r},{float(b)!r}\n' for a, b in ll))
    for where in ([f'{float(a)!r},{float(b)!r}' for a, b in ll], [corner_file]):
        r = run('evaluate_run', '--track', track, '--field', *where, log, '--headland', 1)
        assert r.returncode == 0, r.stderr
        assert 'covered 37.50% of the inner field' in r.stdout
    # no field: the plain keys only
    plain = tmp_path / 'plain.waypoint'
    plain.write_text(''.join(line + '\n' for line in track.read_text().splitlines()
                             if not line.startswith(('# field', '# headland_m'))))
    r = run('evaluate_run', '--track', plain, '--log', log, '--json')
    assert r.returncode == 0 and 'field' not in json.loads(r.stdout)
    corners = [f'{float(a)!r},{float(b)!r}' for a, b in ll]
    r = run('evaluate_run', '--track', plain, '--log', log, '--field', *corners)
    assert r.returncode == 1 and '--headland' in r.stderr
