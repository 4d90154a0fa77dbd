"""Unit tests of p2p_nav_core.ntrip.client: requests, response heads (v1, v2, errors),
chunked decoding, the reconnect back-off and the GGA for VRS mount points."""
import base64
import random

import pytest

from p2p_nav_core.nmea.parse import GgaFix, parse_sentence
from p2p_nav_core.ntrip import client, rtcm


def _lines(request):
    assert request.endswith(b'\r\n\r\n')
    return request.decode('ascii').split('\r\n')[:-2]


def test_request_v1():
    lines = _lines(client.build_request('caster.example', 2101, 'MOUNT1', 'user', 'pa:ss',
                                        version=1))
    assert lines[0] == 'GET /MOUNT1 HTTP/1.0'
    assert 'User-Agent: NTRIP p2p_nav/0.1' in lines
    assert 'Host: caster.example:2101' in lines
    assert not any(line.startswith('Ntrip-Version') for line in lines)
    # base64 of "user:pa:ss" (a colon in the password stays: only the first one splits)
    assert 'Authorization: Basic dXNlcjpwYTpzcw==' in lines
    assert base64.b64decode('dXNlcjpwYTpzcw==') == b'user:pa:ss'


def test_request_v2_and_no_credentials():
    lines = _lines(client.build_request('10.0.0.1', 2101, '/VRS_RTCM3', version=2))
    assert lines[0] == 'GET /VRS_RTCM3 HTTP/1.1'
    assert 'Ntrip-Version: Ntrip/2.0' in lines and 'Host: 10.0.0.1:2101' in lines
    assert not any(line.startswith('Authorization') for line in lines)
    with pytest.raises(ValueError, match='mount point'):
        client.build_request('h', 1, '')
    with pytest.raises(ValueError, match='mount point'):
        client.build_request('h', 1, 'A B')
    with pytest.raises(ValueError, match='version'):
        client.build_request('h', 1, 'A', version=3)


def _feed_in_pieces(reader, data, rng):
    out = b''
    i = 0
    while i < len(data):
        n = rng.randint(1, 30)
        out += reader.feed(data[i:i + n])
        i += n
    return out


def test_v1_icy_response_then_raw_stream():
    frames = rtcm.build_message(1005, 19) + rtcm.build_message(1077, 200)
    reader = client.ResponseReader('M')
    assert reader.feed(b'ICY 2') == b'' and reader.response is None
    body = reader.feed(b'00 OK\r\n' + frames[:10])
    assert reader.response.version == 1 and not reader.response.chunked
    assert body + reader.feed(frames[10:]) == frames
    # an empty line after ICY 200 OK is not body
    reader = client.ResponseReader('M')
    assert _feed_in_pieces(reader, b'ICY 200 OK\r\n\r\n' + frames, random.Random(1)) == frames


def test_v2_http_response_plain_and_chunked():
    frames = rtcm.build_message(1005, 19) + rtcm.build_message(1077, 300)
    head = b'HTTP/1.1 200 OK\r\nNtrip-Version: Ntrip/2.0\r\nContent-Type: gnss/data\r\n'
    reader = client.ResponseReader('M')
    assert _feed_in_pieces(reader, head + b'\r\n' + frames, random.Random(2)) == frames
    assert reader.response.version == 2 and not reader.response.chunked
    # chunked: chunks of uneven sizes, hex sizes with an extension, the last chunk
    chunked = b''
    i, rng = 0, random.Random(3)
    while i < len(frames):
        n = rng.randint(1, 120)
        piece = frames[i:i + n]
        chunked += b'%X' % len(piece) + (b';ext=1' if i == 0 else b'') + b'\r\n' + piece + b'\r\n'
        i += n
    chunked += b'0\r\n\r\n'
    reader = client.ResponseReader('M')
    got = _feed_in_pieces(reader, head + b'Transfer-Encoding: chunked\r\n\r\n' + chunked, rng)
    assert got == frames and reader.response.chunked and reader.ended


def test_chunked_decoder_errors():
    dec = client.ChunkedDecoder()
    assert dec.feed(b'5\r\nhel') == b'hel'
    assert dec.feed(b'lo\r\n3\r\nabc\r\n') == b'loabc'
    assert not dec.done
    with pytest.raises(client.NtripError, match='chunk size'):
        client.ChunkedDecoder().feed(b'zz\r\n')
    for size in (b'-1', b'0x3', b'1_0', b'+3', b''):       # int(., 16) takes all but the last
        with pytest.raises(client.NtripError, match='chunk size'):
            client.ChunkedDecoder().feed(size + b'\r\nABCDEFG\r\n')
    assert client.ChunkedDecoder().feed(b'1F;ext=1\r\n' + b'x' * 31) == b'x' * 31
    with pytest.raises(client.NtripError, match='no CRLF'):
        client.ChunkedDecoder().feed(b'2\r\nabXY')


def test_sourcetable_means_no_such_mount_point():
    table = b'SOURCETABLE 200 OK\r\nServer: X\r\n\r\nSTR;OTHER;...\r\nENDSOURCETABLE\r\n'
    with pytest.raises(client.NtripMountpointError, match="no mount point 'NOPE'"):
        client.ResponseReader('/NOPE').feed(table)
    # NTRIP 1 caster that sends the status line alone first
    with pytest.raises(client.NtripMountpointError):
        client.ResponseReader('NOPE').feed(b'SOURCETABLE 200 OK\r\n')
    v2 = b'HTTP/1.1 200 OK\r\nContent-Type: gnss/sourcetable\r\n\r\nSTR;A\r\n'
    with pytest.raises(client.NtripMountpointError, match='~mountpoint'):
        client.ResponseReader('NOPE').feed(v2)


def test_unauthorised_names_the_credentials():
    with pytest.raises(client.NtripAuthError, match="user 'bob'.*~username and ~password"):
        client.ResponseReader('M', 'bob').feed(b'HTTP/1.1 401 Unauthorized\r\n\r\n')
    with pytest.raises(client.NtripAuthError, match='~username is empty'):
        client.ResponseReader('M').feed(b'ICY 401 Unauthorized\r\n')


def test_other_answers_are_errors():
    with pytest.raises(client.NtripError, match='404'):
        client.ResponseReader('M').feed(b'HTTP/1.0 404 Not Found\r\n\r\n')
    with pytest.raises(client.NtripError, match='first 8192 bytes'):
        client.ResponseReader('M').feed(b'x' * 9000)


def test_gga_from_fix_round_trips_through_the_parser():
    stamp = 1534241730.2          # 2018-08-14 10:15:30.20 UTC
    gga = client.gga_from_fix(stamp, 50.98244959, 3.77793531, 58.2, 0)
    assert gga.startswith('$GPGGA,101530.20,') and gga.endswith('\r\n')
    body, cs = gga.strip()[1:].split('*')
    xor = 0
    for c in body.encode('ascii'):
        xor ^= c
    assert cs == f'{xor:02X}'
    fix = parse_sentence(gga.strip())
    assert isinstance(fix, GgaFix) and fix.quality == 1
    assert fix.lat_deg == pytest.approx(50.98244959, abs=1e-9)
    assert fix.lon_deg == pytest.approx(3.77793531, abs=1e-9)
    # altitude + geoid separation = the NavSatFix's ellipsoidal height
    assert body.split(',')[9] == '58.200' and body.split(',')[11] == '0.000'
    assert parse_sentence(client.gga_from_fix(stamp, -33.5, -70.6, 0.0, 2).strip()).quality == 2


def test_no_gga_without_a_fix():
    nan = float('nan')
    assert client.gga_from_fix(0.0, 50.0, 3.0, 10.0, -1) is None
    assert client.gga_from_fix(0.0, nan, 3.0, 10.0, 0) is None
    assert client.gga_from_fix(0.0, 91.0, 3.0, 10.0, 0) is None
    assert client.gga_from_fix(0.0, 50.0, 3.0, nan, 0) is not None   # altitude unknown
