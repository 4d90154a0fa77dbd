"""Fuzz test of the Reach driver's parsing path (issue 7, GPS input).

The path is exactly what reach_rs_driver/node.py runs on every received chunk:
``LineAssembler.feed`` -> ``parse_sentence`` on each line -> ``GstPairing`` and
``navsat_from_gga`` for a GGA (the NavSatFix it publishes, with the GST of the epoch when
there is one) and ``gnss_status_from_gga`` (its gnss_status). A seeded mutator (fixed
seed: CI is reproducible) derives at least 100,000 sentences from a Reach-style seed corpus
and the known crash inputs of the issue; on half of the mutants the checksum is recomputed
so they pass the checksum gate and exercise the field checks. Asserted: no exception
escapes anything the node calls, the parser's own catch-all ("unexpected parse failure")
never fires, and no published fix with a FIX status (status >= STATUS_FIX) has a
non-finite, out-of-range or (0, 0) position, or a non-finite or negative variance;
gnss_status fits its uint8 fields.

Longer campaigns: ``P2P_FUZZ_CASES=2000000 P2P_FUZZ_SEED=7 pytest -s test_nmea_fuzz.py``.
"""
import collections
import math
import os
import random
import re
import time

from hypothesis import given, settings, strategies as st

from p2p_nav_core.nmea import write as nmea
from p2p_nav_core.nmea.parse import (MAX_LINE_CHARS, MAX_SPEED_MPS, STATUS_FIX, STATUS_NO_FIX,
                                     UINT8_MAX, GgaFix, GroundVelocity, GstErrors, GstPairing,
                                     Ignored, LineAssembler, Rejected, gnss_status_from_gga,
                                     navsat_from_gga, parse_sentence)

FUZZ_CASES = int(os.environ.get('P2P_FUZZ_CASES', '100000'))
FUZZ_SEED = int(os.environ.get('P2P_FUZZ_SEED', '20180814'))

# A Reach-style log: the receiver streams GNGGA + GNRMC at 5 Hz; here 2 s of a straight run
# near the authors' field (50.9824 N, 3.7779 E, 2018-08-14 10:15:30 UTC), in RTK fixed (4),
# RTK float (5), single (1) and no fix (0), written by the same writers fake_robot uses.
T0 = 1534241730.0


def reach_log():
    out = []
    for i, q in enumerate([4] * 4 + [5] * 2 + [1] * 2 + [0] * 2):
        t = T0 + 0.2 * i
        lat, lon = 50.9824501559 + 1.3e-7 * i, 3.7779337071 - 1.5e-7 * i
        out.append(nmea.format_gga(t, lat, lon, quality=q, num_sats=21 - i,
                                   hdop=0.5 + 0.1 * i))
        out.append(nmea.format_rmc(t, lat, lon, 0.3, 330.0, valid=q != 0,
                                   mode={4: 'R', 5: 'F', 1: 'A', 0: 'N'}[q]))
        if q in (4, 5):     # the GST after the epoch's GGA, as a u-blox sends it
            sigma = 0.012 if q == 4 else 0.4
            out.append(nmea.format_gst(t, sigma, 0.8 * sigma, 2.0 * sigma, rms_m=0.9,
                                       semi_major_m=sigma, semi_minor_m=0.8 * sigma,
                                       orientation_deg=12.5))
    out.append(nmea.format_vtg(0.3, 330.0))
    # southern / western hemisphere, so the sign handling is fuzzed too
    out.append(nmea.format_gga(T0, -33.8688197, -151.2092955, quality=4))
    out.append(nmea.format_rmc(T0, -33.8688197, -151.2092955, 1.2, 45.0))
    return [s.strip().encode('ascii') for s in out]


def cs(body):
    """``body`` framed with a valid checksum (no line terminator)."""
    return nmea.with_checksum(body).strip().encode('ascii')


GOOD_GGA_BODY = nmea.format_gga(T0, 50.98245, 3.77793).strip()[1:-3]
# The known crash inputs listed in the issue (nmea_navsat_driver / pynmea2 holes).
CRASH_INPUTS = [
    cs(','.join(GOOD_GGA_BODY.split(',')[:8])),       # GGA truncated after the satellite count
    cs('GPGSV,1,1,200'),                              # GSV with an absurd satellite count
    cs(GOOD_GGA_BODY.replace(',18,', ',123456789012345,')),         # 15-character number
    cs(GOOD_GGA_BODY.replace(',0.6,', ',123456789.12345,')),        # ... as HDOP
    cs(nmea.format_rmc(T0, 50.98245, 3.77793, 0.3, 10.0).strip()[1:-3]
       .replace('101530.00', '101530')),              # RMC time without fractional seconds
    bytes(random.Random(1).getrandbits(8) for _ in range(300)),     # 300 bytes of junk
    '$GNGGA,101530.00,5058.9470,N,00346.6761,E,4,18,0.6,12.0,M,46.0,M,1.0,0000*'
    .encode('ascii') + b'\xc3\xa9\xff',                             # non-ASCII bytes
    cs(GOOD_GGA_BODY)[:-2] + cs(GOOD_GGA_BODY)[-2:].lower(),        # lower-case checksum hex
    cs('GNGGA,' + ','.join(['1234567'] * 12) + ',' + 'x' * 6)[:100],  # a 100-character line
    # beyond the list: what "pynmea2 turns an empty latitude into 0.0" becomes on the wire
    cs(GOOD_GGA_BODY.replace('5058.94700000', '0000.00000000')
       .replace('00346.67580000', '00000.00000000')),
    cs(GOOD_GGA_BODY.replace('5058.94700000,N,00346.67580000,E', ',,,')),
]

_INTERESTING = b'0123456789,.*$-+NSEWAVRFMK \r\n\x00\x7f\xff'


def _mutate_once(rng, s, corpus):
    n = len(s)
    op = rng.randrange(12)
    if op == 0 and n:                                     # bit flip
        i = rng.randrange(n)
        return s[:i] + bytes([s[i] ^ (1 << rng.randrange(8))]) + s[i + 1:]
    if op == 1 and n:                                     # byte replace
        i = rng.randrange(n)
        c = rng.choice(_INTERESTING) if rng.random() < 0.7 else rng.randrange(256)
        return s[:i] + bytes([c]) + s[i + 1:]
    if op == 2:                                           # insertion
        i = rng.randrange(n + 1)
        ins = bytes(rng.choice(_INTERESTING) for _ in range(rng.randint(1, 4)))
        return s[:i] + ins + s[i:]
    if op == 3 and n:                                     # deletion
        i = rng.randrange(n)
        return s[:i] + s[i + rng.randint(1, 4):]
    if op == 4:                                           # truncation
        return s[:rng.randrange(n + 1)]
    if op == 9:                                           # splice two corpus lines
        o = rng.choice(corpus)
        return s[:rng.randrange(n + 1)] + o[rng.randrange(len(o) + 1):]
    if op == 10:                                          # stretch to a long line
        return s + (b',' + s) * rng.randint(1, 5)
    if op == 11:                                          # whole-sentence repetition
        return s[:rng.randrange(n + 1)] + s
    # field-level operations on the comma-separated fields (checksum stays on the last)
    f = s.split(b',')
    k = len(f)
    i, j = rng.randrange(k), rng.randrange(k)
    if op == 5:                                           # field duplication
        f.insert(i, f[j])
    elif op == 6:                                         # field swap
        f[i], f[j] = f[j], f[i]
    elif op == 7:                                         # field emptied / zeroed
        f[i] = b'' if rng.random() < 0.5 else re.sub(rb'\d', b'0', f[i])
    else:                                                 # field replaced by an odd value
        f[i] = rng.choice([b'nan', b'inf', b'-0', b'1e9', b'1_0', b' 1', b'0x1F', b'99999',
                           b'123456789012345', b'-1', b'.', b'+.5', b'60.0', b'5960.0',
                           b'9100.0000', b'18100.0000', b'235960', b'320199'])
    return b','.join(f)


def _fix_checksum(rng, s):
    """Recompute the checksum of a mutant so it passes the checksum gate (hex in upper or
    lower case); the body is everything between the first $ and the last *."""
    start = s.find(b'$')
    start = 0 if start < 0 else start + 1
    end = s.rfind(b'*')
    body = s[start:] if end < start else s[start:end]
    x = 0
    for b in body:
        x ^= b
    hexd = b'%02X' % x if rng.random() < 0.8 else b'%02x' % x
    return b'$' + body + b'*' + hexd


def mutants(seed, count, corpus):
    rng = random.Random(seed)
    for _ in range(count):
        s = rng.choice(corpus)
        for _ in range(rng.choice((1, 1, 1, 2, 2, 3, 5))):
            s = _mutate_once(rng, s, corpus)
        if rng.random() < 0.5:
            s = _fix_checksum(rng, s)
        yield s


def _reason_class(reason):
    """Reason text without the varying values (quoted text, numbers), for the counts."""
    r = re.sub(r"'[^']*'|\"[^\"]*\"|\([^)]*\)", '_', reason)
    r = re.sub(r'\b[0-9A-F]{2}\b|[+-]?\d+(\.\d+)?', '#', r)
    r = re.sub(r'^[^:]{0,12}(GGA|RMC|VTG|GST):', r'\1:', r)
    return r.split(':', 1)[0] if r.startswith(('malformed', 'does not', 'missing',
                                               'bad address', 'non-print')) else r[:60]


def check_fix(content, gga):
    """The invariants of a published NavSatFix; returns what is wrong, or None."""
    if content.status >= STATUS_FIX:
        lat, lon = content.latitude, content.longitude
        if not (math.isfinite(lat) and math.isfinite(lon)):
            return f'non-finite position {lat}, {lon}'
        if abs(lat) > 90.0 or abs(lon) > 180.0:
            return f'position {lat}, {lon} out of range'
        if lat == 0.0 and lon == 0.0:
            return 'position (0, 0)'
        if not all(math.isfinite(c) and c >= 0.0 for c in content.position_covariance[::4]):
            return f'covariance {content.position_covariance}'
        if not gga.has_fix:
            return f'FIX status {content.status} from quality {gga.quality}'
    elif content.status == STATUS_NO_FIX:
        if not (math.isnan(content.latitude) and math.isnan(content.longitude)):
            return f'NO_FIX with a position {content.latitude}, {content.longitude}'
    else:
        return f'unknown status {content.status}'
    return None


def check_velocity(v):
    vals = (v.speed_mps, v.course_deg, v.east_mps, v.north_mps)
    if not all(math.isfinite(x) for x in vals):
        return f'non-finite velocity {vals}'
    if not (0.0 <= v.speed_mps <= MAX_SPEED_MPS and 0.0 <= v.course_deg <= 360.0):
        return f'velocity out of range {vals}'
    return None


def check_gnss_status(g):
    """The invariants of a published GnssStatus; returns what is wrong, or None."""
    if not (0 <= g.quality <= UINT8_MAX and 0 <= g.satellites <= UINT8_MAX):
        return f'GnssStatus quality {g.quality} / satellites {g.satellites} not uint8'
    return None


def run_driver_path(assembler, data, counts, problems, pairing):
    """What ReachRsDriver does with one received chunk, without ROS."""
    for line in assembler.feed(data):
        counts['lines'] += 1
        r = parse_sentence(line)
        if isinstance(r, GgaFix):
            gst = pairing.for_gga(r)
            content = navsat_from_gga(r, gst=gst)
            bad = check_fix(content, r) or check_gnss_status(gnss_status_from_gga(r))
            counts['fix (FIX status)' if content.status >= STATUS_FIX else 'fix (NO_FIX)'] += 1
            counts['fix with a GST covariance'] += content.position_covariance_type == 2
        elif isinstance(r, GstErrors):
            pairing.add_gst(r)
            bad = None
            counts['GST'] += 1
        elif isinstance(r, GroundVelocity):
            bad = check_velocity(r)
            counts['velocity'] += 1
        elif isinstance(r, Ignored):
            bad = None
            counts['ignored'] += 1
        elif isinstance(r, Rejected):
            bad = ('parser catch-all fired: ' + r.reason
                   if r.reason.startswith('unexpected parse failure') else None)
            counts['rejected: ' + ('no fix' if r.no_fix else _reason_class(r.reason))] += 1
        else:
            bad = f'unexpected result type {type(r).__name__}'
        if bad is not None:
            problems.append((line, bad))


def test_fuzz_driver_parsing_path():
    corpus = reach_log() + CRASH_INPUTS
    counts = collections.Counter()
    problems = []
    assembler = LineAssembler()            # one, as the node's link reader has
    pairing = GstPairing(1.1)              # one, as the node has (~gst_max_age_s)
    t0 = time.perf_counter()
    n = 0
    for s in mutants(FUZZ_SEED, FUZZ_CASES, corpus):
        n += 1
        try:
            run_driver_path(assembler, s + b'\r\n', counts, problems, pairing)
        except Exception as e:  # noqa: BLE001 - counting what escapes is the test
            problems.append((s, f'{type(e).__name__}: {e}'))
    # the seeds themselves, unmutated, each once
    for s in corpus:
        run_driver_path(assembler, s + b'\r\n', counts, problems, pairing)
    elapsed = time.perf_counter() - t0
    report = (f'{n} mutants (seed {FUZZ_SEED}) in {elapsed:.1f} s, {assembler.overflows} '
              f'over-long lines dropped by the assembler\n' +
              '\n'.join(f'  {v:7d}  {k}' for k, v in counts.most_common()))
    print('\n' + report)
    assert n >= min(FUZZ_CASES, 100000) and n == FUZZ_CASES
    # the mutator must really get past the gates, or the test proves nothing
    assert counts['fix (FIX status)'] > 1000 and counts['velocity'] > 1000, report
    assert counts['GST'] > 1000 and counts['fix with a GST covariance'] > 100, report
    assert sum(v for k, v in counts.items() if k.startswith('rejected: GGA:')) > 1000, report
    assert not problems, (f'{len(problems)} problems, first ones:\n' +
                          '\n'.join(f'{p[0]!r}: {p[1]}' for p in problems[:10]) + '\n' + report)


def test_crash_inputs_are_refused():
    """Each listed crash input, unmutated: no fix comes out of it (the RMC without
    fractional seconds is a valid sentence and gives its velocity)."""
    results = [parse_sentence(s) for s in CRASH_INPUTS]
    assert [type(r).__name__ for r in results] == [
        'Rejected', 'Ignored', 'Rejected', 'Rejected', 'GroundVelocity', 'Rejected',
        'Rejected', 'GgaFix', 'Rejected', 'Rejected', 'Rejected'], results
    assert 'truncated GGA' in results[0].reason
    assert 'satellite count' in results[2].reason and 'HDOP' in results[3].reason
    assert results[4].utc_s == 10 * 3600 + 15 * 60 + 30
    assert 'non-ASCII' in results[6].reason
    assert CRASH_INPUTS[7].endswith(b'*6f')           # the hex has a letter, in lower case
    assert results[7].lat_deg > 50.9                  # ... and is accepted, as NMEA allows
    assert '(0, 0)' in results[9].reason
    assert 'empty latitude' in results[10].reason


# ------------------------------------------------ chunking: stream == whole lines

_LIMIT = MAX_LINE_CHARS + 2                     # the node's LineAssembler default
_VALID = reach_log() + [CRASH_INPUTS[i] for i in (0, 1, 2, 4, 7, 9)]
_junk = st.binary(max_size=400).map(lambda b: b.replace(b'\r', b'').replace(b'\n', b''))
_line = st.one_of(st.sampled_from(_VALID), _junk,
                  st.sampled_from(_VALID).map(lambda s: s[:len(s) // 2]))


def _parsed(lines):
    out = []
    for line in lines:
        r = parse_sentence(line)
        out.append(repr(r))
        if isinstance(r, GgaFix):
            out.append(repr(navsat_from_gga(r)))
    return out


@settings(max_examples=300, deadline=None)
@given(lines=st.lists(_line, max_size=40),
       terms=st.lists(st.sampled_from([b'\r\n', b'\n', b'\r', b'\r\n\r\n', b'\n\n']),
                      min_size=1, max_size=5),
       sizes=st.lists(st.integers(min_value=1, max_value=1500), min_size=1, max_size=30))
def test_random_chunks_give_the_same_fixes_as_whole_lines(lines, terms, sizes):
    """A stream of valid sentences and junk, cut into chunks of 1-1500 bytes (sizes
    repeated cyclically), gives exactly the parse results (and NavSatFix contents) of its
    whole lines; lines over the node's limit are dropped, empty ones skipped. Complements
    test_nmea_parse.test_chunking_gives_the_same_sentences (cut positions, small limit,
    result types only) with chunk sizes, the driver's limit and the full results."""
    stream = b''.join(line + terms[i % len(terms)] for i, line in enumerate(lines))
    whole_lines = [line for line in lines if line and len(line) <= _LIMIT]
    assembler = LineAssembler()
    got, pos, k = [], 0, 0
    while pos < len(stream):
        chunk = stream[pos:pos + sizes[k % len(sizes)]]
        assert 1 <= len(chunk) <= 1500
        got.extend(assembler.feed(chunk))
        pos += len(chunk)
        k += 1
    assert got == whole_lines
    assert _parsed(got) == _parsed(whole_lines)
    assert assembler.overflows == sum(1 for line in lines if len(line) > _LIMIT)
