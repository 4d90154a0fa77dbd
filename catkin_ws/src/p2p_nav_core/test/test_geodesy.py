"""WGS84 <-> UTM and the local map frame."""
import math
import struct

import numpy as np
import pytest

from p2p_nav_core.geo.geodesy import (Float32Utm, GeodesyError, LocalFrame, UtmZone, from_utm,
                                      haversine_m, to_utm, utm_zone)

# WGS84
A = 6378137.0
F = 1 / 298.257223563
K0 = 0.9996


def kruger_utm(lat_deg, lon_deg, zone):
    """Independent reference: Krueger's n-series for transverse Mercator (Karney 2011,
    eqs. 7-11 with the alpha coefficients to n^4), accurate to well below 1 mm in a zone."""
    n = F / (2 - F)
    a_hat = A / (1 + n) * (1 + n ** 2 / 4 + n ** 4 / 64)
    alpha = [n / 2 - 2 * n ** 2 / 3 + 5 * n ** 3 / 16 + 41 * n ** 4 / 180,
             13 * n ** 2 / 48 - 3 * n ** 3 / 5 + 557 * n ** 4 / 1440,
             61 * n ** 3 / 240 - 103 * n ** 4 / 140,
             49561 * n ** 4 / 161280]
    phi = math.radians(lat_deg)
    lam = math.radians(lon_deg - (6 * zone - 183))
    e = math.sqrt(F * (2 - F))
    t = math.sinh(math.atanh(math.sin(phi)) - e * math.atanh(e * math.sin(phi)))
    xi_p = math.atan2(t, math.cos(lam))
    eta_p = math.asinh(math.sin(lam) / math.sqrt(t * t + math.cos(lam) ** 2))
    xi = xi_p + sum(a * math.sin(2 * j * xi_p) * math.cosh(2 * j * eta_p)
                    for j, a in enumerate(alpha, start=1))
    eta = eta_p + sum(a * math.cos(2 * j * xi_p) * math.sinh(2 * j * eta_p)
                      for j, a in enumerate(alpha, start=1))
    return 500000.0 + K0 * a_hat * eta, K0 * a_hat * xi


def test_equator_on_central_meridian_is_false_easting():
    # On the equator at the central meridian of zone 31 (3 deg E): E = 500 km, N = 0 exactly.
    e, n, zone = to_utm(0.0, 3.0)
    assert zone == UtmZone(31)
    assert e == pytest.approx(500000.0, abs=1e-6)
    assert n == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize('lat, lon', [(50.9824501559, 3.7779337071),   # the authors' field
                                      (51.2, 5.9), (50.0, 0.1), (45.0, 5.5)])
def test_utm_matches_independent_series_to_the_millimetre(lat, lon):
    e, n, zone = to_utm(lat, lon)
    e_ref, n_ref = kruger_utm(lat, lon, zone.number)
    assert abs(e - e_ref) < 1e-3
    assert abs(n - n_ref) < 1e-3


def test_authors_field_point_reference_value():
    # First point of the authors' straight line (track_18mm_line.csv), zone 31N.
    # Reference: Krueger series above, E 554607.5401 m, N 5648161.3200 m (54.6 km east of
    # the 3 deg E central meridian).
    e, n, zone = to_utm(50.9824501559, 3.7779337071)
    assert str(zone) == '31N' and zone.epsg == 32631
    assert e == pytest.approx(554607.5401, abs=1e-3)
    assert n == pytest.approx(5648161.3200, abs=1e-3)


@pytest.mark.parametrize('lat, lon, number', [
    (50.9824501559, 3.7779337071, 31),   # Belgium (the field)
    (50.85, 4.35, 31),                    # Brussels
    (50.98, 5.999, 31),                   # just west of 6 deg E
    (50.98, 6.001, 32),                   # just east of 6 deg E
    (51.0, 6.5, 32),
    (60.0, 5.0, 32),                      # Norway exception (32V)
    (78.0, 10.0, 33),                     # Svalbard exception
    (-33.9, 18.4, 34),                    # Cape Town, southern hemisphere
    (0.0, -180.0, 1), (0.0, 179.999, 60),
])
def test_zone_is_computed_from_the_position(lat, lon, number):
    z = utm_zone(lat, lon)
    assert z.number == number
    assert z.south == (lat < 0)


def test_forced_zone_and_inverse_round_trip():
    lat, lon = 50.98, 6.001                         # zone 32 by position
    e31, n31, z31 = to_utm(lat, lon, zone=UtmZone(31))   # forced: keep a field in one grid
    assert z31.number == 31
    e32, _, _ = to_utm(lat, lon)
    assert abs(e31 - e32) > 100000                  # a different grid indeed
    lat2, lon2 = from_utm(e31, n31, z31)
    assert lat2 == pytest.approx(lat, abs=1e-9) and lon2 == pytest.approx(lon, abs=1e-9)


@pytest.mark.parametrize('lat, lon', [(91.0, 0.0), (0.0, 181.0), (float('nan'), 3.0),
                                      (85.0, 3.0)])
def test_bad_positions_are_refused(lat, lon):
    with pytest.raises(GeodesyError):
        utm_zone(lat, lon)


def test_local_frame_is_enu_metres_from_the_datum():
    f = LocalFrame(50.98245, 3.77793)
    assert f.to_local(50.98245, 3.77793) == pytest.approx((0.0, 0.0), abs=1e-9)
    # One arc-second of latitude north is ~30.9 m at 51 deg; of longitude east is
    # cos(51 deg) * 30.9 = ~19.5 m. Compare with the haversine distance.
    x, y = f.to_local(50.98245 + 1 / 3600, 3.77793)
    assert abs(x) < 1e-6 and y == pytest.approx(haversine_m(50.98245, 3.77793,
                                                            50.98245 + 1 / 3600, 3.77793), rel=2e-3)
    x, y = f.to_local(50.98245, 3.77793 + 1 / 3600)
    assert x > 19.0 and x < 20.0 and abs(y) < 0.01


def test_local_frame_round_trip_and_arrays():
    f = LocalFrame(50.98245, 3.77793)
    lat = np.array([50.98245, 50.9826, 50.9830])
    lon = np.array([3.77793, 3.7781, 3.7770])
    x, y = f.to_local(lat, lon)
    lat2, lon2 = f.to_geodetic(x, y)
    assert np.allclose(lat2, lat, atol=1e-10) and np.allclose(lon2, lon, atol=1e-10)


def test_a_point_converts_as_an_array_of_points_does_to_the_bit():
    # a pair of floats takes pyproj's itransform, an array its transform: the same numbers
    rng = np.random.default_rng(3)
    for lat0, lon0 in ((50.98, 3.78), (-33.9, 151.2), (0.0, 179.5), (78.2, 15.6)):
        f = LocalFrame(lat0, lon0)
        x = rng.normal(0.0, 300.0, 50)
        y = rng.normal(0.0, 300.0, 50)
        lat, lon = f.to_geodetic(x, y)
        xb, yb = f.to_local(lat, lon)
        def bits(pair):
            return struct.pack('<2d', *pair)

        for i in range(50):
            for a, b in ((float(x[i]), float(y[i])), (x[i], y[i])):   # float, numpy float64
                got = f.to_geodetic(a, b)
                assert bits(got) == bits((lat[i], lon[i]))
                assert type(got[0]) is float and type(got[1]) is float
            for a, b in ((float(lat[i]), float(lon[i])), (lat[i], lon[i])):
                got = f.to_local(a, b)
                assert bits(got) == bits((xb[i], yb[i]))
                assert type(got[0]) is float and type(got[1]) is float
    with pytest.raises(GeodesyError):
        f.to_local(math.nan, 3.0)


def test_local_distances_agree_with_utm_over_a_field():
    # Over 100 m the local frame and UTM (scale 0.9996 and ~0.6 deg grid convergence here)
    # must agree on distances after removing the UTM scale: within 1 cm.
    p, q = (50.98245, 3.77793), (50.98330, 3.77900)
    f = LocalFrame(*p)
    dl = math.hypot(*f.to_local(*q))
    e1, n1, z = to_utm(*p)
    e2, n2, _ = to_utm(*q, zone=z)
    k = 0.9996 * (1 + ((e1 - 500000) / 6371000) ** 2 / 2)   # point scale of UTM here
    assert dl == pytest.approx(math.hypot(e2 - e1, n2 - n1) / k, abs=0.01)


def test_frames_of_a_datum_share_their_transformers_within_a_thread():
    import threading
    a, b = LocalFrame(50.98, 3.78), LocalFrame(50.98, 3.78)
    assert a._fwd is b._fwd and a._inv is b._inv           # built once (20 ms each)
    assert LocalFrame(50.99, 3.78)._fwd is not a._fwd      # another datum: its own
    other = []
    t = threading.Thread(target=lambda: other.append(LocalFrame(50.98, 3.78)))
    t.start()
    t.join()
    assert other[0]._fwd is not a._fwd                     # pyproj < 3.1 is not thread-safe
    assert other[0].to_local(50.981, 3.781) == a.to_local(50.981, 3.781)


def test_float32_utm_is_the_projection_near_the_datum_and_rounds_to_its_grid():
    # the authors' field (track_18mm_line's first point): UTM 31N 554607.54 E 5648161.32 N,
    # where single precision steps by 2^(19-23) = 0.0625 m east and 2^(22-23) = 0.5 m north
    frame = LocalFrame(50.9824501559, 3.7779337071)
    grid = Float32Utm(frame)
    assert grid.zone == UtmZone(31, False)
    for x, y in ((0.0, 0.0), (100.0, 0.0), (0.0, -100.0), (-70.0, 70.0)):
        lat, lon = frame.to_geodetic(x, y)
        e, n, _ = to_utm(lat, lon)
        assert grid.utm(x, y) == pytest.approx((e, n), abs=1e-3)      # the affine map
        qx, qy = grid.round(x, y)
        qe, qn = grid.utm(qx, qy)
        assert qe == pytest.approx(float(np.float32(e)), abs=1e-6)
        assert qn == pytest.approx(float(np.float32(n)), abs=1e-6)
        assert abs(qe - e) <= 0.0625 / 2 and abs(qn - n) <= 0.5 / 2
    assert np.spacing(np.float32(grid.origin_m[0])) == 0.0625
    assert np.spacing(np.float32(grid.origin_m[1])) == 0.5
    # at the datum itself: 554607.54 -> 554607.5625 (+0.0225 m), 5648161.32 -> 5648161.5
    qe, qn = grid.utm(*grid.round(0.0, 0.0))
    assert (qe, qn) == pytest.approx((554607.5625, 5648161.5), abs=1e-6)


def test_float32_utm_takes_a_zone_number():
    frame = LocalFrame(50.9824501559, 3.7779337071)
    assert Float32Utm(frame, 31).zone == UtmZone(31, False)
    # the neighbouring zone's grid: another easting, the same 0.5 m of northing
    assert Float32Utm(frame, 32).origin_m[0] < 200000.0
    assert np.spacing(np.float32(Float32Utm(frame, 32).origin_m[1])) == 0.5
