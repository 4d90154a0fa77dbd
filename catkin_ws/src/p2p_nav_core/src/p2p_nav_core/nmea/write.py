"""NMEA 0183: checksums and the GGA / RMC / VTG / GST sentences a Reach receiver streams.

This module holds the sentence *writers* (used by fake_robot and by tests to produce a
Reach-like stream) and the checksum; the parsing side lives in :mod:`p2p_nav_core.nmea.parse`.
"""
import datetime
from functools import reduce
from operator import xor

KNOTS_PER_MPS = 3600.0 / 1852.0

# GGA fix quality indicator values.
QUALITY_INVALID = 0
QUALITY_GPS = 1
QUALITY_DGPS = 2
QUALITY_PPS = 3
QUALITY_RTK_FIXED = 4
QUALITY_RTK_FLOAT = 5
QUALITY_ESTIMATED = 6

#: The HDOP a GGA gets by default, and fake_robot's ``~gps_hdop`` default.
DEFAULT_HDOP = 0.6


def checksum(body):
    """XOR of the characters between '$' and '*', as two upper-case hex digits.

    ASCII (every NMEA sentence) is XORed as bytes, in C; other text by code point."""
    try:
        data = body.encode('ascii')
    except UnicodeEncodeError:
        return '%02X' % reduce(lambda acc, c: acc ^ ord(c), body, 0)
    return '%02X' % reduce(xor, data, 0)


def with_checksum(body):
    """'$' + body + '*' + checksum + CRLF."""
    return f'${body}*{checksum(body)}\r\n'


def _utc(stamp_s):
    return datetime.datetime.fromtimestamp(stamp_s, tz=datetime.timezone.utc)


def _hhmmss(stamp_s):
    t = _utc(stamp_s)
    return f'{t.hour:02d}{t.minute:02d}{t.second:02d}.{t.microsecond // 10000:02d}'


_MINUTE_DECIMALS = 8


def _deg_min(a):
    """Degrees and minutes of ``a >= 0`` with the minutes rounded to 8 decimals first, so
    the minutes never print as 60.00000000 (59.999999996 would)."""
    scale = 10 ** _MINUTE_DECIMALS
    total = round(a * 60.0 * scale)
    deg, rem = divmod(total, 60 * scale)
    return int(deg), rem / scale


def _lat_field(lat):
    hemi = 'N' if lat >= 0 else 'S'
    deg, minutes = _deg_min(abs(lat))
    return f'{deg:02d}{minutes:011.8f}', hemi


def _lon_field(lon):
    hemi = 'E' if lon >= 0 else 'W'
    deg, minutes = _deg_min(abs(lon))
    return f'{deg:03d}{minutes:011.8f}', hemi


def format_gga(stamp_s, lat, lon, quality=QUALITY_RTK_FIXED, num_sats=18, hdop=DEFAULT_HDOP,
               alt_m=12.0, geoid_sep_m=46.0, age_s=1.0, station_id=0, talker='GN'):
    """A GGA sentence (with CRLF) at UNIX time ``stamp_s`` (UTC).

    ``lat``, ``lon``: degrees; ``alt_m``: altitude above mean sea level and ``geoid_sep_m``
    the geoid separation (m); ``age_s``: the age of the corrections (s), written with the
    station id for DGPS and RTK qualities only. With quality 0 (or ``lat``/``lon`` None)
    the position fields are left empty, as receivers do without a fix.
    """
    t = _hhmmss(stamp_s)
    if quality == QUALITY_INVALID or lat is None or lon is None:
        body = f'{talker}GGA,{t},,,,,0,{num_sats:02d},,,M,,M,,'
    else:
        la, ns = _lat_field(lat)
        lo, ew = _lon_field(lon)
        age = f'{age_s:.1f}' if quality in (QUALITY_DGPS, QUALITY_RTK_FIXED, QUALITY_RTK_FLOAT) else ''
        sid = f'{station_id:04d}' if age else ''
        body = (f'{talker}GGA,{t},{la},{ns},{lo},{ew},{int(quality)},{num_sats:02d},'
                f'{hdop:.1f},{alt_m:.3f},M,{geoid_sep_m:.3f},M,{age},{sid}')
    return with_checksum(body)


def format_rmc(stamp_s, lat, lon, speed_mps, course_deg, valid=True, mode='R', talker='GN'):
    """An RMC sentence (with CRLF) at UNIX time ``stamp_s`` (UTC).

    ``lat``, ``lon``: degrees; ``speed_mps`` is written in knots (a negative speed as 0);
    ``course_deg`` is the track over ground, degrees true (clockwise from north); ``mode``
    the FAA mode (R = RTK fixed, F = float, A = autonomous). Not ``valid`` (or ``lat``/
    ``lon`` None): status V and mode N, the position, speed and course fields empty.
    """
    t = _utc(stamp_s)
    hms = _hhmmss(stamp_s)
    date = f'{t.day:02d}{t.month:02d}{t.year % 100:02d}'
    if not valid or lat is None or lon is None:
        body = f'{talker}RMC,{hms},V,,,,,,,{date},,,N'
    else:
        la, ns = _lat_field(lat)
        lo, ew = _lon_field(lon)
        knots = max(0.0, speed_mps) * KNOTS_PER_MPS
        body = (f'{talker}RMC,{hms},A,{la},{ns},{lo},{ew},{knots:.3f},{course_deg % 360.0:.2f},'
                f'{date},,,{mode}')
    return with_checksum(body)


def format_vtg(speed_mps, course_deg, mode='R', talker='GN'):
    """A VTG sentence (with CRLF): course and speed over ground.

    ``course_deg``: degrees true, clockwise from north; ``speed_mps`` (m/s, a negative
    speed as 0) is written in knots and km/h; ``mode`` the FAA mode (N = not valid).
    """
    s = max(0.0, speed_mps)
    body = (f'{talker}VTG,{course_deg % 360.0:.2f},T,,M,{s * KNOTS_PER_MPS:.3f},N,'
            f'{s * 3.6:.3f},K,{mode}')
    return with_checksum(body)


def _optional(value, fmt):
    return '' if value is None else format(value, fmt)


def format_gst(stamp_s, lat_sigma_m, lon_sigma_m, alt_sigma_m, rms_m=None, semi_major_m=None,
               semi_minor_m=None, orientation_deg=None, talker='GN'):
    """A GST sentence (with CRLF): the receiver's position error estimate.

    ``stamp_s``: UNIX time (UTC) of the epoch, that of the GGA it describes.
    Standard deviations (m) of latitude, longitude and altitude, of the range residuals
    (``rms_m``) and the error ellipse's semi-axes, written in millimetres (3 decimals);
    ``orientation_deg``: of the semi-major axis, degrees from true north. None leaves a
    field empty, as receivers do for what they do not estimate.
    """
    fields = [_optional(v, '.3f') for v in (rms_m, semi_major_m, semi_minor_m)]
    fields.append(_optional(orientation_deg, '.1f'))
    fields += [_optional(v, '.3f') for v in (lat_sigma_m, lon_sigma_m, alt_sigma_m)]
    return with_checksum(f'{talker}GST,{_hhmmss(stamp_s)},' + ','.join(fields))
