"""WGS84 <-> UTM and the local metric map frame.

* The UTM zone is computed from the coordinates (with the Norway and Svalbard exceptions),
  never hard-coded; a zone may be forced, e.g. to keep a field that straddles a zone
  boundary in one grid.
* :class:`LocalFrame` is the ``map`` frame of REP 105: x east, y north, metres from a datum
  (by default the first waypoint), so positions on a field are small numbers. It is a
  transverse Mercator projection centred on the datum with scale 1, so its axes point
  true east / true north at the datum (no UTM grid convergence) and its scale error is
  below 1e-8 within a kilometre.
* :class:`Float32Utm` rounds map-frame positions to the single-precision UTM grid the
  authors' filter held (to reproduce their runs).
"""
from dataclasses import dataclass
import functools
import math
import threading

import numpy as np
from pyproj import CRS, Transformer

WGS84 = CRS.from_epsg(4326)


class GeodesyError(ValueError):
    """A coordinate that cannot be projected (out of range, not finite, polar)."""


def check_latlon(lat, lon, what='position'):
    """Raise :class:`GeodesyError` unless lat/lon are finite and in range.

    ``lat``, ``lon``: degrees, scalars or arrays; ``what`` names the input in the message.
    A pair of plain floats (a fix, 10 times a second in every node and loop) is checked
    without numpy, which costs more than the projection for one point.
    """
    if type(lat) is float and type(lon) is float:
        if not (math.isfinite(lat) and math.isfinite(lon)):
            raise GeodesyError(f'{what}: latitude/longitude must be finite numbers')
        if abs(lat) > 90.0:
            raise GeodesyError(f'{what}: latitude must be within [-90, 90] degrees')
        if abs(lon) > 180.0:
            raise GeodesyError(f'{what}: longitude must be within [-180, 180] degrees')
        return
    lat_a = np.asarray(lat, dtype=float)
    lon_a = np.asarray(lon, dtype=float)
    if not (np.all(np.isfinite(lat_a)) and np.all(np.isfinite(lon_a))):
        raise GeodesyError(f'{what}: latitude/longitude must be finite numbers')
    if np.any(np.abs(lat_a) > 90.0):
        raise GeodesyError(f'{what}: latitude must be within [-90, 90] degrees')
    if np.any(np.abs(lon_a) > 180.0):
        raise GeodesyError(f'{what}: longitude must be within [-180, 180] degrees')


@dataclass(frozen=True)
class UtmZone:
    """A UTM zone: number 1..60 and hemisphere."""

    number: int
    south: bool = False

    def __post_init__(self):
        if not 1 <= int(self.number) <= 60:
            raise GeodesyError(f'UTM zone number must be 1..60, got {self.number}')

    @property
    def epsg(self):
        """The EPSG code of WGS 84 / UTM in this zone (326NN north, 327NN south)."""
        return (32700 if self.south else 32600) + int(self.number)

    def __str__(self):
        return f'{self.number}{"S" if self.south else "N"}'


def utm_zone(lat, lon):
    """The UTM zone of a WGS84 position, with the Norway (32V) and Svalbard (X) exceptions.

    ``lat``, ``lon``: degrees.
    """
    check_latlon(lat, lon)
    if not -80.0 <= lat <= 84.0:
        raise GeodesyError(f'latitude {lat} is outside UTM coverage (-80..84 degrees); use UPS')
    lon = ((lon + 180.0) % 360.0) - 180.0
    number = int((lon + 180.0) // 6.0) + 1
    number = min(number, 60)
    if 56.0 <= lat < 64.0 and 3.0 <= lon < 12.0:
        number = 32
    if lat >= 72.0:
        if 0.0 <= lon < 9.0:
            number = 31
        elif 9.0 <= lon < 21.0:
            number = 33
        elif 21.0 <= lon < 33.0:
            number = 35
        elif 33.0 <= lon < 42.0:
            number = 37
    return UtmZone(number, lat < 0.0)


class UtmProjection:
    """WGS84 <-> UTM in one fixed zone (vectorised over numpy arrays)."""

    def __init__(self, zone):
        self.zone = zone
        crs = CRS.from_epsg(zone.epsg)
        self._fwd = Transformer.from_crs(WGS84, crs, always_xy=True)
        self._inv = Transformer.from_crs(crs, WGS84, always_xy=True)

    def forward(self, lat, lon):
        """(lat, lon) degrees -> (easting, northing) metres."""
        check_latlon(lat, lon)
        e, n = self._fwd.transform(lon, lat)
        return e, n

    def inverse(self, easting, northing):
        """(easting, northing) metres -> (lat, lon) degrees."""
        lon, lat = self._inv.transform(easting, northing)
        return lat, lon


def to_utm(lat, lon, zone=None):
    """Project one WGS84 position (``lat``, ``lon`` in degrees) to UTM.

    Returns (easting_m, northing_m, zone). The zone is computed from the position unless
    given (an int for the northern hemisphere, or a :class:`UtmZone`).
    """
    if zone is None:
        zone = utm_zone(lat, lon)
    elif not isinstance(zone, UtmZone):
        zone = UtmZone(int(zone), lat < 0.0)
    e, n = UtmProjection(zone).forward(lat, lon)
    return float(e), float(n), zone


def from_utm(easting, northing, zone):
    """Inverse of :func:`to_utm`: returns (lat, lon) degrees.

    ``easting``, ``northing``: metres in ``zone`` (an int for the northern hemisphere, or a
    :class:`UtmZone`).
    """
    if not isinstance(zone, UtmZone):
        zone = UtmZone(int(zone))
    lat, lon = UtmProjection(zone).inverse(easting, northing)
    return float(lat), float(lon)


@functools.lru_cache(maxsize=64)
def _transformers(datum_lat, datum_lon, thread_id):
    """The (forward, inverse) pyproj transformers of a datum's local frame, per thread.

    Building them takes 20 ms, as long as a whole run of the closed loop takes to score
    (evaluate_run builds a frame per run). pyproj's transformers are thread-safe from 3.1
    on, Ubuntu 20.04's 2.5 is not: hence one pair per thread (``thread_id``; a dead
    thread's id may come back, and its pair with it, which no other thread holds)."""
    crs = CRS.from_proj4(
        f'+proj=tmerc +lat_0={datum_lat!r} +lon_0={datum_lon!r} '
        '+k=1 +x_0=0 +y_0=0 +ellps=WGS84 +units=m +no_defs')
    return (Transformer.from_crs(WGS84, crs, always_xy=True),
            Transformer.from_crs(crs, WGS84, always_xy=True))


class LocalFrame:
    """The local ENU ``map`` frame: metres east/north of a datum.

    ``datum_lat``, ``datum_lon``: the datum (degrees), not within 1 degree of a pole.
    """

    def __init__(self, datum_lat, datum_lon):
        check_latlon(datum_lat, datum_lon, 'datum')
        if abs(datum_lat) > 89.0:
            raise GeodesyError('datum too close to a pole for a local east/north frame')
        self.datum_lat = float(datum_lat)
        self.datum_lon = float(datum_lon)
        self._fwd, self._inv = _transformers(self.datum_lat, self.datum_lon,
                                             threading.get_ident())

    @classmethod
    def from_points(cls, latlon):
        """A frame whose datum is the first of an (N, 2) array of lat/lon points (degrees)."""
        latlon = np.asarray(latlon, dtype=float)
        return cls(latlon[0, 0], latlon[0, 1])

    def to_local(self, lat, lon):
        """(lat, lon) degrees -> (x east, y north) metres; scalars or arrays.

        A pair of floats (a fix) goes through pyproj's itransform, which gives the same
        result to the bit as transform, faster: transform's argument handling costs more
        than the projection of one point."""
        check_latlon(lat, lon)
        if isinstance(lat, float) and isinstance(lon, float):   # numpy's float64 too
            return next(iter(self._fwd.itransform(((lon, lat),))))
        x, y = self._fwd.transform(lon, lat)
        if np.ndim(x) == 0:
            return float(x), float(y)
        return np.asarray(x), np.asarray(y)

    def to_geodetic(self, x, y):
        """(x east, y north) metres -> (lat, lon) degrees; scalars or arrays.

        A pair of floats through itransform, as in :meth:`to_local`."""
        if isinstance(x, float) and isinstance(y, float):
            lon, lat = next(iter(self._inv.itransform(((x, y),))))
            return lat, lon
        lon, lat = self._inv.transform(x, y)
        if np.ndim(lat) == 0:
            return float(lat), float(lon)
        return np.asarray(lat), np.asarray(lon)

    def points_to_local(self, latlon):
        """(N, 2) lat/lon array (degrees) -> (N, 2) array of x, y metres."""
        latlon = np.asarray(latlon, dtype=float)
        x, y = self.to_local(latlon[:, 0], latlon[:, 1])
        return np.column_stack([x, y])

    def __repr__(self):
        return f'LocalFrame(datum_lat={self.datum_lat!r}, datum_lon={self.datum_lon!r})'


class Float32Utm:
    """Map-frame positions rounded to the single-precision UTM grid the authors' filter held.

    The authors' odometry_source kept its Kalman state in an ``Eigen::MatrixXf``: UTM
    easting and northing in single precision, 24 bits of mantissa. On their field (zone 31,
    easting 5.5e5 m, northing 5.6e6 m) that is a grid of 0.0625 m east and 0.5 m north,
    and the pose it asked point_creator with lay on that grid: the fix was rounded to it,
    and the 2 mm each 5 ms cycle's prediction added were lost in the rounding. The errors
    eq. 1 gave them jumped with it, up to 0.25 m along the northing.

    ``frame``: the :class:`LocalFrame`; ``zone``: the UTM zone, a :class:`UtmZone` or a
    zone number in the datum's hemisphere (default: the datum's; the authors hard-coded 31,
    the datum's zone on their Belgian field). Near the datum the map frame and the UTM
    grid differ by a rotation (the grid convergence) and a scale: the affine map fitted at
    the datum is within a millimetre of the projection within 100 m of it (tested), far
    below the grid, and costs no projection per cycle.
    """

    def __init__(self, frame, zone=None):
        lat0, lon0 = frame.datum_lat, frame.datum_lon
        if zone is None:
            zone = utm_zone(lat0, lon0)
        elif not isinstance(zone, UtmZone):
            zone = UtmZone(int(zone), lat0 < 0.0)
        self.zone = zone
        proj = UtmProjection(self.zone)
        step_m = 10.0                       # central differences over +-10 m
        pts = [(0.0, 0.0), (step_m, 0.0), (-step_m, 0.0), (0.0, step_m), (0.0, -step_m)]
        lat, lon = frame.to_geodetic(np.array([p[0] for p in pts]),
                                     np.array([p[1] for p in pts]))
        e, n = proj.forward(np.asarray(lat), np.asarray(lon))
        self.origin_m = (float(e[0]), float(n[0]))
        # d(easting, northing) / d(x, y): columns are x and y
        self._j = ((float(e[1] - e[2]) / (2 * step_m), float(e[3] - e[4]) / (2 * step_m)),
                   (float(n[1] - n[2]) / (2 * step_m), float(n[3] - n[4]) / (2 * step_m)))
        (a, b), (c, d) = self._j
        det = a * d - b * c
        self._inv = ((d / det, -b / det), (-c / det, a / det))

    def utm(self, x_m, y_m):
        """The (easting, northing) in metres of a map-frame position (the affine map)."""
        (a, b), (c, d) = self._j
        return self.origin_m[0] + a * x_m + b * y_m, self.origin_m[1] + c * x_m + d * y_m

    def round(self, x_m, y_m):
        """The map-frame position whose UTM easting and northing are the float32 ones."""
        e, n = self.utm(x_m, y_m)
        de = float(np.float32(e)) - e
        dn = float(np.float32(n)) - n
        (a, b), (c, d) = self._inv
        return x_m + a * de + b * dn, y_m + c * de + d * dn


def haversine_m(lat1, lon1, lat2, lon2, radius_m=6371008.8):
    """Great-circle distance in metres (mean Earth radius); fine for gap checks.

    ``lat1``, ``lon1``, ``lat2``, ``lon2``: the two positions (degrees).
    """
    p1, p2 = math.radians(lat1), math.radians(lat2)
    dp = p2 - p1
    dl = math.radians(lon2 - lon1)
    a = math.sin(dp / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(dl / 2) ** 2
    return 2.0 * radius_m * math.asin(min(1.0, math.sqrt(a)))
