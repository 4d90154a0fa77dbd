"""Loading and writing waypoint / track files.

Reads every format of the authors' field files: ``lat lon`` (space), ``lat,lon`` (comma),
tab-separated, CRLF or LF line endings, a UTF-8 byte-order mark, blank lines and ``#``
comments. Coordinates are WGS84 decimal degrees, latitude first.

It refuses, with the file name, the line number and the reason, and never guesses:

* latitude and longitude glued by a minus sign (``50.98248-3.77793``), as some of the
  authors' tools wrote them: read naively that is longitude -3.78, 500 km west;
* a non-numeric, non-finite or out-of-range field, a wrong number of columns, (0, 0);
* fewer than two points, consecutive points further apart than ``max_gap_m``;
* an empty or binary file.
"""
from dataclasses import dataclass
import math
import os
import re

import numpy as np

from p2p_nav_core.geo.geodesy import haversine_m

DEFAULT_MAX_GAP_M = 50.0
_SPLIT = re.compile(r'[,\t; ]+')
_GLUED = re.compile(r'^[+-]?\d+(\.\d*)?-\d+(\.\d*)?$')
# Line ends are CR LF, LF or CR only: str.splitlines() would also break at form feed,
# U+2028 etc. inside a comment, making the rest a "data line" and shifting line numbers.
LINE_END = re.compile(r'\r\n|\r|\n')
# An ASCII decimal number: float() alone also takes '5_0.98' and non-ASCII digits.
_DECIMAL = re.compile(r'^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$', re.ASCII)
_MAX_QUOTED = 60


def _q(text):
    """repr() of a token or line for a message, clipped (a 1 MB line stays readable)."""
    return repr(text) if len(text) <= _MAX_QUOTED else repr(text[:_MAX_QUOTED - 3]) + '...'


class WaypointError(ValueError):
    """A waypoint file that cannot be used. ``str()`` reads ``file:line: reason``."""

    def __init__(self, path, line, reason):
        self.path = str(path)
        self.line = line
        self.reason = reason
        where = f'{self.path}:{line}' if line else self.path
        super().__init__(f'{where}: {reason}')


@dataclass(frozen=True)
class Track:
    """Waypoints read from a file: ``latlon`` is an (N, 2) array of degrees.

    ``extra``: per point, the tuple of its further columns' values (``extra_columns`` of
    :func:`parse_waypoints`; empty when the line had none, or none were allowed)."""

    latlon: np.ndarray
    line_numbers: tuple
    source: str = '<string>'
    extra: tuple = ()

    def __len__(self):
        return len(self.latlon)

    @property
    def first(self):
        """(lat, lon) of the first waypoint (degrees)."""
        return float(self.latlon[0, 0]), float(self.latlon[0, 1])


def _parse_number(token, path, lineno, what):
    try:
        value = float(token)
    except ValueError:
        raise WaypointError(path, lineno, f'{what} {_q(token)} is not a number') from None
    if not math.isfinite(value):
        raise WaypointError(path, lineno, f'{what} {_q(token)} is not a finite number')
    if not _DECIMAL.match(token):
        raise WaypointError(path, lineno, f'{what} {_q(token)} is not a decimal number')
    return value


def parse_waypoints(text, source='<string>', max_gap_m=DEFAULT_MAX_GAP_M, extra_columns=0):
    """Parse waypoint text (see the module doc). Returns a :class:`Track`.

    ``extra_columns`` allows that many further numeric columns after lat, lon (e.g. the
    stamp of a log); they are checked to be numbers and kept in :attr:`Track.extra`.
    """
    if '\x00' in text:
        raise WaypointError(source, None, 'binary file (contains NUL bytes), not a waypoint file')
    if text.startswith('\ufeff'):
        text = text[1:]
    points, lines, extras = [], [], []
    for lineno, raw in enumerate(LINE_END.split(text), start=1):
        line = raw.split('#', 1)[0].strip()
        if not line:
            continue
        fields = [f for f in _SPLIT.split(line) if f]
        if len(fields) == 1 and _GLUED.match(fields[0]):
            raise WaypointError(
                source, lineno,
                f'latitude and longitude glued by a minus sign ({_q(fields[0])}); this is '
                'ambiguous (it would read as a negative longitude), so the file is refused: '
                'write "lat lon" or "lat,lon"')
        if not 2 <= len(fields) <= 2 + extra_columns:
            want = '2' if not extra_columns else f'2 to {2 + extra_columns}'
            raise WaypointError(source, lineno, f'expected {want} columns (lat lon), found '
                                f'{len(fields)}: {_q(line)}')
        lat = _parse_number(fields[0], source, lineno, 'latitude')
        lon = _parse_number(fields[1], source, lineno, 'longitude')
        more = tuple(_parse_number(f, source, lineno, 'column') for f in fields[2:])
        if abs(lat) > 90.0:
            raise WaypointError(source, lineno, f'latitude {lat} out of range [-90, 90]')
        if abs(lon) > 180.0:
            raise WaypointError(source, lineno, f'longitude {lon} out of range [-180, 180]')
        if lat == 0.0 and lon == 0.0:
            raise WaypointError(source, lineno, 'position (0, 0) is not a real waypoint '
                                                '(an unset GPS value?)')
        if points and max_gap_m is not None:
            gap = haversine_m(points[-1][0], points[-1][1], lat, lon)
            if gap > max_gap_m:
                raise WaypointError(
                    source, lineno,
                    f'{gap:.1f} m from the previous point (line {lines[-1]}), more than the '
                    f'allowed {max_gap_m:g} m')
        points.append((lat, lon))
        lines.append(lineno)
        extras.append(more)
    if not points:
        raise WaypointError(source, None, 'empty file: no waypoints')
    if len(points) < 2:
        raise WaypointError(source, lines[0], 'only one waypoint: a track needs at least two')
    return Track(np.array(points, dtype=float), tuple(lines), str(source),
                 tuple(extras) if extra_columns else ())


LINE_FORMATS = ('.geojson', '.json', '.kml', '.kmz')


def load_waypoints(path, max_gap_m=DEFAULT_MAX_GAP_M, extra_columns=0):
    """Read a waypoint or track file (see :func:`parse_waypoints`).

    A GeoJSON or KML line is refused with the command that converts it (make_track also
    resamples it to the point spacing point_creator expects).
    """
    path = os.fspath(path)
    if os.path.splitext(path)[1].lower() in LINE_FORMATS:
        raise WaypointError(path, None, 'a GeoJSON/KML file, not a waypoint file: convert it '
                            f'with scripts/make_track -o track.csv --from {path}')
    try:
        with open(path, 'rb') as f:
            data = f.read()
    except OSError as e:
        raise WaypointError(path, None, f'cannot read: {e.strerror}') from None
    if not data.strip():
        raise WaypointError(path, None, 'empty file: no waypoints')
    if b'\x00' in data:
        raise WaypointError(path, None, 'binary file (contains NUL bytes), not a waypoint file')
    try:
        text = data.decode('utf-8')
    except UnicodeDecodeError as e:
        line = data[:e.start].count(b'\n') + 1
        raise WaypointError(path, line, 'not UTF-8 text (a binary file?)') from None
    return parse_waypoints(text, path, max_gap_m=max_gap_m, extra_columns=extra_columns)


def format_waypoints(latlon):
    """Text of a waypoint file in the authors' documented format: ``lat lon`` per line.

    ``latlon``: (N, 2) degrees, written with 10 decimals.
    """
    return ''.join(f'{lat:.10f} {lon:.10f}\n' for lat, lon in np.asarray(latlon, dtype=float))


def save_waypoints(path, latlon):
    """Write a waypoint file that :func:`load_waypoints` (and the authors' nodes) read.

    ``latlon``: (N >= 2, 2) degrees, as :func:`format_waypoints` writes them.
    """
    latlon = np.asarray(latlon, dtype=float)
    if latlon.ndim != 2 or latlon.shape[1] != 2 or len(latlon) < 2:
        raise ValueError('save_waypoints needs an (N >= 2, 2) array of lat, lon')
    with open(path, 'w', encoding='ascii') as f:
        f.write(format_waypoints(latlon))
