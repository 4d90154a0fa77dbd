"""Unit tests of p2p_nav_core.ntrip.rtcm: the CRC-24Q against known vectors and a bitwise
implementation written here, frame building, and the streaming framer (chunks, resync,
bad CRCs)."""
import random

from hypothesis import given, settings, strategies as st
import pytest

from p2p_nav_core.ntrip import rtcm

# The 1005 example of RTCM 10403.3 (station position), as printed in the standard and used
# by RTKLIB's and pyrtcm's tests: CRC 0x360B98 in the last three bytes.
EXAMPLE_1005 = bytes.fromhex('D300133ED7D30202980EDEEF34B4BD62AC0941986F33360B98')


def bitwise_crc24q(data):
    """CRC-24Q one bit at a time, straight from the definition (MSB first, init 0)."""
    crc = 0
    for byte in data:
        for i in range(7, -1, -1):
            bit = (byte >> i) & 1
            top = (crc >> 23) & 1
            crc = (crc << 1) & 0xFFFFFF
            if top ^ bit:
                crc ^= 0x864CFB          # 0x1864CFB without its x^24 term
    return crc


def test_crc_known_vectors():
    # the CRC catalogue's check value of CRC-24Q (alias CRC-24/LTE-A) over "123456789"
    assert rtcm.crc24q(b'123456789') == 0xCDE703
    assert bitwise_crc24q(b'123456789') == 0xCDE703
    assert rtcm.crc24q(EXAMPLE_1005[:-3]) == 0x360B98
    assert rtcm.crc24q(b'') == 0
    # the CRC over a frame including its CRC is 0 (a property of this CRC)
    assert rtcm.crc24q(EXAMPLE_1005) == 0


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=300))
def test_crc_equals_the_bitwise_definition(data):
    assert rtcm.crc24q(data) == bitwise_crc24q(data)
    # continuing from a partial CRC equals one pass
    half = len(data) // 2
    assert rtcm.crc24q(data[half:], rtcm.crc24q(data[:half])) == rtcm.crc24q(data)


def test_the_standard_example_parses_as_1005():
    frames = rtcm.RtcmFramer().feed(EXAMPLE_1005)
    assert [f.number for f in frames] == [1005]
    assert frames[0].raw == EXAMPLE_1005 and len(frames[0].payload) == 0x13


def test_build_frame_and_message():
    f = rtcm.build_frame(EXAMPLE_1005[3:-3])
    assert f == EXAMPLE_1005
    m = rtcm.build_message(1077, 40, fill=0xA5)
    assert len(m) == 3 + 40 + 3 and m[0] == 0xD3 and (m[1] << 8 | m[2]) == 40
    assert rtcm.message_number(m[3:-3]) == 1077
    assert rtcm.crc24q(m[:-3]) == int.from_bytes(m[-3:], 'big')
    # 4095 is the largest message number: its 12 bits are all ones
    assert rtcm.message_number(rtcm.build_message(4095, 2)[3:-3]) == 4095
    with pytest.raises(ValueError, match='at most 1023'):
        rtcm.build_frame(bytes(1024))
    with pytest.raises(ValueError, match='0..4095'):
        rtcm.build_message(4096, 10)
    assert len(rtcm.build_frame(bytes(1023))) == 1029


def _stream(rng, n):
    frames = [rtcm.build_message(rng.choice((1005, 1077, 1087, 1230)), rng.randint(2, 1023),
                                 fill=bytes(rng.randrange(256) for _ in range(7)))
              for _ in range(n)]
    return frames


def _chunks(data, rng):
    i = 0
    while i < len(data):
        n = rng.randint(1, 200)
        yield data[i:i + n]
        i += n


def test_frames_cut_into_random_chunks_all_arrive():
    rng = random.Random(7)
    frames = _stream(rng, 50)
    framer = rtcm.RtcmFramer()
    got = []
    for chunk in _chunks(b''.join(frames), rng):
        got += framer.feed(chunk)
    assert [f.raw for f in got] == frames
    assert framer.frames == 50 and framer.bad_crc == 0 and framer.skipped_bytes == 0
    # byte by byte too
    framer = rtcm.RtcmFramer()
    got = [f for b in b''.join(frames[:5]) for f in framer.feed(bytes((b,)))]
    assert [f.raw for f in got] == frames[:5]


def test_resynchronises_after_garbage_and_rejects_bad_crc():
    rng = random.Random(11)
    good = _stream(rng, 6)
    corrupted = bytearray(good[2])
    corrupted[10] ^= 0x01                                   # one bit of the payload
    garbage = b'ICY junk \xd3\xff\xff \xd3\x00\x05abc'      # preambles that start nothing
    data = (garbage + good[0] + good[1] + bytes(corrupted) + b'\x00' * 17 + good[3]
            + b'\xd3' + good[4] + good[5])
    framer = rtcm.RtcmFramer()
    got = []
    for chunk in _chunks(data, rng):
        got += framer.feed(chunk)
    assert [f.raw for f in got] == [good[0], good[1], good[3], good[4], good[5]]
    assert framer.frames == 5
    # the corrupted frame is a bad CRC, and so is the garbage's '\xd3\x00\x05abc' (its
    # 5-byte length takes good[0]'s first bytes as payload and CRC); a 0xD3 inside the
    # corrupted frame's payload may add more. '\xd3\xff' and the lone '\xd3' (followed
    # by good[4]'s 0xD3) have reserved bits set: skipped, not CRC-checked.
    assert framer.bad_crc >= 2
    assert framer.skipped_bytes >= len(garbage) + 17


def test_partial_frame_waits_and_reset_drops_it():
    frame = rtcm.build_message(1077, 100)
    framer = rtcm.RtcmFramer()
    assert framer.feed(frame[:50]) == []
    framer.reset()
    assert framer.feed(frame[50:]) == []        # the tail alone is not a frame
    assert framer.feed(frame) and framer.frames == 1
