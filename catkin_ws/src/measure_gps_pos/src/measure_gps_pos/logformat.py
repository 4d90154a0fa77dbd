"""The authors' GPS log format, without ROS: one line per fix, ``lat,lon`` in WGS84 decimal
degrees (their field logs, e.g. ``50.982449595,3.77793531333``), optionally a third column
with the fix's stamp in seconds (``lat,lon,stamp_s``). The files load back with
``p2p_nav_core.geo.waypoints.load_waypoints(path, extra_columns=1)``.

Fixes without a position (NavSatStatus.STATUS_NO_FIX = -1 or below, NaN / out-of-range
coordinates) are not written as positions.
"""
import math

from p2p_nav_core.nmea.navsat import STATUS_NO_FIX


def _degrees(x):
    """Shortest text that reads back as the same float (as the authors' logs look),
    never in exponent notation."""
    text = repr(float(x))
    if 'e' in text or 'E' in text:
        text = f'{x:.12f}'.rstrip('0')
        if text.endswith('.'):
            text += '0'
    return text


def loggable(status, lat, lon):
    """True if a fix carries a position worth writing: status above NO_FIX and finite,
    in-range coordinates."""
    return (status > STATUS_NO_FIX and math.isfinite(lat) and math.isfinite(lon)
            and abs(lat) <= 90.0 and abs(lon) <= 180.0)


def format_fix_line(lat, lon, stamp_secs=None, stamp_nsecs=0):
    """One log line (with the newline). With ``stamp_secs`` the third column is the stamp
    in seconds with nanosecond digits, exactly as the ROS stamp (no float rounding)."""
    line = f'{_degrees(lat)},{_degrees(lon)}'
    if stamp_secs is not None:
        line += f',{int(stamp_secs)}.{int(stamp_nsecs):09d}'
    return line + '\n'


class FixLog:
    """Appends fixes to ``path``, one flushed line each. ``write()`` returns True if the fix
    was written, False if it had no position (not written)."""

    def __init__(self, path, with_stamp=False):
        self.path = path
        self.with_stamp = bool(with_stamp)
        self.written = 0
        self.skipped = 0
        self._file = open(path, 'a', encoding='ascii')

    def write(self, status, lat, lon, stamp_secs=0, stamp_nsecs=0):
        if not loggable(status, lat, lon):
            self.skipped += 1
            return False
        if self.with_stamp:
            line = format_fix_line(lat, lon, stamp_secs, stamp_nsecs)
        else:
            line = format_fix_line(lat, lon)
        self._file.write(line)
        self._file.flush()
        self.written += 1
        return True

    def close(self):
        if not self._file.closed:
            self._file.close()
