"""Unit tests of the GST covariance, its pairing with GGA and the GnssStatus content
(p2p_nav_core.nmea.parse), with hand-written u-blox-style sentences whose checksums the
test computes itself."""
import math

import pytest

from p2p_nav_core.nmea import navsat, write as nmea
from p2p_nav_core.nmea.parse import (COVARIANCE_TYPE_APPROXIMATED,
                                     COVARIANCE_TYPE_DIAGONAL_KNOWN, COVARIANCE_TYPE_UNKNOWN,
                                     STATUS_GBAS_FIX, STATUS_NO_FIX, UINT8_MAX, GgaFix,
                                     GstErrors, GstPairing, Rejected, gnss_status_from_gga,
                                     navsat_from_gga, parse_sentence, utc_difference_s)

# An RTK fixed epoch and an RTK float one 0.2 s later, each GGA followed by its GST, as a
# u-blox ZED-F9P streams them ($GNGST: rms, semi-major, semi-minor, orientation, then the
# latitude, longitude and altitude sigmas, m).
GGA_FIXED = ('$GNGGA,101530.20,5058.94697571,N,00346.67611880,E,4,21,0.5,14.215,M,'
             '46.012,M,1.0,0000*60')
GST_FIXED = '$GNGST,101530.20,0.63,0.021,0.014,37.5,0.018,0.016,0.035*47'
GGA_FLOAT = ('$GNGGA,101530.40,5058.94702210,N,00346.67633415,E,5,19,0.7,14.301,M,'
             '46.012,M,1.2,0000*65')
GST_FLOAT = '$GNGST,101530.40,1.2,0.52,0.41,112.0,0.45,0.48,0.93*7F'
# A GST without an estimate (every field after the time empty) and an RTK fixed GGA
# without the age of corrections.
GST_EMPTY = '$GNGST,101530.60,,,,,,,*67'
GGA_NO_AGE = ('$GNGGA,101530.60,5058.94707000,N,00346.67650000,E,4,20,0.6,14.220,M,'
              '46.012,M,,0000*41')
UTC_FIXED = 10 * 3600 + 15 * 60 + 30.2        # 36930.2 s


def xor_checksum(sentence):
    """The checksum of ``$body*HH`` worked out here: XOR of the characters of ``body``."""
    x = 0
    for c in sentence[1:sentence.index('*')]:
        x ^= ord(c)
    return '%02X' % x


def framed(body):
    """``$body*HH`` with the checksum of xor_checksum."""
    return f'${body}*' + xor_checksum(f'${body}*')


def test_literal_checksums_are_the_xor_of_the_body():
    for s in (GGA_FIXED, GST_FIXED, GGA_FLOAT, GST_FLOAT, GST_EMPTY, GGA_NO_AGE):
        assert s[-2:] == xor_checksum(s), s
    # and one by hand: 'GNGST' = 0x47 ^ 0x4E ^ 0x47 ^ 0x53 ^ 0x54; the Gs cancel,
    # 0x4E ^ 0x53 = 0x1D, 0x1D ^ 0x54 = 0x49
    assert xor_checksum('$GNGST*') == '49' == nmea.checksum('GNGST')


# ------------------------------------------------------------------------ GST parsing

def test_ublox_gst_parsed():
    r = parse_sentence(GST_FIXED)
    assert isinstance(r, GstErrors) and r.talker == 'GN'
    assert r.utc_s == pytest.approx(UTC_FIXED)
    assert (r.rms_m, r.semi_major_m, r.semi_minor_m, r.orientation_deg) == (0.63, 0.021,
                                                                              0.014, 37.5)
    assert (r.lat_sigma_m, r.lon_sigma_m, r.alt_sigma_m) == (0.018, 0.016, 0.035)
    assert r.sigmas_known


@pytest.mark.parametrize('talker', ['GP', 'GN', 'GL', 'GA', 'GB'])
def test_every_talker(talker):
    r = parse_sentence(framed(talker + GST_FIXED[3:GST_FIXED.index('*')]))
    assert isinstance(r, GstErrors) and r.talker == talker and r.lat_sigma_m == 0.018


def test_bad_checksum_rejected():
    wrong = GST_FIXED[:-2] + '%02X' % (int(GST_FIXED[-2:], 16) ^ 0x01)
    r = parse_sentence(wrong)
    assert isinstance(r, Rejected) and 'bad checksum' in r.reason and not r.no_fix


@pytest.mark.parametrize('body, words', [
    ('GNGST,101530.20,0.63,0.021,0.014,37.5,0.018,0.016', 'truncated GST'),
    ('GNGST,101530.20,0.63,0.021,0.014,37.5,-0.018,0.016,0.035', 'latitude sigma'),
    ('GNGST,101530.20,0.63,0.021,0.014,37.5,0.018,abc,0.035', 'longitude sigma'),
    ('GNGST,101530.20,0.63,0.021,0.014,37.5,0.018,0.016,nan', 'altitude sigma'),
    ('GNGST,251530.20,0.63,0.021,0.014,37.5,0.018,0.016,0.035', 'UTC time'),
])
def test_malformed_gst_rejected(body, words):
    r = parse_sentence(framed(body))
    assert isinstance(r, Rejected) and words in r.reason, r


def test_empty_gst_fields_are_nan():
    r = parse_sentence(GST_EMPTY)
    assert isinstance(r, GstErrors) and r.utc_s == pytest.approx(UTC_FIXED + 0.4)
    assert all(math.isnan(v) for v in (r.rms_m, r.lat_sigma_m, r.lon_sigma_m, r.alt_sigma_m))
    assert not r.sigmas_known


def test_gst_writer_round_trip():
    # 2018-08-14 10:15:30.20 UTC; a sim GST: only the three sigmas (and the ellipse)
    line = nmea.format_gst(1534241730.2, 0.015, 0.016, 0.03, semi_major_m=0.016,
                           semi_minor_m=0.015, orientation_deg=0.0)
    assert line == framed('GNGST,101530.20,,0.016,0.015,0.0,0.015,0.016,0.030') + '\r\n'
    r = parse_sentence(line)
    assert (r.lat_sigma_m, r.lon_sigma_m, r.alt_sigma_m) == (0.015, 0.016, 0.03)
    assert math.isnan(r.rms_m) and r.utc_s == pytest.approx(UTC_FIXED)


# ------------------------------------------------------------------ GST covariance

def test_gst_covariance_is_diagonal_enu():
    c = navsat_from_gga(parse_sentence(GGA_FIXED), gst=parse_sentence(GST_FIXED))
    assert c.status == STATUS_GBAS_FIX
    assert c.position_covariance_type == COVARIANCE_TYPE_DIAGONAL_KNOWN == 2
    # east = longitude sigma 0.016^2, north = latitude 0.018^2, up = altitude 0.035^2
    assert c.position_covariance[0] == pytest.approx(2.56e-4, rel=1e-12)
    assert c.position_covariance[4] == pytest.approx(3.24e-4, rel=1e-12)
    assert c.position_covariance[8] == pytest.approx(1.225e-3, rel=1e-12)
    assert [c.position_covariance[i] for i in (1, 2, 3, 5, 6, 7)] == [0.0] * 6


@pytest.mark.parametrize('gst', [
    GST_EMPTY,
    '$GNGST,101530.20,0.63,,,,0.018,0.016,*',       # no altitude sigma
    '$GNGST,101530.20,0.63,,,,0.0,0.0,0.0*',        # zeros: no estimate
])
def test_unknown_sigmas_fall_back_to_hdop(gst):
    if gst.endswith('*'):
        gst = framed(gst[1:-1])
    c = navsat_from_gga(parse_sentence(GGA_FIXED), gst=parse_sentence(gst))
    # the HDOP mapping of GGA_FIXED: (0.5 * 0.02)^2 = 1e-4, up (2 * 0.5 * 0.04)^2 = 1.6e-3
    assert c.position_covariance_type == COVARIANCE_TYPE_APPROXIMATED
    assert c.position_covariance[0] == pytest.approx(1e-4)
    assert c.position_covariance[8] == pytest.approx(1.6e-3)


def test_no_fix_ignores_gst():
    nofix = parse_sentence('$GNGGA,101530.20,,,,,0,00,99.99,,,,,,*7C')
    c = navsat_from_gga(nofix, gst=parse_sentence(GST_FIXED))
    assert c.status == STATUS_NO_FIX and c.position_covariance_type == COVARIANCE_TYPE_UNKNOWN


# ------------------------------------------------------------------------ pairing

def test_pairing_uses_the_previous_epoch_of_the_same_quality():
    p = GstPairing(max_age_s=1.1)
    fixed, gst_fixed = parse_sentence(GGA_FIXED), parse_sentence(GST_FIXED)
    assert p.for_gga(fixed) is None              # nothing yet: the HDOP mapping
    p.add_gst(gst_fixed)                         # after the GGA of its epoch (quality 4)
    later = parse_sentence(GGA_NO_AGE)           # 0.4 s later, RTK fixed again
    assert p.for_gga(later) is gst_fixed
    c = navsat_from_gga(later, gst=gst_fixed)
    assert c.position_covariance[4] == pytest.approx(0.018 ** 2)


def test_pairing_refuses_the_other_fix_type():
    p = GstPairing(max_age_s=1.1)
    p.for_gga(parse_sentence(GGA_FIXED))
    p.add_gst(parse_sentence(GST_FIXED))
    flt = parse_sentence(GGA_FLOAT)               # the first float fix: not 0.018 m sigmas
    assert p.for_gga(flt) is None
    gst_float = parse_sentence(GST_FLOAT)
    p.add_gst(gst_float)
    assert p.for_gga(_gga_at(GGA_FLOAT, '101530.60')) is gst_float  # float after float
    assert p.for_gga(_gga_at(GGA_FIXED, '101530.80')) is None   # back to fixed: HDOP once


def _gga_at(sentence, hhmmss):
    """``sentence`` (a GGA) at another UTC time, framed again."""
    body = sentence[1:sentence.index('*')].split(',')
    body[1] = hhmmss
    return parse_sentence(framed(','.join(body)))


def test_pairing_same_epoch_gst_first():
    # a receiver sending the GST before the GGA of its epoch: the same UTC time pairs
    p = GstPairing(max_age_s=0.0)
    gst = parse_sentence(GST_FLOAT)
    p.add_gst(gst)
    assert p.for_gga(parse_sentence(GGA_FLOAT)) is gst
    assert p.for_gga(_gga_at(GGA_FLOAT, '101530.50')) is None  # 0.1 s > max_age_s 0


def test_pairing_age_limit_and_order():
    p = GstPairing(max_age_s=1.1)
    p.for_gga(parse_sentence(GGA_FIXED))
    p.add_gst(parse_sentence(GST_FIXED))                      # 10:15:30.20
    assert p.for_gga(_gga_at(GGA_FIXED, '101531.30')) is not None   # 1.1 s: still
    p.for_gga(parse_sentence(GGA_FIXED))
    p.add_gst(parse_sentence(GST_FIXED))
    assert p.for_gga(_gga_at(GGA_FIXED, '101531.40')) is None       # 1.2 s: too old
    p.for_gga(parse_sentence(GGA_FIXED))
    p.add_gst(parse_sentence(GST_FIXED))
    assert p.for_gga(_gga_at(GGA_FIXED, '101530.00')) is None       # GST after the GGA


def test_pairing_latest_gst_replaces_and_empty_falls_back():
    p = GstPairing(max_age_s=1.1)
    p.for_gga(parse_sentence(GGA_FIXED))
    p.add_gst(parse_sentence(GST_FIXED))
    gga = parse_sentence(GGA_NO_AGE)
    p.for_gga(gga)
    p.add_gst(parse_sentence(GST_EMPTY))            # the receiver stops estimating
    nxt = _gga_at(GGA_NO_AGE, '101530.80')
    c = navsat_from_gga(nxt, gst=p.for_gga(nxt))
    assert c.position_covariance_type == COVARIANCE_TYPE_APPROXIMATED


def test_pairing_across_midnight_and_without_time():
    assert utc_difference_s(0.1, 86399.9) == pytest.approx(0.2)
    assert utc_difference_s(86399.9, 0.1) == pytest.approx(-0.2)
    p = GstPairing(max_age_s=1.1)
    p.for_gga(_gga_at(GGA_FIXED, '235959.90'))
    gst = parse_sentence(framed('GNGST,235959.90,0.63,,,,0.018,0.016,0.035'))
    p.add_gst(gst)
    assert p.for_gga(_gga_at(GGA_FIXED, '000000.10')) is gst
    assert p.for_gga(_gga_at(GGA_FIXED, '')) is None                # GGA without time
    p.add_gst(parse_sentence(framed('GNGST,,0.63,,,,0.018,0.016,0.035')))
    assert p.for_gga(_gga_at(GGA_FIXED, '000000.30')) is None       # GST without time


def test_pairing_refuses_bad_max_age():
    for bad in (-0.1, math.nan, math.inf):
        with pytest.raises(ValueError):
            GstPairing(bad)


# ------------------------------------------------------------------------ GnssStatus

@pytest.mark.parametrize('quality, fix_type', [
    (0, navsat.FIX_NONE), (1, navsat.FIX_SINGLE), (2, navsat.FIX_DGPS),
    (3, navsat.FIX_SINGLE), (4, navsat.FIX_RTK_FIXED), (5, navsat.FIX_RTK_FLOAT),
    (6, navsat.FIX_DEAD_RECKONING), (7, navsat.FIX_OTHER), (8, navsat.FIX_OTHER),
    (9, navsat.FIX_OTHER), (42, navsat.FIX_OTHER)])
def test_fix_type_by_quality(quality, fix_type):
    body = GGA_FIXED[1:GGA_FIXED.index('*')].split(',')
    body[6] = str(quality)
    r = parse_sentence(framed(','.join(body)))
    assert isinstance(r, GgaFix)
    g = gnss_status_from_gga(r)
    assert (g.quality, g.fix_type) == (quality, fix_type)


def test_gnss_status_fields():
    fixed, flt = parse_sentence(GGA_FIXED), parse_sentence(GGA_FLOAT)
    assert gnss_status_from_gga(fixed) == (
        gnss_status_from_gga(fixed).__class__(4, 'rtk_fixed', 21, 0.5, 1.0))
    g = gnss_status_from_gga(flt)
    assert (g.fix_type, g.satellites, g.hdop, g.age_of_corrections_s) == ('rtk_float', 19,
                                                                          0.7, 1.2)
    # RTK fixed and float: one NavSatFix status, two fix types
    assert navsat_from_gga(fixed).status == navsat_from_gga(flt).status == STATUS_GBAS_FIX
    assert math.isnan(gnss_status_from_gga(parse_sentence(GGA_NO_AGE)).age_of_corrections_s)


def test_gnss_status_no_fix_and_limits():
    nofix = gnss_status_from_gga(parse_sentence(framed('GNGGA,101530.20,,,,,0,,,,,,,,')))
    assert (nofix.quality, nofix.fix_type, nofix.satellites) == (0, 'none', 0)
    assert math.isnan(nofix.hdop) and math.isnan(nofix.age_of_corrections_s)
    body = GGA_FIXED[1:GGA_FIXED.index('*')].split(',')
    body[7] = '1000'                                  # four digits pass the parser
    assert gnss_status_from_gga(parse_sentence(framed(','.join(body)))).satellites == UINT8_MAX


@pytest.mark.parametrize('age, words', [('-1.0', 'negative'), ('1.x', 'not a number')])
def test_bad_age_of_corrections_rejected(age, words):
    body = GGA_FIXED[1:GGA_FIXED.index('*')].split(',')
    body[13] = age
    r = parse_sentence(framed(','.join(body)))
    assert isinstance(r, Rejected) and 'age of corrections' in r.reason and words in r.reason

