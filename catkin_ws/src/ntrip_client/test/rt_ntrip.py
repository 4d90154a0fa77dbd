#!/usr/bin/env python3
"""rostest: ntrip_client against the fake caster and the fake receiver, NTRIP 1 and 2.

The test runs both fakes itself (p2p_nav_testing.ntrip_fakes, 127.0.0.1, free ports) and
starts the node with `rosrun ntrip_client ntrip_client` and their ports; it publishes a
fix at 5 Hz. For each NTRIP version it checks that
  * a GGA with a valid checksum and the published position reaches the caster (a VRS
    caster: it streams nothing before a GGA);
  * RTCM bytes reach the receiver and parse into 1005 and 1077 frames with a valid CRC,
    and nothing else (the v2 chunk framing is removed);
  * diagnostics say OK, connected; the caster stopped: ERROR within ~diag_max_s; restarted
    on the same port: the client reconnects, the first frame is at the receiver within
    ~resume_max_s, more follow, diagnostics OK again with 1 reconnect;
  * SIGINT ends the node with exit code 0.
and that `ntrip_client --help` prints the parameters. Tolerances are <param>s in ntrip.test.
"""
import signal
import subprocess
import sys
import threading
import time
import unittest

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from sensor_msgs.msg import NavSatFix

from p2p_nav_core.nmea.parse import GgaFix, parse_sentence
from p2p_nav_core.ntrip import rtcm
from p2p_nav_testing.ntrip_fakes import FakeCaster, FakeReceiver

PKG = 'ntrip_client'
LAT0, LON0, ALT0 = 50.98244959, 3.77793531, 58.2
MOUNT, USER, PASSWORD = 'P2P_TEST', 'rover', 's3cret:x'


class TestNtrip(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        rospy.init_node('rt_ntrip')
        cls.p = {k: rospy.get_param('~' + k) for k in (
            'wait_s', 'diag_max_s', 'lat_lon_tol_deg', 'gga_interval_s',
            'reconnect_max_backoff_s', 'read_timeout_s', 'min_frames', 'resume_max_s')}
        cls.lock = threading.Lock()
        cls.diag = {}          # status name -> latest DiagnosticStatus
        rospy.Subscriber('/diagnostics', DiagnosticArray, cls._on_diag, queue_size=50)
        cls.fix_pub = rospy.Publisher('fix', NavSatFix, queue_size=5)
        cls.fix_timer = rospy.Timer(rospy.Duration(0.2), cls._publish_fix)

    @classmethod
    def tearDownClass(cls):
        cls.fix_timer.shutdown()

    @classmethod
    def _on_diag(cls, msg):
        with cls.lock:
            for s in msg.status:
                cls.diag[s.name] = s

    @classmethod
    def _publish_fix(cls, _event):
        msg = NavSatFix()
        msg.header.stamp = rospy.get_rostime()
        msg.status.status = 0
        msg.latitude, msg.longitude, msg.altitude = LAT0, LON0, ALT0
        cls.fix_pub.publish(msg)

    def wait_for(self, pred, what, timeout_s=None):
        deadline = time.monotonic() + (timeout_s or self.p['wait_s'])
        while time.monotonic() < deadline:
            if pred():
                return time.monotonic()
            time.sleep(0.05)
        self.fail(f'timed out waiting for {what}')

    def status(self, name):
        with self.lock:
            s = self.diag.get(name)
        return (s.level, s.message, {kv.key: kv.value for kv in s.values}) if s else None

    def start_node(self, name, caster, receiver, version, extra=()):
        proc = subprocess.Popen([
            'rosrun', PKG, 'ntrip_client', f'__name:={name}', '_host:=127.0.0.1',
            f'_port:={caster.port}', f'_mountpoint:={MOUNT}', f'_username:={USER}',
            f'_password:={PASSWORD}', f'_ntrip_version:={version}', '_send_gga:=true',
            f'_gga_interval_s:={self.p["gga_interval_s"]}', '_output:=tcp',
            '_output_host:=127.0.0.1', f'_output_port:={receiver.port}',
            f'_read_timeout_s:={self.p["read_timeout_s"]}',
            f'_reconnect_max_backoff_s:={self.p["reconnect_max_backoff_s"]}', *extra])
        self.addCleanup(self._end, proc)
        return proc

    @staticmethod
    def _end(proc):
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)

    def frames_at(self, receiver):
        framer = rtcm.RtcmFramer()
        frames = framer.feed(receiver.data())
        return frames, framer

    def check_version(self, version):
        name = f'ntrip_client_v{version}'
        caster = FakeCaster(MOUNT, USER, PASSWORD, rate_hz=5.0, wait_for_gga=True).start()
        receiver = FakeReceiver().start()
        self.addCleanup(caster.stop)
        self.addCleanup(receiver.stop)
        proc = self.start_node(name, caster, receiver, version)
        diag_name = f'{name}: NTRIP caster'

        # a valid GGA of the published fix reaches the caster
        self.wait_for(lambda: caster.ggas, 'a GGA at the caster')
        self.assertEqual(caster.bad_lines, [])
        gga = parse_sentence(caster.ggas[0])
        self.assertIsInstance(gga, GgaFix)
        self.assertAlmostEqual(gga.lat_deg, LAT0, delta=self.p['lat_lon_tol_deg'])
        self.assertAlmostEqual(gga.lon_deg, LON0, delta=self.p['lat_lon_tol_deg'])
        line, headers = caster.requests[0]
        self.assertEqual(line, f'GET /{MOUNT} HTTP/1.{version - 1}')
        self.assertTrue(headers['user-agent'].startswith('NTRIP p2p_nav/'))
        self.assertEqual(headers.get('ntrip-version') == 'Ntrip/2.0', version == 2)

        # RTCM reaches the receiver: valid frames only, both types
        n = self.p['min_frames']
        self.wait_for(lambda: len(self.frames_at(receiver)[0]) >= n, f'{n} frames at the receiver')
        frames, framer = self.frames_at(receiver)
        self.assertEqual((framer.bad_crc, framer.skipped_bytes), (0, 0))
        self.assertEqual({f.number for f in frames}, {1005, 1077})
        self.wait_for(lambda: (self.status(diag_name) or (None,))[0] == DiagnosticStatus.OK,
                      'diagnostics OK')
        values = self.status(diag_name)[2]
        self.assertEqual(values['connections'], '1')
        self.assertGreater(int(values['frames 1077']), 0)
        self.assertEqual(values['bad CRCs'], '0')

        # the caster goes away: ERROR; it comes back on the same port: reconnect, frames
        caster.stop()
        t0 = time.monotonic()
        t = self.wait_for(lambda: (self.status(diag_name) or (None,))[0] == DiagnosticStatus.ERROR,
                          'diagnostics ERROR without the caster')
        self.assertLess(t - t0, self.p['diag_max_s'])
        time.sleep(1.0)
        before = len(self.frames_at(receiver)[0])
        t_restart = caster.start() and time.monotonic()
        t_back = self.wait_for(lambda: len(self.frames_at(receiver)[0]) > before,
                               'a frame after the caster restarted')
        self.wait_for(lambda: len(self.frames_at(receiver)[0]) >= before + n,
                      f'{n} more frames after the caster restarted')
        print(f'[timing] ntrip v{version}: ERROR {t - t0:.2f} s after the caster stopped, '
              f'first frame {t_back - t_restart:.2f} s after its restart', file=sys.stderr)
        self.assertLess(t_back - t_restart, self.p['resume_max_s'])
        frames, framer = self.frames_at(receiver)
        self.assertEqual((framer.bad_crc, framer.skipped_bytes), (0, 0))
        self.assertGreaterEqual(len(caster.ggas), 2)          # one per connection at least

        def reconnected():
            s = self.status(diag_name)
            return s is not None and s[0] == DiagnosticStatus.OK and s[2]['reconnects'] == '1'
        self.wait_for(reconnected, 'diagnostics OK with 1 reconnect')

        proc.send_signal(signal.SIGINT)
        self.assertEqual(proc.wait(self.p['wait_s']), 0)

    def test_1_ntrip_v1(self):
        self.check_version(1)

    def test_2_ntrip_v2_chunked(self):
        self.check_version(2)

    def test_3_help(self):
        out = subprocess.run(['rosrun', PKG, 'ntrip_client', '--help'], capture_output=True,
                             text=True, timeout=self.p['wait_s'])
        self.assertEqual(out.returncode, 0)
        self.assertIn('~mountpoint', out.stdout)
        self.assertIn('~reconnect_max_backoff_s', out.stdout)


if __name__ == '__main__':
    rostest.rosrun(PKG, 'rt_ntrip', TestNtrip)
