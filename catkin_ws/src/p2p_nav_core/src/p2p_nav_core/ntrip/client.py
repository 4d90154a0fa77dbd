"""NTRIP client protocol: the request, the caster's response, chunked bodies, back-off, GGA.

NTRIP 1 (RTCM 10410.0) is HTTP/1.0-like: ``GET /<mount point> HTTP/1.0``, and a caster
that serves the mount point answers ``ICY 200 OK`` followed by the raw stream. NTRIP 2
(RTCM 10410.1) is HTTP/1.1 with the header ``Ntrip-Version: Ntrip/2.0``: the answer is
``HTTP/1.x 200 OK`` with headers, and the body may use chunked transfer encoding, which
:class:`ChunkedDecoder` removes (the receiver must get the RTCM bytes only).
An NTRIP 1 caster that writes header lines after ``ICY 200 OK`` passes them on as body:
the RTCM framer skips them as garbage (counted), which costs nothing.

Every caster answers a request for a mount point it does not have with its source table
(``SOURCETABLE 200 OK`` in NTRIP 1, ``Content-Type: gnss/sourcetable`` in NTRIP 2), and
wrong or missing credentials with ``401``: both become an :class:`NtripError` whose
message names the mount point or the user, since retrying will not help until the
configuration changes (the client keeps retrying at the back-off's cap anyway: a caster
being reconfigured comes back).

:class:`p2p_nav_core.backoff.Backoff` is the reconnect policy of ntrip_client's link:
exponential from ``initial_s``, capped at ``max_s`` (the node's
``reconnect_max_backoff_s``), reset after a good connection, one that delivered a valid
RTCM frame; a caster that accepts and closes at once (too many users)
is therefore not hammered.

:func:`gga_from_fix` builds the GGA a VRS (virtual reference station) mount point needs
to know where the rover is, with :func:`p2p_nav_core.nmea.write.format_gga`.

Why our own code and not pygnssutils' GNSSNTRIPClient: it gives up after a fixed number of
retries (a robot must retry for ever), it is built around its own output queue and GUI
status callbacks, and it pulls in nine PyPI packages that neither Debian nor Ubuntu
packages. The protocol part a client needs is the hundred lines below, unit-tested.
"""
import base64
import math

from p2p_nav_core.nmea import write as nmea

USER_AGENT = 'NTRIP p2p_nav/0.1'
MAX_HEAD_BYTES = 8192     # a response head longer than this is not a caster's

_HEX_DIGITS = b'0123456789abcdefABCDEF'


class NtripError(Exception):
    """The caster refused the request, or its answer is not NTRIP."""


class NtripAuthError(NtripError):
    """401: the caster refused the credentials."""


class NtripMountpointError(NtripError):
    """The caster answered with its source table: no such mount point."""


def build_request(host, port, mountpoint, username='', password='', version=2,
                  user_agent=USER_AGENT):
    """The request (bytes) for ``mountpoint`` on ``host``:``port``, NTRIP ``version`` 1 or 2.

    Basic authorisation when ``username`` is not empty. The Host header goes into both
    versions (NTRIP 2 requires it; NTRIP 1 casters ignore what they do not know).
    """
    mount = mountpoint.lstrip('/')
    if not mount or any(c in mount for c in ' \r\n'):
        raise ValueError(f'mount point {mountpoint!r}: must be non-empty without spaces')
    if version not in (1, 2):
        raise ValueError(f'NTRIP version {version!r}: must be 1 or 2')
    lines = [f'GET /{mount} HTTP/{"1.1" if version == 2 else "1.0"}',
             f'Host: {host}:{int(port)}']
    if version == 2:
        lines.append('Ntrip-Version: Ntrip/2.0')
    lines.append(f'User-Agent: {user_agent}')
    if username:
        token = base64.b64encode(f'{username}:{password}'.encode('utf-8')).decode('ascii')
        lines.append(f'Authorization: Basic {token}')
    lines += ['Accept: */*', 'Connection: close']
    return ('\r\n'.join(lines) + '\r\n\r\n').encode('ascii')


class Response:
    """What the caster's accepted response head said: its protocol and framing."""

    def __init__(self, status_line, headers, chunked):
        self.status_line = status_line
        self.headers = headers        # lower-case name -> value
        self.chunked = chunked

    @property
    def version(self):
        """1 for an ``ICY`` answer, 2 for an HTTP one."""
        return 1 if self.status_line.startswith('ICY') else 2


class ChunkedDecoder:
    """HTTP/1.1 chunked transfer decoding, streaming: ``feed(data)`` returns the body bytes.

    ``done`` turns true at the last (zero-size) chunk: the caster ended the stream. A
    malformed size line raises :class:`NtripError`.
    """

    def __init__(self):
        self._buf = bytearray()
        self._left = 0          # body bytes still to come in the current chunk
        self._crlf = False      # the CRLF after a chunk's data is due
        self.done = False

    def feed(self, data):
        """Decode ``data`` (bytes); returns the body bytes it completes (may be empty)."""
        self._buf.extend(data)
        out = bytearray()
        buf = self._buf
        while buf and not self.done:
            if self._left:
                n = min(self._left, len(buf))
                out += buf[:n]
                del buf[:n]
                self._left -= n
                if not self._left:
                    self._crlf = True
                continue
            if self._crlf:
                if len(buf) < 2:
                    break
                if buf[:2] != b'\r\n':
                    raise NtripError('chunked body: no CRLF after a chunk')
                del buf[:2]
                self._crlf = False
                continue
            end = buf.find(b'\r\n')
            if end < 0:
                if len(buf) > 64:
                    raise NtripError('chunked body: size line too long')
                break
            line = bytes(buf[:end]).split(b';', 1)[0].strip()
            # hex digits only (RFC 9112's chunk-size): int() would also take '-1', '0x3'
            # and '1_0'
            if not line or line.strip(_HEX_DIGITS):
                raise NtripError(f'chunked body: bad chunk size {line[:16]!r}')
            size = int(line, 16)
            del buf[:end + 2]
            if size == 0:
                self.done = True
            self._left = size
        return bytes(out)


def parse_head(head, mountpoint, username=''):
    """The :class:`Response` of a complete response head (bytes, up to the blank line).

    Raises :class:`NtripMountpointError` for a source table, :class:`NtripAuthError` for
    401, :class:`NtripError` for any other answer.
    """
    text = head.decode('latin-1')
    lines = text.split('\r\n')
    status = lines[0].strip()
    headers = {}
    for line in lines[1:]:
        name, sep, value = line.partition(':')
        if sep:
            headers[name.strip().lower()] = value.strip()
    words = status.split()
    code = words[1] if len(words) > 1 else ''
    mount = mountpoint.lstrip('/')
    if status.startswith('SOURCETABLE') or 'sourcetable' in headers.get('content-type', ''):
        raise NtripMountpointError(f'the caster has no mount point {mount!r} (it answered '
                                   f'with its source table): check ~mountpoint')
    if code == '401':
        who = f'user {username!r}' if username else 'no credentials (~username is empty)'
        raise NtripAuthError(f'the caster refused {who} for mount point {mount!r} '
                             f'({status}): check ~username and ~password')
    if status.startswith('ICY') and code == '200':
        return Response(status, headers, chunked=False)
    if status.startswith('HTTP/1.') and code == '200':
        chunked = 'chunked' in headers.get('transfer-encoding', '').lower()
        return Response(status, headers, chunked)
    raise NtripError(f'the caster answered {status[:80]!r} for mount point {mount!r}')


class ResponseReader:
    """The caster's answer as it arrives: ``feed(data)`` returns the stream's body bytes.

    It buffers until the response head is complete (an ``ICY 200 OK`` line, or an HTTP
    head up to its blank line), parses it (:func:`parse_head`, whose errors it raises),
    then passes the body on, de-chunked if need be. ``response`` is None until then.
    """

    def __init__(self, mountpoint, username=''):
        self.mountpoint = mountpoint
        self.username = username
        self.response = None
        self._head = bytearray()
        self._chunked = None

    @property
    def ended(self):
        """True once a chunked stream sent its last chunk."""
        return self._chunked is not None and self._chunked.done

    def feed(self, data):
        """Body bytes in ``data`` (may be empty); raises :class:`NtripError`."""
        if self.response is not None:
            return self._chunked.feed(data) if self._chunked else bytes(data)
        self._head.extend(data)
        head = bytes(self._head)
        if head.startswith(b'ICY'):
            end = head.find(b'\r\n')
            if end < 0:
                return self._check_size()
            body = head[end + 2:]
            if body.startswith(b'\r\n'):        # some casters add an empty line
                body = body[2:]
            head = head[:end + 2]
        else:
            end = head.find(b'\r\n\r\n')
            if end < 0:
                # NTRIP 1 casters answer a bad mount point with SOURCETABLE and the table
                if head.startswith(b'SOURCETABLE') and b'\r\n' in head:
                    parse_head(head, self.mountpoint, self.username)
                return self._check_size()
            body = head[end + 4:]
            head = head[:end]
        self.response = parse_head(head, self.mountpoint, self.username)
        self._head.clear()
        if self.response.chunked:
            self._chunked = ChunkedDecoder()
            return self._chunked.feed(body)
        return body

    def _check_size(self):
        if len(self._head) > MAX_HEAD_BYTES:
            raise NtripError(f'no NTRIP response head in the first {MAX_HEAD_BYTES} bytes '
                             f'(starts {bytes(self._head[:40])!r})')
        return b''


# NavSatStatus.status -> GGA quality: a VRS caster needs the position, and uses the
# quality only to know there is one.
_QUALITY_BY_STATUS = {0: nmea.QUALITY_GPS, 1: nmea.QUALITY_DGPS, 2: nmea.QUALITY_DGPS}


def gga_from_fix(stamp_s, lat_deg, lon_deg, alt_m, status):
    """The GGA (str with CRLF) of a NavSatFix's content, or None without a usable fix.

    ``status`` is NavSatStatus.status (-1 no fix: None). ``alt_m`` is the NavSatFix
    altitude, ellipsoidal (WGS 84): written as the altitude with a geoid separation of
    0, which puts the same ellipsoidal height in the sentence. A NavSatFix carries no
    satellite count nor HDOP: 12 and 1.0 stand in (a caster chooses its virtual station
    from the position alone). Talker GP: the one every caster accepts.
    """
    if status not in _QUALITY_BY_STATUS:
        return None
    if not all(math.isfinite(v) for v in (lat_deg, lon_deg)) \
            or not (-90.0 <= lat_deg <= 90.0 and -180.0 <= lon_deg <= 180.0):
        return None
    alt = alt_m if math.isfinite(alt_m) else 0.0
    return nmea.format_gga(stamp_s, lat_deg, lon_deg, quality=_QUALITY_BY_STATUS[status],
                           num_sats=12, hdop=1.0, alt_m=alt, geoid_sep_m=0.0, talker='GP')
