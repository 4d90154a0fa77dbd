"""NMEA 0183 parsing for the Reach driver: ROS-free, strict, never raises.

* :func:`parse_sentence` takes one line (``str`` or ``bytes``) and returns exactly one of
  :class:`GgaFix`, :class:`GroundVelocity`, :class:`GstErrors`, :class:`Ignored` (a valid
  sentence of a type we do not use, e.g. GSV) or :class:`Rejected` (with a
  human-readable ``reason``). It
  never raises, whatever the input. A well-formed RMC/VTG that says "no valid fix" (RMC
  status V, FAA mode N), as a receiver sends while it has no fix, is Rejected with
  ``no_fix=True``: nothing to use, but not a defect of the line.
* Checksums are enforced: a sentence without ``*HH`` or with a wrong one is rejected
  (upper- and lower-case hex are both accepted). The framing (``$``, address, fields,
  ``*HH``) and every field we use are validated here from the raw text with strict
  patterns, with no NMEA library: the usual ones have holes (pynmea2 reads an empty
  latitude as 0.0, makes ``$`` optional, and its ``float()`` accepts ``nan``/``inf``/
  ``1_0``). A position of exactly (0, 0) is refused.
* The address is a two-character talker and a three-character sentence type (``GNRMC``);
  an address starting with ``P`` is a proprietary sentence (``P`` + manufacturer, e.g.
  Garmin's ``$PGRMC``, u-blox's ``$PUBX``) and is Ignored whatever it ends with.
* Standing still, receivers leave the course empty (it is undefined at zero speed) but
  still report a speed of a few hundredths of a knot, e.g. a u-blox ZED-F9P/F9R
  ``$GNRMC,092542.00,A,4846.4008666,N,00854.7249096,E,0.011,,200420,,,R,V*01``. An empty
  course with a speed at or below :data:`STANDSTILL_MAX_SPEED_MPS` is a GroundVelocity of
  zero (``standstill=True``, speed, east and north 0, course 0); above it the line is
  Rejected ("empty course with non-zero speed"): a moving receiver that cannot say where
  it goes is a defect.
* RMC may carry NMEA 4.1's navigational-status field after the mode (13 fields). It is
  read as the receivers use it: u-blox always writes ``V`` there, meaning "equipment does
  not provide a navigational status", not "invalid", so it never makes a line no-fix.
* :class:`LineAssembler` turns arbitrary byte chunks into complete lines, with a bounded
  buffer (a stream of junk without newlines cannot grow memory).
* :func:`navsat_from_gga` maps a GGA record to the content of a ``sensor_msgs/NavSatFix``
  with the status mapping and covariance convention of nmea_navsat_driver (noetic):
  per-quality default EPE (``~epe_qualityN``), covariance diagonal
  ``[(hdop*epe)^2, (hdop*epe)^2, (2*hdop*alt_std)^2]`` with ``alt_std = 2*epe`` (so the
  altitude variance is ``(4*hdop*epe)^2``, exactly what that driver computes). Given the
  epoch's GST (see below) with known sigmas, the covariance is instead the diagonal
  ``[lon_sigma^2, lat_sigma^2, alt_sigma^2]`` (ENU: east, north, up) with
  COVARIANCE_TYPE_DIAGONAL_KNOWN: the receiver's own error estimate, not a guess per fix type.
* :func:`gnss_status_from_gga` keeps what the NavSatFix mapping loses (RTK fixed and float
  are both STATUS_GBAS_FIX there): the GGA quality as sent, the fix type
  (:data:`FIX_TYPE_BY_QUALITY`), satellites, HDOP and the age of the corrections
  (reach_rs_driver/GnssStatus). Quality 3 (PPS, the Precise Positioning Service of the
  military P(Y) code) is an unaugmented code fix, so its fix type is ``single``: ``dgps``
  would claim differential corrections it does not have. (nmea_navsat_driver does not
  know quality 3, so its NavSatFix is NO_FIX, as for 6 and 7.) 9 (WAAS to
  nmea_navsat_driver, not in NMEA 0183) and 7, 8 are ``other``.
* GST (``$xxGST,hhmmss.ss,rms,smaj,smin,orient,lat_sigma,lon_sigma,alt_sigma*CS``, any
  talker) gives :class:`GstErrors`, empty fields NaN. Receivers send it after the GGA of
  the same epoch, so :class:`GstPairing` gives each GGA the latest GST when it is at most
  ``max_age_s`` older than the GGA (by their UTC times) and either of the same epoch or
  sent after a GGA of the same quality: the previous epoch's sigmas, one epoch late,
  with no added latency, while a change of fix type (0.01 m sigmas when RTK fixed, 0.5 m
  when float) never puts one type's sigmas on the other's first fix, which gets the HDOP
  mapping instead. Holding each fix until its GST would add the time from the GGA to the
  GST on every fix (up to ~0.1 s behind GSV bursts) and a timeout on a stream without GST.
"""
from dataclasses import dataclass
import math
import re

from p2p_nav_core.nmea.navsat import (COVARIANCE_TYPE_APPROXIMATED,
                                      COVARIANCE_TYPE_DIAGONAL_KNOWN, COVARIANCE_TYPE_UNKNOWN,
                                      FIX_DEAD_RECKONING, FIX_DGPS, FIX_NONE, FIX_OTHER,
                                      FIX_RTK_FIXED, FIX_RTK_FLOAT, FIX_SINGLE, SERVICE_GPS,
                                      STATUS_FIX, STATUS_GBAS_FIX, STATUS_NO_FIX,
                                      STATUS_SBAS_FIX)
from p2p_nav_core.nmea.write import KNOTS_PER_MPS, checksum

# Limits. NMEA 0183 allows 82 characters per sentence; receivers (and proprietary
# sentences) exceed that, so the line limit is generous but bounded.
MAX_LINE_CHARS = 256
MAX_FIELD_CHARS = 24
MAX_HDOP = 100.0
MIN_ALT_M = -1000.0
MAX_ALT_M = 100000.0
MAX_SPEED_MPS = 500.0
KMPH_PER_MPS = 3.6
# Largest speed (m/s) that, with an empty course, reads as standing still. Receivers
# standing still report a few hundredths of a knot of noise: 0.011 kn (0.006 m/s) and
# 0.025 kn (0.013 m/s) in the u-blox and nmea_navsat_driver captures. 0.05 m/s is the
# velocity accuracy u-blox specifies for the ZED-F9P, four times the largest of those, and
# far below the slowest this robot can drive: the DAC dead band gives no wheel motion
# below 0.17 m/s. A courseless speed above it is a moving receiver that cannot say where
# it goes, and stays a rejection.
STANDSTILL_MAX_SPEED_MPS = 0.05


# nmea_navsat_driver's defaults of ~epe_quality0/1/2/4/5/9 (metres).
DEFAULT_EPE_BY_QUALITY = {0: 1000000.0, 1: 4.0, 2: 0.1, 4: 0.02, 5: 4.0, 9: 3.0}
# GGA quality -> NavSatStatus, as nmea_navsat_driver. RTK fixed (4) and RTK float (5)
# share STATUS_GBAS_FIX there; they differ in covariance (epe 0.02 m vs 4 m).
_STATUS_BY_QUALITY = {0: STATUS_NO_FIX, 1: STATUS_FIX, 2: STATUS_SBAS_FIX,
                      4: STATUS_GBAS_FIX, 5: STATUS_GBAS_FIX, 9: STATUS_GBAS_FIX}
# GGA quality -> reach_rs_driver/GnssStatus.fix_type; any other quality is FIX_OTHER.
# 3 (PPS) is an unaugmented code fix: single (see the module docstring).
FIX_TYPE_BY_QUALITY = {0: FIX_NONE, 1: FIX_SINGLE, 2: FIX_DGPS, 3: FIX_SINGLE,
                       4: FIX_RTK_FIXED, 5: FIX_RTK_FLOAT, 6: FIX_DEAD_RECKONING}
UINT8_MAX = 255          # GnssStatus.quality and .satellites are uint8
# Default of GstPairing's max_age_s (reach_rs_driver's ~gst_max_age_s, s). The GST a GGA
# gets is normally the previous epoch's, 1/rate old: 1.0 s at 1 Hz, the slowest output
# rate in use; 0.1 s more absorbs the rounding of the hundredths. At 10 Hz it outlives ten
# lost GSTs of one fix type, whose sigmas change over seconds, not tenths.
DEFAULT_GST_MAX_AGE_S = 1.1
# Two UTC times this close (s) are the same epoch: receivers write hundredths of a second
# or finer, and epochs are at least 40 ms apart (25 Hz).
SAME_EPOCH_TOL_S = 0.001

_NAN = float('nan')
_ADDRESS = re.compile(r'^\$(?P<addr>[A-Z0-9]{2,10}),')
_PRINTABLE = re.compile(r'[ -~]*')          # printable ASCII, ' ' to '~'
_CHECKSUM = re.compile(r'^\$(?P<body>[^$*]*)\*(?P<cs>[0-9A-Fa-f]{2})$')
_NUMBER = re.compile(r'^[+-]?(\d+\.?\d*|\.\d+)$')
_UNSIGNED_INT = re.compile(r'^\d{1,4}$')
_TIME = re.compile(r'^(\d{2})(\d{2})(\d{2}(?:\.\d{1,6})?)$')
_DATE = re.compile(r'^(\d{2})(\d{2})(\d{2})$')
_LAT = re.compile(r'^(\d{1,2})(\d{2}(?:\.\d{1,12})?)$')
_LON = re.compile(r'^(\d{1,3})(\d{2}(?:\.\d{1,12})?)$')


@dataclass(frozen=True)
class GgaFix:
    """One GGA sentence, parsed.

    ``lat_deg``/``lon_deg`` are NaN when ``quality`` is not a fix (0 or a quality
    nmea_navsat_driver maps to NO_FIX). ``alt_msl_m`` is the antenna altitude above mean
    sea level, ``geoid_sep_m`` the geoid separation (NaN if empty); ``utc_s`` the UTC time
    of day in seconds (None if the field is empty).
    """

    talker: str
    utc_s: object
    lat_deg: float
    lon_deg: float
    quality: int
    num_sats: object
    hdop: float
    alt_msl_m: float
    geoid_sep_m: float
    age_s: float = _NAN      # age of the differential corrections (s), NaN if empty

    @property
    def has_fix(self):
        """Whether ``quality`` is one that nmea_navsat_driver maps to a fix (not NO_FIX)."""
        return _STATUS_BY_QUALITY.get(self.quality, STATUS_NO_FIX) != STATUS_NO_FIX

    @property
    def alt_ellipsoid_m(self):
        """Height (m) above the WGS84 ellipsoid (NavSatFix.altitude).

        As nmea_navsat_driver: MSL altitude + geoid separation; NaN if either is unknown.
        """
        return self.alt_msl_m + self.geoid_sep_m


@dataclass(frozen=True)
class GroundVelocity:
    """Velocity over ground from RMC or VTG.

    ``course_deg``: degrees true, clockwise from north; ``east_mps = speed*sin(course)``,
    ``north_mps = speed*cos(course)``. ``standstill``: the course was empty and the speed
    at most STANDSTILL_MAX_SPEED_MPS, so the receiver stands still: speed, east and north
    are 0 and course_deg is 0 (the measured noise speed is dropped).
    """

    talker: str
    sentence: str
    speed_mps: float
    course_deg: float
    east_mps: float
    north_mps: float
    utc_s: object = None
    date: object = None      # (year, month, day) of an RMC, else None
    standstill: bool = False


@dataclass(frozen=True)
class GstErrors:
    """One GST sentence, parsed: the receiver's estimate of its position error.

    Standard deviations in metres (NaN where the field was empty): ``rms_m`` of the range
    residuals, the error ellipse's semi-major and semi-minor axes and the orientation of
    the semi-major axis (degrees from true north), then the latitude, longitude and
    altitude errors. ``utc_s``: the UTC time of day of the epoch (s), None if empty.
    """

    talker: str
    utc_s: object
    rms_m: float
    semi_major_m: float
    semi_minor_m: float
    orientation_deg: float
    lat_sigma_m: float
    lon_sigma_m: float
    alt_sigma_m: float

    @property
    def sigmas_known(self):
        """Whether the latitude, longitude and altitude sigmas are all sent and positive.

        A zero sigma is no estimate: as a covariance it would make a filter trust the fix
        without limit.
        """
        return all(math.isfinite(v) and v > 0.0
                   for v in (self.lat_sigma_m, self.lon_sigma_m, self.alt_sigma_m))


@dataclass(frozen=True)
class Ignored:
    """A well-formed sentence (valid checksum) of a type the driver does not use."""

    sentence_type: str


@dataclass(frozen=True)
class Rejected:
    """A line that must not be used; ``reason`` says why.

    ``no_fix``: the line is well-formed and only reports that the receiver has no valid fix
    (RMC status V, RMC or VTG mode N), which is normal, not a defect.
    """

    reason: str
    no_fix: bool = False

    def __bool__(self):
        return False


@dataclass(frozen=True)
class NavSatContent:
    """The fields of a sensor_msgs/NavSatFix, without ROS."""

    status: int
    service: int
    latitude: float
    longitude: float
    altitude: float
    position_covariance: tuple
    position_covariance_type: int


@dataclass(frozen=True)
class GnssStatusContent:
    """The fields of a reach_rs_driver/GnssStatus (without its header), without ROS."""

    quality: int                # GGA quality as sent (at most UINT8_MAX)
    fix_type: str               # navsat.FIX_* (FIX_TYPE_BY_QUALITY)
    satellites: int             # satellites used, 0 when the field was empty
    hdop: float                 # NaN when not sent
    age_of_corrections_s: float  # NaN when not sent


# ----------------------------------------------------------------------------- helpers

class _Bad(Exception):
    """Internal: a field failed validation (never leaves this module)."""


class _NoFix(_Bad):
    """Internal: a well-formed sentence that reports no valid fix."""


def _number(text, what):
    if not _NUMBER.match(text):
        raise _Bad(f'{what} {text!r} is not a number')
    return float(text)


def _optional_number(text, what):
    return _NAN if text == '' else _number(text, what)


def _utc_seconds(text):
    """hhmmss[.ss] -> seconds of the day, or None for an empty field."""
    if text == '':
        return None
    m = _TIME.match(text)
    if not m:
        raise _Bad(f'UTC time {text!r} is not hhmmss.ss')
    h, mi, s = int(m.group(1)), int(m.group(2)), float(m.group(3))
    if h > 23 or mi > 59 or s >= 61.0:
        raise _Bad(f'UTC time {text!r} out of range')
    return h * 3600.0 + mi * 60.0 + s


def _date(text):
    if text == '':
        return None
    m = _DATE.match(text)
    if not m:
        raise _Bad(f'date {text!r} is not ddmmyy')
    d, mo, y = int(m.group(1)), int(m.group(2)), int(m.group(3))
    if not (1 <= d <= 31 and 1 <= mo <= 12):
        raise _Bad(f'date {text!r} out of range')
    return (2000 + y, mo, d)


def _angle(value_text, hemi_text, pattern, max_deg, what, pos, neg):
    if value_text == '' or hemi_text == '':
        raise _Bad(f'empty {what}')
    m = pattern.match(value_text)
    if not m:
        raise _Bad(f'{what} {value_text!r} is not in degrees-minutes format')
    deg, minutes = int(m.group(1)), float(m.group(2))
    if minutes >= 60.0:
        raise _Bad(f'{what} {value_text!r}: minutes {minutes} >= 60')
    value = deg + minutes / 60.0
    if value > max_deg:
        raise _Bad(f'{what} {value_text!r} out of range (> {max_deg} degrees)')
    if hemi_text == pos:
        return value
    if hemi_text == neg:
        return -value
    raise _Bad(f'{what} hemisphere {hemi_text!r} is not {pos} or {neg}')


def _not_null_island(lat, lon):
    # A receiver (or a parser like pynmea2 reading empty fields) writing zeros for an
    # unknown position: (0, 0) is never a real fix of this robot.
    if lat == 0.0 and lon == 0.0:
        raise _Bad('position (0, 0) is not a real fix (zeroed position fields?)')


def _velocity(talker, sentence, speed_mps, course_text, utc_s=None, date=None):
    if not 0.0 <= speed_mps <= MAX_SPEED_MPS:
        raise _Bad(f'speed {speed_mps:g} m/s out of range [0, {MAX_SPEED_MPS:g}]')
    if course_text == '':
        if speed_mps > STANDSTILL_MAX_SPEED_MPS:
            raise _Bad(f'empty course with non-zero speed {speed_mps:.3f} m/s (above the '
                       f'standstill bound {STANDSTILL_MAX_SPEED_MPS:g} m/s)')
        return GroundVelocity(talker, sentence, 0.0, 0.0, 0.0, 0.0, utc_s, date,
                              standstill=True)
    course = _number(course_text, 'course')
    if not 0.0 <= course <= 360.0:
        raise _Bad(f'course {course:g} out of range [0, 360]')
    c = math.radians(course)
    return GroundVelocity(talker, sentence, speed_mps, course,
                          speed_mps * math.sin(c), speed_mps * math.cos(c), utc_s, date)


def _fields(data, n, sentence):
    if len(data) < n:
        raise _Bad(f'truncated {sentence}: {len(data)} fields, need {n}')
    return data


# ------------------------------------------------------------------------ sentence parsers

def _parse_gga(talker, f):
    f = _fields(f, 14, 'GGA')
    utc = _utc_seconds(f[0])
    if not _UNSIGNED_INT.match(f[5]):
        raise _Bad(f'fix quality {f[5]!r} is not an integer')
    quality = int(f[5])
    num_sats = int(f[6]) if _UNSIGNED_INT.match(f[6]) else None
    if f[6] != '' and num_sats is None:
        raise _Bad(f'satellite count {f[6]!r} is not an integer')
    hdop = _optional_number(f[7], 'HDOP')
    alt = _optional_number(f[8], 'altitude')
    sep = _optional_number(f[10], 'geoid separation')
    age = _optional_number(f[12], 'age of corrections')
    if age < 0.0:
        raise _Bad(f'age of corrections {f[12]!r} is negative')
    if _STATUS_BY_QUALITY.get(quality, STATUS_NO_FIX) == STATUS_NO_FIX:
        # No fix: whatever the position fields hold, they are not a position.
        return GgaFix(talker, utc, _NAN, _NAN, quality, num_sats, hdop, _NAN, _NAN, age)
    lat = _angle(f[1], f[2], _LAT, 90.0, 'latitude', 'N', 'S')
    lon = _angle(f[3], f[4], _LON, 180.0, 'longitude', 'E', 'W')
    _not_null_island(lat, lon)
    if not (math.isfinite(hdop) and 0.0 < hdop <= MAX_HDOP):
        raise _Bad(f'HDOP {f[7]!r} missing or out of range (0, {MAX_HDOP:g}]')
    if math.isfinite(alt) and not MIN_ALT_M <= alt <= MAX_ALT_M:
        raise _Bad(f'altitude {alt:g} m out of range')
    if math.isfinite(sep) and abs(sep) > 1000.0:
        raise _Bad(f'geoid separation {sep:g} m out of range')
    return GgaFix(talker, utc, lat, lon, quality, num_sats, hdop, alt, sep, age)


def _parse_rmc(talker, f):
    # time, status, lat, N/S, lon, E/W, speed (kn), course, date, magnetic variation, E/W,
    # then (NMEA 2.3) the FAA mode and (NMEA 4.1) the navigational status, not used here
    f = _fields(f, 11, 'RMC')
    utc = _utc_seconds(f[0])
    if f[1] != 'A':
        raise _NoFix(f'RMC status {f[1]!r} is not A (valid)')
    if len(f) > 11 and f[11] == 'N':
        raise _NoFix('RMC mode N (not valid)')
    # The position must be sane too, or the whole sentence is suspect.
    _not_null_island(_angle(f[2], f[3], _LAT, 90.0, 'latitude', 'N', 'S'),
                     _angle(f[4], f[5], _LON, 180.0, 'longitude', 'E', 'W'))
    if f[6] == '':
        raise _Bad('empty speed over ground')
    knots = _number(f[6], 'speed')
    return _velocity(talker, 'RMC', knots / KNOTS_PER_MPS, f[7], utc, _date(f[8]))


def _parse_vtg(talker, f):
    # course true, T, course magnetic, M, speed, N (knots), speed, K (km/h), FAA mode
    f = _fields(f, 8, 'VTG')
    if len(f) > 8 and f[8] == 'N':
        raise _NoFix('VTG mode N (not valid)')
    if f[4] != '':
        speed = _number(f[4], 'speed (knots)') / KNOTS_PER_MPS
    elif f[6] != '':
        speed = _number(f[6], 'speed (km/h)') / KMPH_PER_MPS
    else:
        raise _Bad('empty speed over ground')
    return _velocity(talker, 'VTG', speed, f[0])


def _parse_gst(talker, f):
    # time, rms, semi-major, semi-minor, orientation, lat sigma, lon sigma, alt sigma
    f = _fields(f, 8, 'GST')
    utc = _utc_seconds(f[0])
    names = ('RMS', 'semi-major axis', 'semi-minor axis', 'orientation', 'latitude sigma',
             'longitude sigma', 'altitude sigma')
    values = [_optional_number(text, what) for text, what in zip(f[1:8], names)]
    for v, what in zip(values, names):
        if what != 'orientation' and v < 0.0:
            raise _Bad(f'{what} {v:g} is negative')
    return GstErrors(talker, utc, *values)


_PARSERS = {'GGA': _parse_gga, 'RMC': _parse_rmc, 'VTG': _parse_vtg, 'GST': _parse_gst}


def _clip(line):
    return line if len(line) <= 60 else line[:57] + '...'


def parse_sentence(line):
    """Parse one NMEA line (``str`` or ``bytes``, with or without CR/LF).

    Returns :class:`GgaFix`, :class:`GroundVelocity`, :class:`GstErrors`, :class:`Ignored`
    or :class:`Rejected`; never raises."""
    try:
        return _parse(line)
    except Exception as e:  # noqa: BLE001 - the contract is "never raises"
        return Rejected(f'unexpected parse failure {type(e).__name__}: {e}')


def _parse(line):
    if isinstance(line, (bytes, bytearray)):
        if len(line) > MAX_LINE_CHARS + 2:
            return Rejected(f'line of {len(line)} bytes is longer than {MAX_LINE_CHARS}')
        try:
            line = bytes(line).decode('ascii')
        except UnicodeDecodeError:
            return Rejected('non-ASCII bytes')
    elif not isinstance(line, str):
        return Rejected(f'not text: {type(line).__name__}')
    line = line.strip('\r\n\t ')
    if not line:
        return Rejected('empty line')
    if len(line) > MAX_LINE_CHARS:
        return Rejected(f'line of {len(line)} characters is longer than {MAX_LINE_CHARS}')
    if not _PRINTABLE.fullmatch(line):
        return Rejected(f'non-printable or non-ASCII characters in {_clip(line)!r}')
    if not line.startswith('$'):
        return Rejected(f'does not start with $: {_clip(line)!r}')
    m = _CHECKSUM.match(line)
    if not m:
        if '*' not in line:
            return Rejected(f'missing checksum: {_clip(line)!r}')
        return Rejected(f'malformed sentence or checksum field: {_clip(line)!r}')
    body, cs = m.group('body'), m.group('cs')
    want = checksum(body)
    if cs.upper() != want:
        return Rejected(f'bad checksum {cs.upper()} (computed {want}): {_clip(line)!r}')
    a = _ADDRESS.match(line)
    if not a:
        return Rejected(f'bad address field: {_clip(line)!r}')
    fields = body.split(',')[1:]
    if any(len(f) > MAX_FIELD_CHARS for f in fields):
        return Rejected(f'field longer than {MAX_FIELD_CHARS} characters: {_clip(line)!r}')
    addr = a.group('addr')
    # Talker sentences only: two-character talker + GGA/RMC/VTG/GST. Proprietary ones ($P...)
    # lay their fields out as their manufacturer likes, even when the name ends in RMC.
    proprietary = addr.startswith('P')
    parser = _PARSERS.get(addr[2:]) if len(addr) == 5 and not proprietary else None
    if parser is None:
        return Ignored(addr)
    try:
        return parser(addr[:2], fields)
    except _NoFix as e:
        return Rejected(f'{addr}: {e}', no_fix=True)
    except _Bad as e:
        return Rejected(f'{addr}: {e}')


# ------------------------------------------------------------------------ line assembly

class LineAssembler:
    """Byte chunks in, complete lines (``bytes``, terminators removed) out.

    Lines end at CR, LF or CRLF; empty lines are dropped. A line longer than
    ``max_line_bytes`` is dropped whole (counted in ``overflows``) and the buffer never
    holds more than ``max_line_bytes``: a newline-free stream cannot grow memory. The
    output does not depend on how the input was cut into chunks."""

    _TERMINATOR = re.compile(rb'[\r\n]')

    def __init__(self, max_line_bytes=MAX_LINE_CHARS + 2):
        if max_line_bytes < 1:
            raise ValueError('max_line_bytes must be >= 1')
        self.max_line_bytes = int(max_line_bytes)
        self.overflows = 0
        self._buf = b''
        self._discarding = False

    def reset(self):
        """Forget a partial line (call when the link is re-opened)."""
        self._buf = b''
        self._discarding = False

    def feed(self, chunk):
        """Take a chunk of bytes; return the lines it completes (``bytes``, terminators removed).

        A line too long for ``max_line_bytes`` is dropped and counted in ``overflows``.
        """
        out = []
        parts = self._TERMINATOR.split(bytes(chunk))
        for seg in parts[:-1]:
            if self._discarding:
                self._discarding = False
            else:
                line = self._buf + seg
                if len(line) > self.max_line_bytes:
                    self.overflows += 1
                elif line:
                    out.append(line)
            self._buf = b''
        rest = parts[-1]
        if not self._discarding and rest:
            self._buf += rest
            if len(self._buf) > self.max_line_bytes:
                self.overflows += 1
                self._discarding = True
                self._buf = b''
        return out


# ------------------------------------------------------------------- NavSatFix content

def navsat_from_gga(fix, epe_by_quality=None, gst=None):
    """NavSatFix content of a :class:`GgaFix`, as nmea_navsat_driver maps it.

    ``epe_by_quality``: default estimated position error (m) per GGA quality
    (``DEFAULT_EPE_BY_QUALITY`` for missing keys). Qualities without a fix (0, and any
    quality nmea_navsat_driver does not know) give STATUS_NO_FIX with NaN position and
    COVARIANCE_TYPE_UNKNOWN. ``gst``: the :class:`GstErrors` of the epoch
    (:class:`GstPairing`) or None; with its sigmas known, a fix's covariance is
    ``diag(lon_sigma^2, lat_sigma^2, alt_sigma^2)`` (east, north, up),
    COVARIANCE_TYPE_DIAGONAL_KNOWN, else the HDOP mapping above."""
    epe_table = dict(DEFAULT_EPE_BY_QUALITY)
    if epe_by_quality:
        epe_table.update(epe_by_quality)
    status = _STATUS_BY_QUALITY.get(fix.quality, STATUS_NO_FIX)
    if status == STATUS_NO_FIX:
        epe = epe_table[0]
        cov_type = COVARIANCE_TYPE_UNKNOWN
        lat = lon = alt = _NAN
    else:
        epe = epe_table.get(fix.quality, epe_table[0])
        cov_type = COVARIANCE_TYPE_APPROXIMATED
        lat, lon, alt = fix.lat_deg, fix.lon_deg, fix.alt_ellipsoid_m
    if status != STATUS_NO_FIX and gst is not None and gst.sigmas_known:
        cov = (gst.lon_sigma_m ** 2, 0.0, 0.0, 0.0, gst.lat_sigma_m ** 2, 0.0,
               0.0, 0.0, gst.alt_sigma_m ** 2)
        return NavSatContent(status, SERVICE_GPS, lat, lon, alt, cov,
                             COVARIANCE_TYPE_DIAGONAL_KNOWN)
    h = fix.hdop
    horizontal = (h * epe) ** 2
    vertical = (2.0 * h * (2.0 * epe)) ** 2
    cov = (horizontal, 0.0, 0.0, 0.0, horizontal, 0.0, 0.0, 0.0, vertical)
    return NavSatContent(status, SERVICE_GPS, lat, lon, alt, cov, cov_type)


def gnss_status_from_gga(fix):
    """GnssStatus content of a :class:`GgaFix`, with or without a fix.

    ``fix_type`` from :data:`FIX_TYPE_BY_QUALITY` (FIX_OTHER for other qualities); an
    empty satellite count is 0; quality and satellites above UINT8_MAX (no receiver
    sends them; the parser takes up to four digits) are UINT8_MAX.
    """
    sats = 0 if fix.num_sats is None else min(fix.num_sats, UINT8_MAX)
    return GnssStatusContent(min(fix.quality, UINT8_MAX),
                             FIX_TYPE_BY_QUALITY.get(fix.quality, FIX_OTHER), sats,
                             fix.hdop, fix.age_s)


def utc_difference_s(later_s, earlier_s):
    """``later_s - earlier_s`` of two UTC times of day (s), in [-43200, 43200).

    Across midnight too: 00:00:00.1 is 0.2 s after 23:59:59.9.
    """
    day = 86400.0
    return (later_s - earlier_s + day / 2) % day - day / 2


class GstPairing:
    """Gives each GGA of one stream the GST that describes its error, or None.

    Receivers send an epoch's GST after its GGA, so the GST available when a GGA arrives
    is normally the previous epoch's. :meth:`for_gga` returns the latest GST when its UTC
    time is not after the GGA's and at most ``max_age_s`` before it, and either the same
    epoch (a receiver sending GST first) or recorded just after a GGA of the same epoch
    and of the same quality as this GGA: at a change of fix type the first fix of the new
    type gets None (the HDOP mapping), never the other type's sigmas. A GGA or GST without
    UTC time pairs with nothing. A GST with empty fields replaces the one before, so the
    fallback to the HDOP mapping follows at once (navsat_from_gga checks the sigmas).
    """

    def __init__(self, max_age_s):
        if not (math.isfinite(max_age_s) and max_age_s >= 0.0):
            raise ValueError(f'max_age_s must be finite and >= 0, got {max_age_s!r}')
        self.max_age_s = float(max_age_s)
        self._gst = None            # (GstErrors, quality of its epoch's GGA or None)
        self._last_gga = None       # (utc_s, quality) of the last GGA

    def add_gst(self, gst):
        """Record a :class:`GstErrors` (the latest replaces the one before)."""
        quality = None
        if gst.utc_s is not None and self._last_gga is not None \
                and self._last_gga[0] is not None \
                and abs(utc_difference_s(gst.utc_s, self._last_gga[0])) <= SAME_EPOCH_TOL_S:
            quality = self._last_gga[1]
        self._gst = (gst, quality)

    def for_gga(self, gga):
        """The :class:`GstErrors` for ``gga``'s covariance, or None (the HDOP mapping).

        Then remembers the GGA's epoch and quality for the GST that follows it.
        """
        self._last_gga = (gga.utc_s, gga.quality)
        if self._gst is None or gga.utc_s is None or self._gst[0].utc_s is None:
            return None
        gst, quality = self._gst
        age = utc_difference_s(gga.utc_s, gst.utc_s)
        if not -SAME_EPOCH_TOL_S <= age <= self.max_age_s + SAME_EPOCH_TOL_S:
            return None
        if abs(age) <= SAME_EPOCH_TOL_S or quality == gga.quality:
            return gst
        return None


def gga_unix_time(utc_s, reference_unix_s):
    """Absolute UNIX time (s) of a GGA time of day ``utc_s`` (s), or None.

    The instant with that UTC time of day nearest to ``reference_unix_s`` (the receive
    time, UNIX s), so a fix just before midnight received just after it maps to the
    previous day. None when ``utc_s`` is None or the reference is not finite.
    """
    if utc_s is None or not math.isfinite(reference_unix_s):
        return None
    day = 86400.0
    midnight = math.floor(reference_unix_s / day) * day
    t = midnight + utc_s
    if t - reference_unix_s > day / 2:
        t -= day
    elif reference_unix_s - t > day / 2:
        t += day
    return t


# A GNSS time more than GNSS_MAX_AGE_S (s) before its receipt means a clock that is not
# synchronised: a receiver's output latency is tens of ms (the Reach), and a clock ahead by
# d looks like a latency d, which would put every fix d * v behind along the track,
# unnoticed by the gate.
GNSS_MAX_AGE_S = 0.25


def gnss_stamp(utc_s, receipt_unix_s, max_age_s=GNSS_MAX_AGE_S):
    """The measurement time (UNIX s) of a sentence, and its lag behind the receipt (s).

    The sentence has the UTC time of day ``utc_s`` and came at ``receipt_unix_s``.
    reach_rs_driver's ``~stamp_source: gnss``: the GNSS time when it lies 0 to ``max_age_s``
    before the receipt; else (a clock not synchronised to GNSS time, or no time in the
    sentence) None for the time, and the caller uses the receipt time. The lag is None
    without a time."""
    t = gga_unix_time(utc_s, receipt_unix_s)
    if t is None:
        return None, None
    lag = receipt_unix_s - t
    return (t if 0.0 <= lag <= max_age_s else None), lag
