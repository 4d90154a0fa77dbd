"""Resampling and signed cross-track distance (left of travel positive)."""
import math

import numpy as np
import pytest

from p2p_nav_core.geo.polyline import (Polyline, chord_directions, drop_repeats, offset_points,
                                      resample)


def test_resample_straight_line_spacing_and_ends():
    pts = resample([[0, 0], [1, 0]], 0.3)
    # Stations 0, 0.3, 0.6, 0.9 and the end 1.0 (a shorter last interval).
    assert np.allclose(pts[:, 0], [0, 0.3, 0.6, 0.9, 1.0]) and np.allclose(pts[:, 1], 0)


def test_resample_exact_multiple_has_no_duplicate_end():
    pts = resample([[0, 0], [0, 2]], 0.5)
    assert len(pts) == 5 and np.allclose(pts[-1], [0, 2])


def test_resample_follows_corners():
    # L-shape 1 m east then 1 m north, spacing 0.5: the point at s=1.5 is (1, 0.5).
    pts = resample([[0, 0], [1, 0], [1, 1]], 0.5)
    assert np.allclose(pts, [[0, 0], [0.5, 0], [1, 0], [1, 0.5], [1, 1]])
    seg = np.hypot(*np.diff(pts, axis=0).T)
    assert np.allclose(seg, 0.5)


def test_resample_rejects_bad_input():
    with pytest.raises(ValueError):
        resample([[0, 0], [1, 0]], 0.0)
    with pytest.raises(ValueError):
        resample([[0, 0], [0, 0]], 0.1)


def test_drop_repeats():
    assert len(drop_repeats([[0, 0], [0, 0], [1, 0], [1, 0]])) == 2


def test_sign_left_positive_and_along_track():
    line = Polyline([[0, 0], [10, 0]])          # travelling east
    p = line.project(3.0, 0.5)                   # north of an eastward line = left
    assert p.cross_track_m == pytest.approx(0.5)
    assert p.along_track_m == pytest.approx(3.0)
    assert line.cross_track(3.0, -0.25) == pytest.approx(-0.25)
    # The same points against the reversed line swap sides.
    back = Polyline([[10, 0], [0, 0]])
    assert back.cross_track(3.0, 0.5) == pytest.approx(-0.5)
    assert back.project(3.0, 0.5).along_track_m == pytest.approx(7.0)


def test_diagonal_hand_worked():
    # Line from (0,0) towards (1,1); point (1,0): distance 1/sqrt(2), right of travel.
    line = Polyline([[0, 0], [2, 2]])
    p = line.project(1.0, 0.0)
    assert p.cross_track_m == pytest.approx(-1 / math.sqrt(2))
    assert p.along_track_m == pytest.approx(1 / math.sqrt(2))
    assert p.closest == pytest.approx((0.5, 0.5))


def test_before_start_and_after_end():
    line = Polyline([[0, 0], [1, 0], [2, 0]])
    assert line.project(-0.5, 0.1).before_start
    assert line.project(2.5, 0.1).after_end
    mid = line.project(1.5, 0.1)
    assert not mid.before_start and not mid.after_end and mid.segment == 1
    assert line.length_m == pytest.approx(2.0)


def test_inside_corner_takes_the_nearer_segment():
    line = Polyline([[0, 0], [4, 0], [4, 4]])   # east, then north (a left turn)
    p = line.project(3.5, 1.0)                   # 1.0 from seg 0, 0.5 from seg 1
    assert p.segment == 1
    assert p.cross_track_m == pytest.approx(0.5)  # west of a northward line = left


def test_project_many_matches_project():
    rng = np.random.default_rng(1)
    line = Polyline(np.cumsum(rng.normal(size=(20, 2)), axis=0))
    q = rng.normal(scale=3, size=(50, 2))
    r = line.project_many(q)
    for i, (x, y) in enumerate(q):
        p = line.project(x, y)
        assert r['cross_track_m'][i] == pytest.approx(p.cross_track_m)
        assert r['along_track_m'][i] == pytest.approx(p.along_track_m)
    # |cross-track| is the distance to the nearest point of the polyline.
    dense = resample(line.points, 0.001)
    for i in range(0, 50, 7):
        dmin = np.min(np.hypot(*(dense - q[i]).T))
        assert abs(r['cross_track_m'][i]) == pytest.approx(dmin, abs=1e-3)


# --- offset_points: the live sideways shift (point_creator ~line_offset_m) ------------

def test_offset_straight_line_moves_every_point_by_the_offset():
    # a line heading north-east: its left normal is (-1, 1) / sqrt 2; every point, the
    # ends included, moves by exactly 0.1 m along it (and by 0.25 m right for -0.25)
    pts = [(0.0, 0.0), (1.0, 1.0), (2.0, 2.0), (2.5, 2.5)]
    n = np.array([-1.0, 1.0]) / math.sqrt(2)
    for off in (0.1, -0.25):
        moved = offset_points(pts, off)
        assert moved.shape == (4, 2)
        assert np.allclose(moved - np.array(pts), off * n, atol=1e-12)
    assert np.allclose(offset_points(pts, 0.0), pts)


def test_offset_l_track_mitres_the_corner():
    # east 0 -> 2, then north 2 -> 4 (points every 1 m; the 0.2 m chord stays on one
    # segment). Left of east is north, left of north is west. Offset 0.1 m:
    # * east leg points (0, 0), (1, 0): +0.1 in y; north leg (2, 1), (2, 2): -0.1 in x;
    # * the corner (2, 0), a 90 deg turn: along the bisector of north and west,
    #   (-1, 1) / sqrt 2, by 0.1 / cos(45 deg) = 0.1414 m -> (1.9, 0.1), which is 0.1 m
    #   from both legs (the mitre rule: no point moves more than offset / cos(turn / 2))
    pts = [(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (2.0, 1.0), (2.0, 2.0)]
    moved = offset_points(pts, 0.1)
    assert np.allclose(moved, [(0.0, 0.1), (1.0, 0.1), (1.9, 0.1), (1.9, 1.0), (1.9, 2.0)],
                       atol=1e-12)
    shift = np.hypot(*(moved - np.array(pts)).T)
    assert shift.max() == pytest.approx(0.1 / math.cos(math.pi / 4))
    assert np.all(shift <= 0.1 / math.cos(math.pi / 4) + 1e-12)


def test_offset_dense_l_stays_within_the_mitre_bound():
    # the same L resampled every 0.05 m: points within the chord of the corner see part of
    # the turn; each moves at least the offset and at most offset / cos(45 deg)
    pts = resample([(0.0, 0.0), (2.0, 0.0), (2.0, 2.0)], 0.05)
    shift = np.hypot(*(offset_points(pts, -0.3) - pts).T)
    assert np.all(shift >= 0.3 - 1e-12)
    assert np.all(shift <= 0.3 / math.cos(math.pi / 4) + 1e-12)
    assert shift.max() == pytest.approx(0.3 / math.cos(math.pi / 4))


def test_offset_hairpin_is_capped():
    # east to (1, 0), then straight back west: the normals cancel at the turn point, which
    # moves by the offset along the normal of the way in (north); a 150 deg turn (cos 15
    # deg = 0.26) is capped at max_mitre = 2 times the offset
    moved = offset_points([(0.0, 0.0), (1.0, 0.0), (0.0, 0.0)], 0.1)
    assert np.allclose(moved[1], (1.0, 0.1))
    a = math.radians(150)
    pts = [(0.0, 0.0), (1.0, 0.0), (1.0 + math.cos(a), math.sin(a))]
    shift = np.hypot(*(offset_points(pts, 0.1) - np.array(pts)).T)
    assert shift[1] == pytest.approx(0.2)


def test_chord_directions_and_errors():
    back, ahead = chord_directions([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0)])
    # into (1, 0): east; out of it: north; the ends take their only side
    assert np.allclose(back, [(1, 0), (1, 0), (0, 1)])
    assert np.allclose(ahead, [(1, 0), (0, 1), (0, 1)])
    with pytest.raises(ValueError, match='two distinct points'):
        offset_points([(1.0, 1.0), (1.0, 1.0)], 0.1)
    with pytest.raises(ValueError, match='finite'):
        offset_points([(0.0, 0.0), (1.0, 0.0)], float('nan'))


def test_long_polylines_project_through_the_r_tree_as_by_brute_force(monkeypatch):
    # a wandering 3000-segment track (above BRUTE_FORCE_MAX_SEGMENTS) and points around it:
    # the R-tree path must give what comparing every segment gives
    import p2p_nav_core.geo.polyline as pl
    rng = np.random.default_rng(7)
    heading = np.cumsum(rng.normal(0.0, 0.05, 3001))
    pts = np.cumsum(np.column_stack([0.1 * np.cos(heading), 0.1 * np.sin(heading)]), axis=0)
    q = pts[rng.integers(0, len(pts), 500)] + rng.normal(0.0, 0.3, (500, 2))
    first, last = pts[1] - pts[0], pts[-1] - pts[-2]
    q = np.vstack([q, pts[0] - 10.0 * first, pts[-1] + 10.0 * last])    # beyond both ends
    line = pl.Polyline(pts)
    assert len(line.points) - 1 > pl.BRUTE_FORCE_MAX_SEGMENTS
    fast = line.project_many(q)
    monkeypatch.setattr(pl, 'BRUTE_FORCE_MAX_SEGMENTS', 10 ** 9)
    slow = pl.Polyline(pts).project_many(q)
    for k in ('cross_track_m', 'along_track_m', 'closest_x', 'closest_y'):
        assert np.allclose(fast[k], slow[k], atol=1e-9), k
    assert np.array_equal(fast['before_start'], slow['before_start'])
    assert np.array_equal(fast['after_end'], slow['after_end'])
    assert fast['after_end'][-1] and fast['before_start'][-2]


def test_a_non_finite_point_on_a_long_polyline_does_not_crash():
    import p2p_nav_core.geo.polyline as pl
    pts = np.column_stack([np.arange(3000) * 0.1, np.zeros(3000)])
    r = pl.Polyline(pts).project_many([[1.0, 0.5], [float('nan'), 0.0]])
    assert r['cross_track_m'][0] == pytest.approx(0.5)
    assert not np.isfinite(r['cross_track_m'][1])


def test_resample_keeps_the_given_points():
    # an L, 4 m + 4 m, at most 0.3 m, the corner (index 1) kept: each leg on its own, in
    # ceil(4 / 0.3) = 14 equal intervals of 4 / 14 = 0.285714 m: 15 points a leg, shared
    pts = np.array([(0.0, 0.0), (4.0, 0.0), (4.0, 4.0)])
    r = resample(pts, 0.3, keep=[1])
    assert len(r) == 29
    assert np.allclose(r[14], (4.0, 0.0))
    assert np.allclose(r[13], (4.0 - 4.0 / 14, 0.0)) and np.allclose(r[15], (4.0, 4.0 / 14))
    assert np.allclose(np.hypot(*np.diff(r, axis=0).T), 4.0 / 14)
    # a leg that is a whole number of spacings keeps the spacing: 0, 0.5, ..., 4
    assert np.allclose(resample(pts, 0.5, keep=[1])[:9, 0], np.arange(9) * 0.5)
    # the ends and out-of-range indices change nothing; no keep is the plain resample
    assert np.allclose(resample(pts, 0.3, keep=[0, 2, 7]), resample(pts, 0.3))
    assert len(resample(pts, 0.3)) == 28    # 8 m: 0, 0.3, ..., 7.8, 8.0 (plain: as before)
    # a kept point repeated (zero-length piece) is skipped, not an error
    rep = np.array([(0.0, 0.0), (4.0, 0.0), (4.0, 0.0), (4.0, 4.0)])
    assert np.allclose(resample(rep, 0.3, keep=[1, 2]), r)
