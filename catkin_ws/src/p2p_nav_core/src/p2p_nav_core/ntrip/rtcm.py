"""RTCM 3 framing: the CRC-24Q, a streaming framer and a frame builder.

An RTCM 3 frame (RTCM 10403.x, section 4) is::

    0xD3 | 6 reserved bits (0) + 10-bit payload length | payload (0..1023 bytes) | CRC-24Q

the CRC (polynomial 0x1864CFB, initial value 0, no reflection, no final XOR) covering the
three header bytes and the payload, sent most significant byte first. The first 12 bits of
the payload are the message number (1005 the station position, 1077 GPS MSM7, ...).

:class:`RtcmFramer` takes the bytes of a caster as they come, in chunks of any size, and
returns the complete frames with a valid CRC. A byte that cannot start a frame (not 0xD3,
or reserved bits not zero) is skipped, and a frame whose CRC does not match is rejected
and counted, the search resuming one byte after its preamble (a 0xD3 inside garbage or
inside a payload is not a frame): the framer resynchronises on its own after any garbage.

Why our own code and not pyrtcm's (or pygnssutils' GNSSNTRIPClient, which uses it): a
client that forwards corrections needs only the framing and the CRC, some 60 lines, while
pyrtcm decodes every message type (and pulls in pynmeagps), and pygnssutils pulls in nine
packages that neither Debian nor Ubuntu packages; every one would be a pinned PyPI line of
scripts/requirements-pip.txt. Their CRC is the same bitwise algorithm as the one the unit
test checks this table-driven one against.
"""
from typing import NamedTuple

PREAMBLE = 0xD3
CRC24Q_POLY = 0x1864CFB
MAX_PAYLOAD_BYTES = 1023          # 10-bit length field
HEADER_BYTES = 3
CRC_BYTES = 3


def _crc_table():
    table = []
    for byte in range(256):
        crc = byte << 16
        for _ in range(8):
            crc <<= 1
            if crc & 0x1000000:
                crc ^= CRC24Q_POLY
        table.append(crc & 0xFFFFFF)
    return tuple(table)


_TABLE = _crc_table()


def crc24q(data, crc=0):
    """The CRC-24Q of ``data`` (bytes), continuing from ``crc``; an int below 2**24."""
    for byte in data:
        crc = ((crc << 8) & 0xFFFFFF) ^ _TABLE[((crc >> 16) ^ byte) & 0xFF]
    return crc


def message_number(payload):
    """The message number of a payload: its first 12 bits (None for under two bytes)."""
    if len(payload) < 2:
        return None
    return (payload[0] << 4) | (payload[1] >> 4)


def build_frame(payload):
    """The complete frame (preamble, length, ``payload``, CRC) of a payload of bytes."""
    payload = bytes(payload)
    if len(payload) > MAX_PAYLOAD_BYTES:
        raise ValueError(f'RTCM 3 payload of {len(payload)} bytes: at most '
                         f'{MAX_PAYLOAD_BYTES}')
    head = bytes((PREAMBLE, len(payload) >> 8, len(payload) & 0xFF)) + payload
    return head + crc24q(head).to_bytes(3, 'big')


def build_message(number, body_bytes, fill=0):
    """A frame of message ``number`` (0..4095) whose payload is ``body_bytes`` long.

    The 12 bits of the number are followed by ``fill`` bytes (an int 0..255, or a bytes
    pattern repeated): a well-framed message for tests and the fake caster, not a decodable
    observation. ``body_bytes`` counts the whole payload and is at least 2.
    """
    if not 0 <= number <= 0xFFF:
        raise ValueError(f'RTCM message number {number}: must be 0..4095')
    if body_bytes < 2:
        raise ValueError('an RTCM payload with a message number is at least 2 bytes')
    pattern = bytes((fill,)) if isinstance(fill, int) else bytes(fill)
    rest = (pattern * (body_bytes // max(1, len(pattern)) + 1))[:body_bytes - 1]
    payload = bytes((number >> 4, ((number & 0xF) << 4) | (rest[0] & 0x0F))) + rest[1:]
    return build_frame(payload)


class Frame(NamedTuple):
    """One complete RTCM 3 frame with a valid CRC."""

    number: int          # message number (first 12 bits of the payload); None if < 2 bytes
    payload: bytes
    raw: bytes           # the whole frame as received, to forward to the receiver


class RtcmFramer:
    """Streaming RTCM 3 framer: ``feed(chunk)`` returns the frames the chunk completes.

    Counters (ints, read by diagnostics): ``frames`` (valid), ``bad_crc`` (rejected
    frames), ``skipped_bytes`` (bytes that could not start a frame). A partial frame stays
    buffered until the next chunk; the buffer never exceeds one maximal frame plus a chunk.
    """

    def __init__(self):
        self._buf = bytearray()
        self.frames = 0
        self.bad_crc = 0
        self.skipped_bytes = 0

    def reset(self):
        """Forget a partial frame (a new connection starts afresh); counters are kept."""
        self._buf.clear()

    def feed(self, chunk):
        """Append ``chunk`` (bytes) and return the list of complete valid frames."""
        buf = self._buf
        buf.extend(chunk)
        out = []
        while True:
            start = buf.find(PREAMBLE)
            if start < 0:
                self.skipped_bytes += len(buf)
                buf.clear()
                break
            if start:
                self.skipped_bytes += start
                del buf[:start]
            if len(buf) < HEADER_BYTES:
                break
            if buf[1] & 0xFC:               # reserved bits set: not a frame header
                self.skipped_bytes += 1
                del buf[:1]
                continue
            length = ((buf[1] & 0x03) << 8) | buf[2]
            total = HEADER_BYTES + length + CRC_BYTES
            if len(buf) < total:
                break
            body = bytes(buf[:HEADER_BYTES + length])
            crc = int.from_bytes(buf[HEADER_BYTES + length:total], 'big')
            if crc24q(body) != crc:
                self.bad_crc += 1
                self.skipped_bytes += 1
                del buf[:1]                 # resynchronise from the next byte
                continue
            payload = body[HEADER_BYTES:]
            out.append(Frame(message_number(payload), payload, bytes(buf[:total])))
            self.frames += 1
            del buf[:total]
        return out
