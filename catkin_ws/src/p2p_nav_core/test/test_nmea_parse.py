"""Unit tests of p2p_nav_core.nmea.parse (strict NMEA parsing, line assembly, NavSatFix
mapping) with hand-checked sentences and round trips through the writers in nmea.py."""
import math

from hypothesis import given, settings, strategies as st
import pytest

from p2p_nav_core.nmea import write as nmea
from p2p_nav_core.nmea.parse import (COVARIANCE_TYPE_APPROXIMATED, COVARIANCE_TYPE_UNKNOWN,
                                     DEFAULT_EPE_BY_QUALITY, STATUS_FIX, STATUS_GBAS_FIX,
                                     STANDSTILL_MAX_SPEED_MPS, STATUS_NO_FIX,
                                     STATUS_SBAS_FIX, SERVICE_GPS, GgaFix,
                                     GroundVelocity, GstErrors, Ignored, LineAssembler, Rejected,
                                     gga_unix_time, navsat_from_gga, parse_sentence)

# Reach-style sentences (Emlid Reach streams $GN... talkers). Checksums written here as
# literals; parse_sentence accepting them checks them against the XOR of the body.
REACH_GGA_FIXED = ('$GNGGA,101530.20,5058.94697571,N,00346.67611880,E,4,21,0.5,14.215,M,'
                   '46.012,M,1.0,0000*60')
REACH_GGA_FLOAT = ('$GNGGA,101530.40,5058.94702210,N,00346.67633415,E,5,19,0.7,14.301,M,'
                   '46.012,M,1.2,0000*65')
REACH_RMC = '$GNRMC,101530.20,A,5058.94697571,N,00346.67611880,E,0.583,30.00,140818,,,R*56'
REACH_RMC_VOID = '$GNRMC,101530.20,V,,,,,,,140818,,,N*63'
REACH_GGA_NOFIX = '$GNGGA,101530.20,,,,,0,00,99.99,,,,,,*7C'
REACH_VTG = '$GNVTG,30.00,T,,M,10.000,N,18.520,K,R*0C'
GSV = '$GPGSV,3,1,11,03,03,111,00,04,15,270,00,06,01,010,00,13,06,292,00*74'

# 5058.94697571 N = 50 + 58.94697571/60 = 50.982449595266... deg
LAT_FIXED = 50.0 + 58.94697571 / 60.0
# 00346.67611880 E = 3 + 46.67611880/60 = 3.777935313333... deg
LON_FIXED = 3.0 + 46.67611880 / 60.0


def gga(body):
    return nmea.with_checksum(body).strip()


# ------------------------------------------------------------------------ checksums

def test_checksum_by_hand():
    # body 'AB,1': 'A' 0x41 ^ 'B' 0x42 = 0x03; ^ ',' 0x2C = 0x2F; ^ '1' 0x31 = 0x1E
    assert nmea.checksum('AB,1') == '1E'


def test_textbook_gga():
    # The classic NMEA reference example (checksum 47 as published).
    r = parse_sentence('$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47')
    assert isinstance(r, GgaFix)
    assert r.talker == 'GP'
    assert r.lat_deg == pytest.approx(48.0 + 7.038 / 60.0, abs=1e-12)   # 48.1173
    assert r.lon_deg == pytest.approx(11.0 + 31.0 / 60.0, abs=1e-12)    # 11.51666...
    assert r.quality == 1 and r.num_sats == 8 and r.hdop == pytest.approx(0.9)
    assert r.utc_s == pytest.approx(12 * 3600 + 35 * 60 + 19)           # 45319 s
    assert r.alt_msl_m == pytest.approx(545.4)
    assert r.alt_ellipsoid_m == pytest.approx(545.4 + 46.9)


def test_lower_case_checksum_accepted():
    # *7C and *7c are the same checksum
    assert isinstance(parse_sentence(REACH_GGA_NOFIX.replace('*7C', '*7c')), GgaFix)
    assert isinstance(parse_sentence(REACH_VTG.replace('*0C', '*0c')), GroundVelocity)


def test_bytes_and_crlf_accepted():
    r = parse_sentence((REACH_GGA_FIXED + '\r\n').encode('ascii'))
    assert isinstance(r, GgaFix) and r.lat_deg == pytest.approx(LAT_FIXED, abs=1e-12)


# ------------------------------------------------------------------ Reach GGA / RMC / VTG

def test_reach_rtk_fixed_and_float():
    fixed, flt = parse_sentence(REACH_GGA_FIXED), parse_sentence(REACH_GGA_FLOAT)
    assert fixed.quality == 4 and flt.quality == 5
    assert fixed.lat_deg == pytest.approx(LAT_FIXED, abs=1e-12)
    assert fixed.lon_deg == pytest.approx(LON_FIXED, abs=1e-12)
    assert fixed.utc_s == pytest.approx(10 * 3600 + 15 * 60 + 30.2)
    assert fixed.num_sats == 21 and fixed.hdop == 0.5
    nf, nl = navsat_from_gga(fixed), navsat_from_gga(flt)
    # nmea_navsat_driver: both RTK qualities are STATUS_GBAS_FIX ...
    assert nf.status == nl.status == STATUS_GBAS_FIX
    assert nf.service == SERVICE_GPS
    assert nf.position_covariance_type == COVARIANCE_TYPE_APPROXIMATED
    # ... and differ in covariance: epe 0.02 m (fixed) vs 4 m (float).
    # fixed: (hdop*epe)^2 = (0.5*0.02)^2 = 1e-4; alt (2*hdop*2*epe)^2 = (0.04)^2 = 1.6e-3
    assert nf.position_covariance[0] == pytest.approx(1e-4)
    assert nf.position_covariance[4] == pytest.approx(1e-4)
    assert nf.position_covariance[8] == pytest.approx(1.6e-3)
    # float: (0.7*4)^2 = 7.84; alt (2*0.7*8)^2 = 11.2^2 = 125.44
    assert nl.position_covariance[0] == pytest.approx(7.84)
    assert nl.position_covariance[8] == pytest.approx(125.44)
    assert [nf.position_covariance[i] for i in (1, 2, 3, 5, 6, 7)] == [0.0] * 6
    # altitude above the ellipsoid = MSL + geoid separation, as nmea_navsat_driver
    assert nf.altitude == pytest.approx(14.215 + 46.012)
    assert nf.latitude == fixed.lat_deg and nf.longitude == fixed.lon_deg


@pytest.mark.parametrize('quality, status', [
    (1, STATUS_FIX), (2, STATUS_SBAS_FIX), (4, STATUS_GBAS_FIX), (5, STATUS_GBAS_FIX),
    (9, STATUS_GBAS_FIX)])
def test_status_mapping(quality, status):
    r = parse_sentence(gga(f'GNGGA,101530.20,5058.94697571,N,00346.67611880,E,{quality},'
                           '12,1.0,14.2,M,46.0,M,,'))
    c = navsat_from_gga(r)
    assert c.status == status
    epe = DEFAULT_EPE_BY_QUALITY[quality]
    assert c.position_covariance[0] == pytest.approx(epe ** 2)       # hdop 1
    assert c.position_covariance[8] == pytest.approx((4 * epe) ** 2)


@pytest.mark.parametrize('sentence', [
    REACH_GGA_NOFIX,
    # quality 0 although position fields are filled: still no position
    gga('GNGGA,101530.20,5058.94697571,N,00346.67611880,E,0,05,2.0,14.2,M,46.0,M,,'),
    # quality 6 (dead reckoning): nmea_navsat_driver maps unknown qualities to NO_FIX
    gga('GNGGA,101530.20,5058.94697571,N,00346.67611880,E,6,05,2.0,14.2,M,46.0,M,,'),
])
def test_no_fix_is_nan(sentence):
    r = parse_sentence(sentence)
    assert isinstance(r, GgaFix) and not r.has_fix
    c = navsat_from_gga(r)
    assert c.status == STATUS_NO_FIX
    assert math.isnan(c.latitude) and math.isnan(c.longitude) and math.isnan(c.altitude)
    assert c.position_covariance_type == COVARIANCE_TYPE_UNKNOWN


def test_epe_override():
    c = navsat_from_gga(parse_sentence(REACH_GGA_FIXED), {4: 0.01})
    assert c.position_covariance[0] == pytest.approx((0.5 * 0.01) ** 2)


def test_rmc_velocity_by_hand():
    r = parse_sentence(REACH_RMC)
    assert isinstance(r, GroundVelocity) and r.sentence == 'RMC'
    # 0.583 kn = 0.583 * 1852 / 3600 = 0.299921 m/s; course 30 deg (clockwise from north)
    s = 0.583 * 1852.0 / 3600.0
    assert r.speed_mps == pytest.approx(0.2999211, abs=1e-7)
    assert r.east_mps == pytest.approx(s * 0.5, abs=1e-9)            # sin 30 = 0.5
    assert r.north_mps == pytest.approx(s * math.sqrt(3) / 2, abs=1e-9)
    assert r.date == (2018, 8, 14)
    assert r.utc_s == pytest.approx(36930.2)


def test_vtg_velocity_by_hand():
    r = parse_sentence(REACH_VTG)
    # 10 kn = 5.144444 m/s; course 30 deg: east 2.572222, north 4.455220
    assert r.sentence == 'VTG'
    assert r.east_mps == pytest.approx(2.572222, abs=1e-6)
    assert r.north_mps == pytest.approx(4.455220, abs=1e-6)


def test_vtg_kmph_fallback_and_standstill():
    r = parse_sentence(gga('GNVTG,,T,,M,,N,3.600,K,A'))   # no course, 1 m/s: rejected
    assert isinstance(r, Rejected) and 'course' in r.reason
    r = parse_sentence(gga('GNVTG,270.0,T,,M,,N,3.600,K,A'))  # 1 m/s due west
    assert r.east_mps == pytest.approx(-1.0) and r.north_mps == pytest.approx(0.0, abs=1e-12)
    r = parse_sentence(gga('GNVTG,,T,,M,0.000,N,0.000,K,A'))  # standing still
    assert (r.east_mps, r.north_mps) == (0.0, 0.0)


# Standing still: real receiver lines with an empty course and a few hundredths of a knot.
# u-blox ZED-F9P/F9R RMC (NMEA 4.1: mode R, then the navigational status V), 0.011 kn
STANDSTILL_RMC_41 = '$GNRMC,092542.00,A,4846.4008666,N,00854.7249096,E,0.011,,200420,,,R,V*01'
# VTG of the same receivers: 0.025 kn, 0.045 km/h, no course
STANDSTILL_VTG = '$GNVTG,,T,,M,0.025,N,0.045,K,A*3B'


def _xor(body):
    x = 0
    for c in body:
        x ^= ord(c)
    return x


@pytest.mark.parametrize('line', [STANDSTILL_RMC_41, STANDSTILL_VTG])
def test_standstill_lines_are_real(line):
    # the checksums are the receivers' own, checked here by hand (not by the writer)
    body, cs = line[1:].split('*')
    assert _xor(body) == int(cs, 16)


def test_standstill_rmc_nmea41_is_zero_velocity():
    r = parse_sentence(STANDSTILL_RMC_41)
    assert isinstance(r, GroundVelocity), r
    assert r.standstill and r.sentence == 'RMC' and r.talker == 'GN'
    assert (r.speed_mps, r.course_deg, r.east_mps, r.north_mps) == (0.0, 0.0, 0.0, 0.0)
    assert r.date == (2020, 4, 20) and r.utc_s == pytest.approx(9 * 3600 + 25 * 60 + 42)
    # 0.011 kn = 0.0057 m/s: well inside the bound
    assert 0.011 / nmea.KNOTS_PER_MPS < STANDSTILL_MAX_SPEED_MPS


def test_standstill_rmc_without_navstatus_and_nmea23():
    # the same line as NMEA 2.3 (no navigational status) and as NMEA 2.0 (no mode either)
    body = STANDSTILL_RMC_41[1:].split('*')[0]
    for b in (body[:-2], body[:-4]):
        r = parse_sentence(gga(b))
        assert isinstance(r, GroundVelocity) and r.standstill, (b, r)
        assert (r.east_mps, r.north_mps) == (0.0, 0.0)


def test_nmea41_navstatus_does_not_decide_validity():
    # a moving NMEA 4.1 RMC: the V in the navigational status ("not provided") is no no-fix
    r = parse_sentence(gga('GNRMC,092542.00,A,4846.4008666,N,00854.7249096,E,0.583,30.00,'
                           '200420,,,R,V'))
    assert isinstance(r, GroundVelocity) and not r.standstill
    assert r.east_mps == pytest.approx(0.583 / nmea.KNOTS_PER_MPS * 0.5, abs=1e-9)
    # the mode still decides: mode N is a no-fix report, whatever follows
    r = parse_sentence(gga('GNRMC,092542.00,A,4846.4008666,N,00854.7249096,E,0.011,,'
                           '200420,,,N,V'))
    assert isinstance(r, Rejected) and r.no_fix


def test_standstill_vtg_is_zero_velocity():
    r = parse_sentence(STANDSTILL_VTG)
    assert isinstance(r, GroundVelocity) and r.standstill and r.sentence == 'VTG'
    assert (r.speed_mps, r.course_deg, r.east_mps, r.north_mps) == (0.0, 0.0, 0.0, 0.0)


def test_standstill_vtg_with_only_kmph():
    r = parse_sentence(gga('GNVTG,,T,,M,,N,0.045,K,A'))     # 0.0125 m/s
    assert isinstance(r, GroundVelocity) and r.standstill
    assert (r.east_mps, r.north_mps) == (0.0, 0.0)


@pytest.mark.parametrize('body', [
    'GNRMC,092542.00,A,4846.4008666,N,00854.7249096,E,2.000,,200420,,,R,V',   # 2 kn, 4.1
    'GNRMC,092542.00,A,4846.4008666,N,00854.7249096,E,2.000,,200420,,,R',     # 2 kn, 2.3
    'GNVTG,,T,,M,2.000,N,3.704,K,A',                                            # 2 kn
    'GNVTG,,T,,M,,N,0.200,K,A',                   # 0.056 m/s: just above the bound
])
def test_empty_course_while_moving_is_rejected(body):
    r = parse_sentence(gga(body))
    assert isinstance(r, Rejected) and not r.no_fix, r
    assert 'empty course with non-zero speed' in r.reason


def test_standstill_bound_is_inclusive():
    kn = STANDSTILL_MAX_SPEED_MPS * nmea.KNOTS_PER_MPS              # 0.0972 kn
    at = parse_sentence(gga(f'GNVTG,,T,,M,{kn - 0.0005:.4f},N,,K,A'))
    assert isinstance(at, GroundVelocity) and at.standstill
    above = parse_sentence(gga(f'GNVTG,,T,,M,{kn + 0.0005:.4f},N,,K,A'))
    assert isinstance(above, Rejected)
    # with a course, a slow speed is a velocity like any other (not a standstill)
    slow = parse_sentence(gga('GNVTG,90.0,T,,M,0.011,N,,K,A'))
    assert not slow.standstill and slow.east_mps == pytest.approx(0.011 / nmea.KNOTS_PER_MPS)


def test_other_sentences_ignored_but_checked():
    assert parse_sentence(GSV) == Ignored('GPGSV')
    assert isinstance(parse_sentence(GSV[:-2] + '75'), Rejected)
    assert parse_sentence(gga('PUBX,00,101530.20')) == Ignored('PUBX')
    # proprietary ($P + manufacturer), even when the name ends like a standard sentence:
    # Garmin's sensor configuration sentence PGRMC is not an RMC
    assert parse_sentence(gga('PGRMC,A,218.8,100,6378137.000,298.257223563,0.0,0.0,0.0,A,3,'
                              '1,1,4,30')) == Ignored('PGRMC')
    assert isinstance(parse_sentence(gga('PGRMC,A')[:-2] + '00'), Rejected)  # still checked


# --------------------------------------------------------------------- corrupted lines

GOOD_FIELDS = ('GNGGA,101530.20,5058.94697571,N,00346.67611880,E,4,21,0.5,14.215,M,'
               '46.012,M,1.0,0000')


@pytest.mark.parametrize('line, why', [
    (REACH_GGA_FIXED[:-3], 'missing checksum'),
    (REACH_GGA_FIXED[:-2] + '61', 'bad checksum'),
    (REACH_GGA_FIXED[:-1], 'malformed'),                       # one hex digit
    (REACH_GGA_FIXED[:40], 'missing checksum'),                # cut mid-sentence
    (gga(GOOD_FIELDS[:40]), 'truncated'),                      # cut, checksum recomputed
    ('$GNGGA,101530.20,,N,00346.67611880,E,4,21,0.5,14.215,M,46.012,M,1.0,0000*40',
     'empty latitude'),
    ('$GNGGA,101530.20,5058.94697571,N,,E,4,21,0.5,14.215,M,46.012,M,1.0,0000*78',
     'empty longitude'),
    (gga(GOOD_FIELDS.replace('5058.94697571,N', '9158.94697571,N')), 'out of range'),
    (gga(GOOD_FIELDS.replace('5058.94697571,N', '5078.94697571,N')), 'minutes'),
    (gga(GOOD_FIELDS.replace('00346.67611880,E', '18146.67611880,E')), 'out of range'),
    (gga(GOOD_FIELDS.replace(',N,', ',X,')), 'hemisphere'),
    (gga(GOOD_FIELDS.replace('5058.94697571', '5058.9469757A')), 'degrees-minutes'),
    (gga(GOOD_FIELDS.replace('5058.94697571', '5058.' + '1' * 30)), 'field longer'),
    (gga(GOOD_FIELDS.replace(',0.5,', ',nan,')), 'HDOP'),
    (gga(GOOD_FIELDS.replace(',0.5,', ',,')), 'HDOP'),
    (gga(GOOD_FIELDS.replace(',0.5,', ',0.0,')), 'HDOP'),
    (gga(GOOD_FIELDS.replace(',14.215,', ',1_4.2,')), 'altitude'),
    (gga(GOOD_FIELDS.replace(',14.215,', ',1e30,')), 'altitude'),
    (gga(GOOD_FIELDS.replace(',4,21,', ',x,21,')), 'quality'),
    (gga(GOOD_FIELDS.replace('101530.20', '256199.00')), 'UTC time'),
    (gga(GOOD_FIELDS)[1:], 'does not start with $'),
    (REACH_GGA_FIXED + REACH_RMC, 'malformed'),                # two sentences glued
    (REACH_RMC_VOID, 'status'),
    (gga('GNRMC,101530.20,A,5058.94697571,N,00346.67611880,E,0.583,30.00,140818,,,N'),
     'mode N'),
    (gga('GNRMC,101530.20,A,,,,,0.583,30.00,140818,,,A'), 'empty latitude'),
    (gga('GNRMC,101530.20,A,5058.9,N,00346.6,E,-1.0,30.00,140818,,,A'), 'speed'),
    (gga('GNRMC,101530.20,A,5058.9,N,00346.6,E,1.0,400.0,140818,,,A'), 'course'),
    (gga('GNVTG,30.00,T,,M,10.000,N,18.520,K,N'), 'mode N'),
    (gga('GNVTG,30.00,T,,M'), 'truncated'),
    ('$GNGGA,1015\u00e930.20*00', 'non-ASCII'),
    (b'$GNGGA,1015\xff30.20*00', 'non-ASCII'),
    (b'\x00\x01\x02', 'non-ASCII'),
    ('', 'empty'),
    ('hello world', 'does not start'),
    ('$$$$*00', 'malformed'),
    ('$$$$', 'missing checksum'),
    (gga('GNGGA'), 'address'),
    ('$' + 'A' * 10000 + '*00', 'longer than'),
    (b'$' + b'A' * 10000, 'longer than'),
    (None, 'not text'),
])
def test_corrupted_lines_rejected(line, why):
    r = parse_sentence(line)
    assert isinstance(r, Rejected), r
    assert why.lower() in r.reason.lower(), r.reason
    assert not r
    # only a well-formed "no valid fix" report (RMC status V, mode N) is flagged no_fix
    assert r.no_fix == (why in ('status', 'mode N')), r


def test_no_fix_report_with_a_defect_is_not_no_fix():
    body, cs = REACH_RMC_VOID.rsplit('*', 1)
    assert parse_sentence(REACH_RMC_VOID).no_fix
    assert not parse_sentence(f'{body}*{int(cs, 16) ^ 1:02X}').no_fix     # bad checksum
    assert not parse_sentence(body).no_fix                                 # no checksum


@settings(max_examples=400, deadline=None)
@given(st.one_of(st.text(max_size=120), st.binary(max_size=120),
                 st.text(alphabet='$GNAVTRMC,.*0123456789ABCDEFNSEW-\r\n', max_size=120)))
def test_never_raises(junk):
    r = parse_sentence(junk)
    assert isinstance(r, (GgaFix, GroundVelocity, GstErrors, Ignored, Rejected))


@settings(max_examples=300, deadline=None)
@given(st.integers(min_value=0, max_value=len(REACH_GGA_FIXED) - 1),
       st.characters(min_codepoint=32, max_codepoint=126))
def test_any_single_character_change_is_rejected_or_identical(pos, ch):
    line = REACH_GGA_FIXED[:pos] + ch + REACH_GGA_FIXED[pos + 1:]
    r = parse_sentence(line)
    if line == REACH_GGA_FIXED:
        return  # the same character was drawn
    # A one-character change can never pass the XOR checksum unchanged, except in the
    # checksum itself being changed to a still-wrong value: always rejected.
    assert isinstance(r, Rejected), (line, r)


# -------------------------------------------------------------- writer -> parser round trip

@settings(max_examples=300, deadline=None)
@given(lat=st.floats(-89.999, 89.999), lon=st.floats(-179.999, 179.999),
       quality=st.sampled_from([1, 2, 4, 5, 9]), hdop=st.floats(0.1, 20.0),
       stamp=st.floats(0.0, 4.0e9))
def test_gga_round_trip(lat, lon, quality, hdop, stamp):
    line = nmea.format_gga(stamp, lat, lon, quality=quality, hdop=hdop)
    r = parse_sentence(line)
    fields = line.split(',')
    if float(fields[2]) == 0.0 and float(fields[4]) == 0.0:   # written as (0, 0): |lat|,
        # |lon| under 5e-9 minutes (8 decimals); a receiver's "no position"
        assert isinstance(r, Rejected) and '(0, 0)' in r.reason, (line, r)
        return
    assert isinstance(r, GgaFix), r
    assert r.lat_deg == pytest.approx(lat, abs=1e-9)
    assert r.lon_deg == pytest.approx(lon, abs=1e-9)
    assert r.quality == quality
    assert r.hdop == pytest.approx(round(hdop, 1), abs=1e-9)
    assert r.utc_s == pytest.approx(stamp % 86400.0, abs=0.011)


@settings(max_examples=300, deadline=None)
@given(speed=st.floats(0.0, 20.0), course=st.floats(0.0, 359.99),
       sentence=st.sampled_from(['RMC', 'VTG']))
def test_velocity_round_trip(speed, course, sentence):
    if sentence == 'RMC':
        line = nmea.format_rmc(1534241730.2, 50.98, 3.77, speed, course)
    else:
        line = nmea.format_vtg(speed, course)
    r = parse_sentence(line)
    assert isinstance(r, GroundVelocity), r
    c = math.radians(course)
    # writer precision: speed 0.0005 kn = 0.26 mm/s, course 0.005 deg = speed * 8.7e-5
    tol = 3e-4 + speed * 1e-4
    assert r.east_mps == pytest.approx(speed * math.sin(c), abs=tol)
    assert r.north_mps == pytest.approx(speed * math.cos(c), abs=tol)


def test_writer_minutes_never_sixty():
    # 50.9999999999 deg: minutes 59.999999994 must not print as '60.00000000'
    r = parse_sentence(nmea.format_gga(0.0, 50.9999999999, -0.9999999999))
    assert r.lat_deg == pytest.approx(50.9999999999, abs=1e-9)
    assert r.lon_deg == pytest.approx(-0.9999999999, abs=1e-9)


def test_no_fix_writer_round_trip():
    r = parse_sentence(nmea.format_gga(0.0, None, None, quality=0))
    assert isinstance(r, GgaFix) and r.quality == 0 and math.isnan(r.lat_deg)


# --------------------------------------------------------------------------- LineAssembler

def test_assembler_whole_and_split():
    a = LineAssembler()
    assert a.feed(b'$GNGGA,1*00\r\n$GNRMC') == [b'$GNGGA,1*00']
    assert a.feed(b',2*00\r') == [b'$GNRMC,2*00']
    assert a.feed(b'\n\n\r\n') == []
    assert a.feed(b'abc') == []
    a.reset()
    assert a.feed(b'def\n') == [b'def']


def test_assembler_bounded():
    a = LineAssembler(max_line_bytes=100)
    for _ in range(1000):
        assert a.feed(b'x' * 1000) == []
        assert len(a._buf) <= 100
    # the junk line is dropped whole, the next complete line comes out
    assert a.feed(b'yyy\n$GNGGA,ok*00\n') == [b'$GNGGA,ok*00']
    assert a.overflows == 1
    # a line of exactly the limit is kept, one byte more is dropped
    assert a.feed(b'a' * 100 + b'\n' + b'b' * 101 + b'\n') == [b'a' * 100]
    assert a.overflows == 2


_LINE_POOL = [nmea.format_gga(1534241730.0 + i * 0.1, 50.98 + i * 1e-6, 3.77, quality=q)
              .strip().encode() for i, q in enumerate([4, 5, 1, 0])] + \
             [nmea.format_rmc(1534241730.0, 50.98, 3.77, 0.3, 10.0).strip().encode(),
              REACH_GGA_FIXED[:33].encode(), b'\xff\xfe junk', b'x' * 150]


@settings(max_examples=300, deadline=None)
@given(lines=st.lists(st.sampled_from(_LINE_POOL), max_size=25),
       terms=st.lists(st.sampled_from([b'\r\n', b'\n', b'\r', b'\r\n\r\n']), min_size=1),
       cuts=st.lists(st.integers(min_value=0, max_value=5000), max_size=40),
       trailing=st.sampled_from([b'', b'$GNGGA,partial']))
def test_chunking_gives_the_same_sentences(lines, terms, cuts, trailing):
    stream = b''.join(line + terms[i % len(terms)] for i, line in enumerate(lines)) + trailing
    whole = LineAssembler(max_line_bytes=120)
    expected = whole.feed(stream)
    # what the lines are: every line up to the limit, in order, terminators removed
    assert expected == [line for line in lines if len(line) <= 120]
    pieces, last = [], 0
    for c in sorted(set(min(c, len(stream)) for c in cuts)):
        pieces.append(stream[last:c])
        last = c
    pieces.append(stream[last:])
    chunked = LineAssembler(max_line_bytes=120)
    got = []
    for p in pieces:
        got.extend(chunked.feed(p))
    assert got == expected
    assert chunked.overflows == whole.overflows
    assert [type(parse_sentence(x)) for x in got] == [type(parse_sentence(x)) for x in expected]


# ------------------------------------------------------------------------- GGA UNIX time

def test_gga_unix_time():
    ref = 1534241730.0            # 2018-08-14 10:15:30 UTC
    assert gga_unix_time(36930.2, ref + 0.05) == pytest.approx(ref + 0.2)
    midnight = 1534204800.0        # 2018-08-14 00:00:00 UTC
    # fix at 23:59:55 of the previous day, received 10 s after midnight
    assert gga_unix_time(86395.0, midnight + 10.0) == pytest.approx(midnight - 5.0)
    # fix at 00:00:02 received at 23:59:59.5 (receiver clock ahead)
    assert gga_unix_time(2.0, midnight - 0.5) == pytest.approx(midnight + 2.0)
    assert gga_unix_time(None, ref) is None
