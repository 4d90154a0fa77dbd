#!/usr/bin/env python3
"""rostest: reach_rs_driver fed a Reach-style NMEA stream over a loopback TCP socket.

The test runs the NMEA server itself: it binds 127.0.0.1 port 0 (a free port chosen by the
kernel), then starts the driver with `rosrun reach_rs_driver reach_rs_driver _port:=N`.
It streams GGA + RMC at 10 Hz with a changing position, cut into random chunks, with
corrupted lines in between, and checks:
  * exactly the expected fixes (lat/lon within ~lat_lon_tol_deg) and velocities (within
    ~vel_tol_mps) arrive, in order; no corrupted line produces a fix or a velocity;
  * quality 0 gives STATUS_NO_FIX with NaN; RTK fixed and float differ in covariance;
  * a no-fix stream (GGA quality 0 + RMC status V, what a receiver sends without a fix)
    gives no warning, while a corrupted line does; nor does a receiver standing still
    (a u-blox RMC with an empty course and 0.011 kn), which gives a zero vel;
  * time_reference carries the GGA's UTC time;
  * gnss_status comes with every fix (same header) and tells RTK fixed from float (the
    quality, satellites, HDOP and age of corrections as sent), while both fixes are
    GBAS_FIX; with GST the covariance is DIAGONAL_KNOWN with the GST sigmas squared (from
    the second epoch of a fix type on, while the last GST is at most ~gst_max_age_s old),
    without it the HDOP mapping;
  * the driver reconnects after the server closes the connection, after a silent link,
    and after the server goes away and comes back on the same port;
  * a server that hangs (silent link) and then restarts: the silence is noticed within
    ~silent_notice_max_s and fixes are back within ~resume_max_s of the server's return;
  * it exits cleanly on SIGINT and closes the socket.
Expected values and tolerances are <param>s in nmea_stream.test.
"""
import math
import random
import signal
import socket
import subprocess
import threading
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import TwistStamped
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import NavSatFix, NavSatStatus, TimeReference

from p2p_nav_core.nmea import navsat, write as nmea
from reach_rs_driver.msg import GnssStatus

PKG = 'reach_rs_driver'
DRIVER_NAME = 'reach_rs_driver_under_test'
WARN_PERIOD_S = 5.0                       # the driver's warning throttle (reach_rs_driver.node)
LAT0, LON0 = 50.98244959, 3.77793531      # the authors' field in Belgium
STEP_DEG = 1e-6                           # per epoch: 10x the position tolerance
HDOP = 0.6
# A u-blox ZED-F9P/F9R standing still (real lines): empty course, 0.011 kn / 0.025 kn
STANDSTILL_RMC_41 = '$GNRMC,092542.00,A,4846.4008666,N,00854.7249096,E,0.011,,200420,,,R,V*01\r\n'
STANDSTILL_VTG = '$GNVTG,,T,,M,0.025,N,0.045,K,A*3B\r\n'


class Server:
    """A loopback NMEA server the test drives by hand."""

    def __init__(self, port=0):
        self.listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.listener.bind(('127.0.0.1', port))
        self.listener.listen(4)
        self.port = self.listener.getsockname()[1]
        self.conn = None
        self.last_sent_at = None    # monotonic time of the last byte sent
        # While `keepalive` is set, a valid sentence the driver ignores (GSV) goes out
        # every 0.2 s, so the link is never silent between the steps of the test.
        self.keepalive = threading.Event()
        self._send_lock = threading.Lock()
        self._closed = threading.Event()
        threading.Thread(target=self._keepalive_loop, daemon=True).start()

    def _keepalive_loop(self):
        gsv = nmea.with_checksum('GPGSV,1,1,01,03,03,111,00').encode('ascii')
        while not self._closed.wait(0.2):
            if self.keepalive.is_set():
                with self._send_lock:
                    if self.conn is not None and self.keepalive.is_set():
                        try:
                            self.conn.sendall(gsv)
                            self.last_sent_at = time.monotonic()
                        except OSError:
                            pass

    def accept(self, timeout_s):
        self.listener.settimeout(timeout_s)
        conn, _ = self.listener.accept()
        conn.settimeout(5.0)
        with self._send_lock:
            self.conn = conn
        self.keepalive.set()
        return conn

    def send(self, data, rng):
        """Send ``data`` cut into random chunks (1..60 bytes), so sentences are split
        across TCP segments. Holds the send lock throughout: no keepalive in between."""
        i = 0
        with self._send_lock:
            while i < len(data):
                n = rng.randint(1, 60)
                self.conn.sendall(data[i:i + n])
                self.last_sent_at = time.monotonic()
                i += n
                if rng.random() < 0.3:
                    time.sleep(0.001)

    def close_conn(self):
        self.keepalive.clear()
        with self._send_lock:
            conn, self.conn = self.conn, None
        if conn is not None:
            try:
                conn.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            conn.close()

    def close(self):
        self._closed.set()
        self.close_conn()
        self.listener.close()


def corrupt(line):
    """Flip the checksum of a sentence (keeping it valid hex)."""
    body, cs = line.strip().rsplit('*', 1)
    return f'{body}*{(int(cs, 16) ^ 0x5A):02X}\r\n'


def gga_fields(stamp, lat, lon, quality=4):
    return nmea.format_gga(stamp, lat, lon, quality=quality, hdop=HDOP).strip()[1:-3]


class Stream:
    """Builds epochs and remembers what the driver must publish."""

    def __init__(self):
        self.k = 0
        self.expected_fixes = []   # (lat, lon, quality) ; NaN lat/lon for no fix
        self.expected_vels = []    # (east, north)
        self.expected_utc = []     # UNIX stamps written into the GGAs

    def epoch(self, quality=4, corrupted=()):
        k = self.k
        self.k += 1
        stamp = round(time.time(), 2)
        lat, lon = LAT0 + STEP_DEG * k, LON0 + 0.5 * STEP_DEG * k
        out = nmea.format_gga(stamp, lat, lon, quality=quality, hdop=HDOP)
        self.expected_utc.append(stamp)
        if quality == 0:
            self.expected_fixes.append((math.nan, math.nan, 0))
            out += nmea.format_rmc(stamp, None, None, 0.0, 0.0, valid=False)
        else:
            self.expected_fixes.append((lat, lon, quality))
            speed, course = 0.3 + 0.01 * k, (12.0 * k) % 360.0
            out += nmea.format_rmc(stamp, lat, lon, speed, course,
                                   mode='R' if quality == 4 else 'F')
            c = math.radians(course)
            self.expected_vels.append((speed * math.sin(c), speed * math.cos(c)))
        return out.encode('ascii') + b''.join(bad.encode('latin-1') for bad in corrupted)


def corrupted_lines(stamp):
    """Every kind of bad line, each carrying a position (lat 10..19 deg) or a speed
    (9 m/s) that must never show up on fix or vel."""
    bad_gga = nmea.format_gga(stamp, 10.0, 1.0, quality=4)
    trunc_body = gga_fields(stamp, 11.0, 1.0)
    empty_lat = gga_fields(stamp, 12.0, 1.0).split(',')
    empty_lat[2] = ''
    empty_lon = gga_fields(stamp, 13.0, 1.0).split(',')
    empty_lon[4] = ''
    out_of_range = gga_fields(stamp, 14.0, 1.0).replace('1400.', '9400.')
    return [
        corrupt(bad_gga),                                            # bad checksum
        nmea.format_gga(stamp, 15.0, 1.0).rsplit('*', 1)[0] + '\r\n',  # no checksum
        nmea.format_gga(stamp, 16.0, 1.0)[:40] + '\r\n',              # truncated
        nmea.with_checksum(trunc_body[:45]),                         # truncated, checksum ok
        nmea.with_checksum(','.join(empty_lat)),                     # empty latitude
        nmea.with_checksum(','.join(empty_lon)),                     # empty longitude
        nmea.with_checksum(out_of_range),                            # latitude 94 deg
        corrupt(nmea.format_rmc(stamp, 17.0, 1.0, 9.0, 90.0)),       # RMC bad checksum
        nmea.format_rmc(stamp, 18.0, 1.0, 9.0, 90.0).replace('*', '#'),
        '$GNGGA,\xe9\xe8junk\r\n',                                   # non-ASCII
        'x' * 3000 + '\r\n',                                         # over-long junk
        '\r\n\r\n',
    ]


class TestNmeaStream(unittest.TestCase):
    server = None
    driver = None

    @classmethod
    def setUpClass(cls):
        rospy.init_node('rt_nmea_stream')
        cls.p = {k: rospy.get_param('~' + k) for k in (
            'lat_lon_tol_deg', 'vel_tol_mps', 'epochs', 'frame_id', 'epe_quality4',
            'epe_quality5', 'read_timeout_s', 'reconnect_max_backoff_s', 'wait_s',
            'silent_notice_max_s', 'resume_max_s', 'gst_max_age_s')}
        cls.lock = threading.Lock()
        cls.fixes, cls.vels, cls.refs, cls.warnings, cls.statuses = [], [], [], [], []
        cls.rosout = rospy.Subscriber('/rosout', Log, cls._on_log)
        cls.subs = [
            rospy.Subscriber('fix', NavSatFix, cls._store(cls.fixes)),
            rospy.Subscriber('vel', TwistStamped, cls._store(cls.vels)),
            rospy.Subscriber('time_reference', TimeReference, cls._store(cls.refs)),
            rospy.Subscriber('gnss_status', GnssStatus, cls._store(cls.statuses))]
        cls.server = Server()
        cls.driver = subprocess.Popen([
            'rosrun', PKG, 'reach_rs_driver', f'__name:={DRIVER_NAME}',
            '_host:=127.0.0.1', f'_port:={cls.server.port}',
            f'_frame_id:={cls.p["frame_id"]}',
            f'_read_timeout_s:={cls.p["read_timeout_s"]}',
            f'_reconnect_max_backoff_s:={cls.p["reconnect_max_backoff_s"]}',
            f'_epe_quality4:={cls.p["epe_quality4"]}',
            f'_epe_quality5:={cls.p["epe_quality5"]}',
            f'_gst_max_age_s:={cls.p["gst_max_age_s"]}'])
        cls.rng = random.Random(20180814)
        cls.stream = Stream()
        # accept at once: from here on the keepalive keeps the link from going silent
        cls.server.accept(cls.p['wait_s'])

    @classmethod
    def tearDownClass(cls):
        if cls.driver is not None and cls.driver.poll() is None:
            cls.driver.send_signal(signal.SIGINT)
            try:
                cls.driver.wait(10)
            except subprocess.TimeoutExpired:
                cls.driver.kill()
        if cls.server is not None:
            cls.server.close()

    @classmethod
    def _store(cls, into):
        def cb(msg):
            with cls.lock:
                into.append(msg)
        return cb

    @classmethod
    def _on_log(cls, msg):
        if msg.name.strip('/') == DRIVER_NAME and msg.level >= Log.WARN:
            with cls.lock:
                cls.warnings.append(msg.msg)

    def wait_for(self, pred, what):
        deadline = time.monotonic() + self.p['wait_s']
        while time.monotonic() < deadline:
            if pred():
                return
            time.sleep(0.05)
        self.fail(f'timed out waiting for {what}')

    def stream_epochs(self, n, quality_of=lambda i: 4, bad_at=()):
        for i in range(n):
            corrupted = corrupted_lines(time.time()) if i in bad_at else ()
            self.server.send(self.stream.epoch(quality_of(i), corrupted), self.rng)
            time.sleep(0.1)   # 10 Hz

    def check_all_arrived(self):
        n_fix, n_vel = len(self.stream.expected_fixes), len(self.stream.expected_vels)
        self.wait_for(lambda: len(self.fixes) >= n_fix and len(self.vels) >= n_vel,
                      f'{n_fix} fixes and {n_vel} velocities')
        time.sleep(0.5)   # anything extra (a corrupted line let through) would show now
        with self.lock:
            fixes, vels = list(self.fixes), list(self.vels)
        self.assertEqual(len(fixes), n_fix, 'fix count (a corrupted line published?)')
        self.assertEqual(len(vels), n_vel, 'vel count (a corrupted line published?)')
        self.wait_for(lambda: len(self.statuses) >= n_fix, f'{n_fix} gnss_status')
        with self.lock:
            statuses = list(self.statuses)
        self.assertEqual(len(statuses), n_fix, 'one gnss_status per GGA')
        for i, (st, msg, (_, _, quality)) in enumerate(zip(statuses, fixes,
                                                           self.stream.expected_fixes)):
            self.assertEqual(st.header, msg.header, i)
            self.assertEqual((st.quality, st.fix_type), (quality, {
                0: GnssStatus.FIX_NONE, 4: GnssStatus.FIX_RTK_FIXED,
                5: GnssStatus.FIX_RTK_FLOAT}[quality]), i)
        tol = self.p['lat_lon_tol_deg']
        for i, (msg, (lat, lon, quality)) in enumerate(zip(fixes, self.stream.expected_fixes)):
            self.assertEqual(msg.header.frame_id, self.p['frame_id'])
            self.assertGreater(msg.header.stamp.to_sec(), 0.0)
            if quality == 0:
                self.assertEqual(msg.status.status, NavSatStatus.STATUS_NO_FIX, i)
                self.assertTrue(math.isnan(msg.latitude) and math.isnan(msg.longitude), i)
                self.assertTrue(math.isnan(msg.altitude), i)
                continue
            self.assertAlmostEqual(msg.latitude, lat, delta=tol, msg=f'fix {i}')
            self.assertAlmostEqual(msg.longitude, lon, delta=tol, msg=f'fix {i}')
            self.assertEqual(msg.status.status, NavSatStatus.STATUS_GBAS_FIX, i)
            self.assertEqual(msg.position_covariance_type,
                             NavSatFix.COVARIANCE_TYPE_APPROXIMATED)
            epe = self.p['epe_quality4'] if quality == 4 else self.p['epe_quality5']
            self.assertAlmostEqual(msg.position_covariance[0], (HDOP * epe) ** 2, places=9)
            self.assertAlmostEqual(msg.position_covariance[8], (4 * HDOP * epe) ** 2, places=6)
        vtol = self.p['vel_tol_mps']
        for i, (msg, (east, north)) in enumerate(zip(vels, self.stream.expected_vels)):
            self.assertEqual(msg.header.frame_id, self.p['frame_id'])
            self.assertAlmostEqual(msg.twist.linear.x, east, delta=vtol, msg=f'vel {i}')
            self.assertAlmostEqual(msg.twist.linear.y, north, delta=vtol, msg=f'vel {i}')
        for msg in fixes:
            self.assertFalse(9.0 <= msg.latitude <= 20.0, 'a corrupted GGA was published')
        for msg in vels:
            self.assertLess(math.hypot(msg.twist.linear.x, msg.twist.linear.y), 5.0,
                            'a corrupted RMC was published')

    # ------------------------------------------------------------------------------ tests
    def test_0_constants_match_messages(self):
        self.assertEqual(navsat.STATUS_NO_FIX, NavSatStatus.STATUS_NO_FIX)
        self.assertEqual(navsat.STATUS_FIX, NavSatStatus.STATUS_FIX)
        self.assertEqual(navsat.STATUS_SBAS_FIX, NavSatStatus.STATUS_SBAS_FIX)
        self.assertEqual(navsat.STATUS_GBAS_FIX, NavSatStatus.STATUS_GBAS_FIX)
        self.assertEqual(navsat.SERVICE_GPS, NavSatStatus.SERVICE_GPS)
        self.assertEqual(navsat.COVARIANCE_TYPE_UNKNOWN, NavSatFix.COVARIANCE_TYPE_UNKNOWN)
        self.assertEqual(navsat.COVARIANCE_TYPE_APPROXIMATED,
                         NavSatFix.COVARIANCE_TYPE_APPROXIMATED)
        self.assertEqual(navsat.COVARIANCE_TYPE_DIAGONAL_KNOWN,
                         NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN)
        fix_types = {k: v for k, v in vars(GnssStatus).items() if k.startswith('FIX_')}
        self.assertEqual(fix_types, {k: v for k, v in vars(navsat).items()
                                     if k.startswith('FIX_')})

    def test_0_invalid_parameter_exits_nonzero(self):
        for i, bad in enumerate(('_port:=70000', '_read_timeout_s:=0', '_epe_quality4:=-1')):
            proc = subprocess.run(['rosrun', PKG, 'reach_rs_driver', f'__name:=bad_driver{i}',
                                   bad], capture_output=True, text=True,
                                  timeout=self.p['wait_s'])
            self.assertEqual(proc.returncode, 2, bad)
            name = bad[1:].split(':=')[0]
            self.assertIn(f'~{name}', proc.stdout + proc.stderr, bad)

    def test_0_no_fix_stream_is_not_warned(self):
        self.addCleanup(self._forget_received)
        self.wait_for(lambda: all(s.get_num_connections() > 0 for s in self.subs),
                      'the driver\'s publishers')
        # control: a corrupted line is warned about, so the driver's /rosout reaches us
        self.server.send(corrupted_lines(time.time())[0].encode('ascii'), self.rng)
        self.wait_for(lambda: any('rejected' in w for w in self.warnings),
                      'the warning about a corrupted line on /rosout')
        time.sleep(WARN_PERIOD_S + 0.5)     # let the throttle of that warning expire
        with self.lock:
            before = len(self.warnings)
        self.stream_epochs(5, quality_of=lambda i: 0)       # GGA quality 0 + RMC status V
        self.check_all_arrived()
        # standing still: a fix, then a real u-blox ZED-F9P RMC (NMEA 4.1) with an empty
        # course and 0.011 kn of noise, and its VTG (ignored: an RMC just came)
        with self.lock:
            n_vels = len(self.vels)
        self.server.send(nmea.format_gga(time.time(), LAT0, LON0, hdop=HDOP).encode('ascii') +
                         STANDSTILL_RMC_41.encode('ascii') + STANDSTILL_VTG.encode('ascii'),
                         self.rng)
        self.wait_for(lambda: len(self.vels) > n_vels, 'the vel of the standstill RMC')
        time.sleep(1.0)     # a warning about these lines would have arrived by now
        with self.lock:
            new = self.warnings[before:]
            vels = self.vels[n_vels:]
        self.assertEqual(new, [], 'a no-fix RMC (status V) or a standstill RMC was warned about')
        self.assertEqual([(v.twist.linear.x, v.twist.linear.y) for v in vels], [(0.0, 0.0)])

    def _forget_received(self):
        """The following tests count what arrives from an empty record."""
        with self.lock:
            for received in (self.fixes, self.vels, self.refs, self.statuses):
                received.clear()
        type(self).stream = Stream()

    def test_1_stream_with_corrupted_lines(self):
        self.wait_for(lambda: all(s.get_num_connections() > 0 for s in self.subs),
                      'the driver\'s publishers')
        n = self.p['epochs']
        # epochs 0..n/2-1 RTK fixed, then RTK float; one no-fix epoch; bad lines in 4 epochs
        self.stream_epochs(n, quality_of=lambda i: 0 if i == 7 else (4 if i < n // 2 else 5),
                           bad_at=(1, 6, 7, n - 2))
        self.check_all_arrived()
        with self.lock:
            fixes = list(self.fixes)
        fixed = [f for f, e in zip(fixes, self.stream.expected_fixes) if e[2] == 4]
        flt = [f for f, e in zip(fixes, self.stream.expected_fixes) if e[2] == 5]
        self.assertTrue(fixed and flt)
        self.assertLess(max(f.position_covariance[0] for f in fixed),
                        min(f.position_covariance[0] for f in flt),
                        'RTK fixed and float must be distinguishable')
        # time_reference: one per GGA, carrying the UTC written (hundredths truncated)
        self.wait_for(lambda: len(self.refs) >= n, f'{n} time references')
        with self.lock:
            refs = list(self.refs)
        self.assertEqual(len(refs), n)
        for ref, utc in zip(refs, self.stream.expected_utc):
            self.assertAlmostEqual(ref.time_ref.to_sec(), utc, delta=0.0101)
            self.assertEqual(ref.source, 'gps')

    def test_1b_gst_and_gnss_status(self):
        """GGA quality 4 then 5, each followed by RMC and GST, then without GST."""
        self._forget_received()
        self.addCleanup(self._forget_received)
        # UTC times written: 0.1 s apart, 5 ms past the hundredth, so the writer's
        # truncation to hundredths gives exactly t0 + 0.1 k
        t0 = math.floor(time.time()) + 0.005
        fixed = dict(quality=4, num_sats=21, hdop=0.6, age_s=1.4)
        flt = dict(quality=5, num_sats=17, hdop=0.8, age_s=2.6)
        sig_fixed, sig_float = (0.011, 0.009, 0.023), (0.31, 0.27, 0.65)   # lat, lon, alt
        max_age = self.p['gst_max_age_s']
        n_stale = int(round(max_age / 0.1))     # epochs after the last GST still within it
        # (GGA fields, GST sigmas sent after it or None)
        plan = ([(fixed, sig_fixed)] * 5 + [(flt, sig_float)] * 5 + [(flt, None)] *
                (n_stale + 3) + [(fixed, None)] * 3)
        # what each fix's covariance must come from: None = the HDOP mapping
        expected, last = [], None     # last = (index, quality, sigmas) of the last GST
        for k, (gga, sig) in enumerate(plan):
            usable = (last is not None and last[1] == gga['quality']
                      and k - last[0] <= n_stale)
            expected.append(last[2] if usable else None)
            if sig is not None:
                last = (k, gga['quality'], sig)
        self.assertEqual([e is not None for e in expected], [False] + [True] * 4 + [False]
                         + [True] * (4 + n_stale) + [False] * 6)
        for k, (gga, sig) in enumerate(plan):
            t = t0 + 0.1 * k
            lat, lon = LAT0 + STEP_DEG * k, LON0
            out = nmea.format_gga(t, lat, lon, **gga) + nmea.format_rmc(
                t, lat, lon, 0.3, 90.0, mode='R' if gga['quality'] == 4 else 'F')
            if sig is not None:
                out += nmea.format_gst(t, *sig, rms_m=0.7, semi_major_m=max(sig[:2]),
                                       semi_minor_m=min(sig[:2]), orientation_deg=90.0)
            self.server.send(out.encode('ascii'), self.rng)
            time.sleep(0.1)
        n = len(plan)
        self.wait_for(lambda: len(self.fixes) >= n and len(self.statuses) >= n,
                      f'{n} fixes and gnss_status')
        time.sleep(0.3)
        with self.lock:
            fixes, statuses = list(self.fixes), list(self.statuses)
        self.assertEqual((len(fixes), len(statuses)), (n, n))
        for k, ((gga, _), fix, st, sig) in enumerate(zip(plan, fixes, statuses, expected)):
            # gnss_status tells fixed from float; NavSatFix does not (nmea_navsat_driver)
            self.assertEqual(st.header, fix.header, k)
            self.assertEqual(st.fix_type, GnssStatus.FIX_RTK_FIXED if gga['quality'] == 4
                             else GnssStatus.FIX_RTK_FLOAT, k)
            self.assertEqual((st.quality, st.satellites), (gga['quality'], gga['num_sats']))
            # float32 fields: hdop and age written with one decimal
            self.assertAlmostEqual(st.hdop, gga['hdop'], delta=1e-6)
            self.assertAlmostEqual(st.age_of_corrections_s, gga['age_s'], delta=1e-6)
            self.assertEqual(fix.status.status, NavSatStatus.STATUS_GBAS_FIX, k)
            c = fix.position_covariance
            if sig is not None:
                self.assertEqual(fix.position_covariance_type,
                                 NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN, k)
                # ENU: east = lon sigma^2, north = lat sigma^2, up = alt sigma^2
                for i, s_m in ((0, sig[1]), (4, sig[0]), (8, sig[2])):
                    self.assertAlmostEqual(c[i], s_m ** 2, delta=1e-12, msg=f'fix {k}')
            else:
                self.assertEqual(fix.position_covariance_type,
                                 NavSatFix.COVARIANCE_TYPE_APPROXIMATED, k)
                epe = self.p['epe_quality4'] if gga['quality'] == 4 else \
                    self.p['epe_quality5']
                self.assertAlmostEqual(c[0], (gga['hdop'] * epe) ** 2, delta=1e-9)
                self.assertAlmostEqual(c[8], (4 * gga['hdop'] * epe) ** 2, delta=1e-6)
            self.assertEqual([c[i] for i in (1, 2, 3, 5, 6, 7)], [0.0] * 6)

    def test_2_reconnects_after_server_closes(self):
        # A partial sentence is left in the driver's buffer when the link drops; the rest
        # arrives on the next connection. Glued they would be a valid fix at lat 20 deg.
        glued = nmea.format_gga(time.time(), 20.0, 1.0).encode()
        self.server.keepalive.clear()
        with self.server._send_lock:
            self.server.conn.sendall(glued[:30])
        time.sleep(0.2)
        self.server.close_conn()
        self.server.accept(self.p['wait_s'])
        self.server.conn.sendall(glued[30:])
        self.stream_epochs(5)
        self.check_all_arrived()

    def test_3_reconnects_after_silent_link(self):
        self.server.keepalive.clear()
        with self.server._send_lock:
            old, self.server.conn = self.server.conn, None
        # Send nothing: after ~read_timeout_s the driver must drop this link and dial again
        self.server.accept(self.p['wait_s'])
        old.settimeout(self.p['wait_s'])
        self.assertEqual(old.recv(100), b'', 'the silent link was not closed by the driver')
        old.close()
        self.stream_epochs(3)
        self.check_all_arrived()

    def test_3b_silent_then_server_restarts(self):
        # A Reach that hangs (link open, nothing sent) and then restarts (refused for a
        # while, then back on the same port): the driver notices the silence, rides out
        # the refused attempts and publishes fixes soon after the server is back.
        port = self.server.port
        self.server.keepalive.clear()
        with self.server._send_lock:
            hung, self.server.conn = self.server.conn, None
            last_sent_at = self.server.last_sent_at
        self.server.close()             # the listener goes; the hung link stays open
        hung.settimeout(self.p['wait_s'])
        self.assertEqual(hung.recv(100), b'', 'the silent link was not closed by the driver')
        noticed_s = time.monotonic() - last_sent_at
        hung.close()
        time.sleep(1.0)   # refused meanwhile: the driver dials 0.25, 0.75 s after the drop
        type(self).server = Server(port)
        returned_at = time.monotonic()
        self.server.accept(self.p['wait_s'])
        with self.lock:
            n_fix = len(self.fixes)
        self.server.send(self.stream.epoch(), self.rng)
        self.wait_for(lambda: len(self.fixes) > n_fix, 'a fix from the restarted server')
        resumed_s = time.monotonic() - returned_at
        rospy.loginfo('rt_nmea_stream: silent link noticed after %.3f s, fixes back %.3f s '
                      'after the server returned', noticed_s, resumed_s)
        self.assertLessEqual(noticed_s, self.p['silent_notice_max_s'])
        self.assertLessEqual(resumed_s, self.p['resume_max_s'])
        self.stream_epochs(2)
        self.check_all_arrived()

    def test_4_reconnects_when_server_comes_back(self):
        port = self.server.port
        self.server.close()
        time.sleep(2.0 * self.p['reconnect_max_backoff_s'])   # driver: refused, backing off
        self.assertIsNone(self.driver.poll(), 'the driver died without its server')
        type(self).server = Server(port)
        self.server.accept(self.p['wait_s'])
        self.stream_epochs(3, quality_of=lambda i: 5)
        self.check_all_arrived()

    def test_5_clean_shutdown(self):
        self.assertIsNone(self.driver.poll(), 'the driver exited')
        self.server.keepalive.clear()
        conn = self.server.conn
        self.driver.send_signal(signal.SIGINT)
        rc = self.driver.wait(self.p['wait_s'])
        self.assertEqual(rc, 0)
        conn.settimeout(self.p['wait_s'])
        self.assertEqual(conn.recv(100), b'', 'socket not closed on shutdown')


if __name__ == '__main__':
    rostest.rosrun(PKG, 'rt_nmea_stream', TestNmeaStream)
