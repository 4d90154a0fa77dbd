"""reach_rs_driver node: Reach NMEA (TCP or serial) -> fix, gnss_status, vel, time_reference.

Publishes (relative names, docs/interfaces.md):
  fix             sensor_msgs/NavSatFix     one per GGA; status as nmea_navsat_driver
                                            (RTK fixed and float both GBAS_FIX); NO_FIX
                                            has NaN lat/lon/alt; covariance from the GST
                                            sigmas when there is one (below), else as
                                            nmea_navsat_driver (epe_qualityN * HDOP)
  gnss_status     reach_rs_driver/GnssStatus one per GGA, with or without a fix, same
                                            header as its fix: the GGA quality as sent,
                                            the fix type (none, single, dgps, rtk_fixed,
                                            rtk_float, dead_reckoning, other; quality 3,
                                            PPS, is single), satellites, HDOP and the age
                                            of the corrections (NaN when not sent)
  vel             geometry_msgs/TwistStamped from RMC (status A), or from VTG when no RMC
                                            came for VTG_FALLBACK_S; linear.x east,
                                            linear.y north (m/s); zero while standing
                                            still (empty course, speed at most
                                            STANDSTILL_MAX_SPEED_MPS)
  time_reference  sensor_msgs/TimeReference the GPS (UTC) time of each GGA
header.stamp of fix and vel: with ~stamp_source receipt (the default) the ROS time the bytes
were received; with gnss the sentence's UTC time (GGA, RMC), the instant of the
measurement, so that odometry_source fuses it where it belongs; that needs a system clock
synchronised to GNSS time, and a time more than GNSS_MAX_AGE_S before its receipt (or after
it) falls back to the receipt time with a warning. frame_id is ~frame_id.

GST (any talker) carries the receiver's own position sigmas. A receiver sends it after the
GGA of its epoch, so a fix takes the latest GST whose UTC time is at most ~gst_max_age_s
(1.1 s) before the GGA's and that came after a GGA of the same quality (or has the GGA's
own time): its covariance is diag(lon_sigma^2, lat_sigma^2, alt_sigma^2), east, north, up,
COVARIANCE_TYPE_DIAGONAL_KNOWN. The sigmas are one epoch old (0.1 s at 10 Hz), and no fix
waits: holding each fix for its own GST would delay every fix by the GGA-to-GST time and
need a timeout for streams without GST. The first fix after a change of fix type, a GST
with empty or zero sigmas, and a stream without GST get the HDOP mapping
(p2p_nav_core.nmea.parse.GstPairing).

Parameters: ~host (reach.local), ~port (9001), ~serial_port ('' = use TCP), ~baud (115200),
~frame_id (gps), ~epe_quality0/1/2/4/5/9 (m; nmea_navsat_driver's defaults 1e6, 4.0, 0.1,
0.02, 4.0, 3.0), ~read_timeout_s (1.0: a link silent this long is re-opened),
~reconnect_max_backoff_s (2.0: longest wait between attempts, so data is back within
about 2 s of the Reach's return), ~time_ref_source (gps), ~gst_max_age_s (1.1 s).

Lines with a bad or missing checksum, empty or out-of-range position, or any other defect
are counted and warned about (throttled) and never published; nothing here is fatal. A
well-formed RMC/VTG reporting no valid fix (status V or mode N, normal while the receiver
has no fix) publishes no vel and is only counted ("no-fix velocity"), without a warning.
A receiver standing still sends an empty course with a noise speed of a few hundredths of
a knot: below p2p_nav_core.nmea.parse.STANDSTILL_MAX_SPEED_MPS (0.05 m/s) that is a zero
vel, counted ("standstill"), not a rejection; above it the line is rejected.
"""
import collections
import math
import threading

import rospy
from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import NavSatFix, TimeReference

from p2p_nav_core.nmea.navsat import COVARIANCE_TYPE_DIAGONAL_KNOWN
from p2p_nav_core.nmea.parse import (GNSS_MAX_AGE_S, GgaFix, GroundVelocity, GstErrors,
                                     GstPairing, Ignored, Rejected, gga_unix_time, gnss_stamp,
                                     gnss_status_from_gga, navsat_from_gga, parse_sentence)
from p2p_nav_runtime import diagnostics
from reach_rs_driver.config import read_config
from reach_rs_driver.link import LinkReader, SerialTransport, TcpTransport
from reach_rs_driver.msg import GnssStatus

VTG_FALLBACK_S = 1.0     # VTG is used for vel only when no RMC velocity came this long
WARN_PERIOD_S = 5.0      # throttle of the warnings about bad lines and link problems
STATS_PERIOD_S = 60.0    # period of the info line with the counters
# diagnostics "GPS fix": ERROR without a GGA for this long (s); its level by GGA quality
FIX_AGE_ERROR_S = 1.0
FIX_TYPES = {0: ('none', diagnostics.ERROR), 1: ('single', diagnostics.WARN),
             2: ('DGPS', diagnostics.WARN), 4: ('RTK fixed', diagnostics.OK),
             5: ('RTK float', diagnostics.WARN), 9: ('SBAS', diagnostics.WARN)}


class ReachRsDriver:
    """NMEA lines in, fix / vel / time_reference out."""

    def __init__(self, runtime):
        cfg = read_config(runtime.params)
        self.host, self.port, self.serial_port, self.baud = (cfg.host, cfg.port,
                                                             cfg.serial_port, cfg.baud)
        self.frame_id = cfg.frame_id
        self.read_timeout_s = cfg.read_timeout_s
        self.reconnect_max_backoff_s = cfg.reconnect_max_backoff_s
        self.time_ref_source = cfg.time_ref_source
        self.epe_by_quality = cfg.epe_by_quality
        self.stamp_source = cfg.stamp_source
        self.gst_pairing = GstPairing(cfg.gst_max_age_s)

        self._stats_logged_s = None     # ROS time of the last counters line
        self.counts = {'lines': 0, 'fixes': 0, 'no_fix': 0, 'vel': 0, 'no_fix_vel': 0,
                       'standstill': 0, 'time_ref': 0, 'ignored': 0, 'rejected': 0,
                       'gst': 0, 'gst_covariance': 0}
        self._last_covariance_source = ''   # GST | HDOP, of the last fix
        self._last_gga_has_fix = False
        self._last_rmc_vel_stamp = None

        self.fix_pub = rospy.Publisher('fix', NavSatFix, queue_size=10)
        self.status_pub = rospy.Publisher('gnss_status', GnssStatus, queue_size=10)
        self.vel_pub = rospy.Publisher('vel', TwistStamped, queue_size=10)
        self.time_pub = rospy.Publisher('time_reference', TimeReference, queue_size=10)

        if self.serial_port:
            transport = SerialTransport(self.serial_port, self.baud, self.read_timeout_s)
        else:
            transport = TcpTransport(self.host, self.port, self.read_timeout_s)
        self.reader = LinkReader(transport, self._on_lines, self._on_event,
                                 reconnect_max_backoff_s=self.reconnect_max_backoff_s)
        rospy.loginfo('reach_rs_driver: reading NMEA from %s (read timeout %.2f s, '
                      'back-off up to %.2f s), frame_id %s', transport.describe(),
                      self.read_timeout_s, self.reconnect_max_backoff_s, self.frame_id)
        self._last_gga = None       # (GgaFix, receipt time s)
        self.diagnostics = None
        self._fix_rate = diagnostics.RateMeter()
        self._link_up = False
        self._rejected_by = collections.Counter()   # reader thread writes, diagnostics read
        self._rejected_lock = threading.Lock()
        self.reader.start()
        self.diagnostics = diagnostics.start(runtime, transport.describe(), [
            ('GPS fix', self._diagnose_fix), ('NMEA link', self._diagnose_link)])

    # ---------------------------------------------------------------------- diagnostics
    def _diagnose_fix(self, stat):
        """GPS fix: the receiver's fix type (OK RTK fixed, WARN float / DGPS / single,
        ERROR none), ERROR when no GGA came for FIX_AGE_ERROR_S; rate, age, HDOP,
        satellites, age of corrections, covariance source (GST or HDOP)."""
        now = rospy.get_rostime().to_sec()
        last = self._last_gga
        age = now - last[1] if last else float('inf')
        if last is None or age > FIX_AGE_ERROR_S:
            stat.summary(diagnostics.ERROR, f'no GGA for {age:.1f} s' if last else 'no GGA yet')
        else:
            kind, level = FIX_TYPES.get(last[0].quality, (f'quality {last[0].quality}',
                                                          diagnostics.WARN))
            stat.summary(level, kind)
        gga = last[0] if last else None
        stat.add('fix type', FIX_TYPES.get(gga.quality, ('?',))[0] if gga else 'none')
        stat.add('GGA quality', gga.quality if gga else '')
        stat.add('fix rate (Hz)', f'{self._fix_rate.rate_hz(now):.1f}')
        stat.add('age of the last GGA (s)', f'{age:.2f}')
        stat.add('HDOP', f'{gga.hdop:.2f}' if gga else '')
        stat.add('satellites', gga.num_sats if gga and gga.num_sats is not None else '')
        stat.add('age of corrections (s)',
                 f'{gga.age_s:.1f}' if gga and math.isfinite(gga.age_s) else '')
        stat.add('covariance from', self._last_covariance_source)
        stat.add('GST sentences', self.counts['gst'])
        return stat

    def _diagnose_link(self, stat):
        """NMEA link: ERROR while the TCP/serial link is down; lines, rejects by reason."""
        if self._link_up:
            stat.summary(diagnostics.OK, 'connected')
        else:
            stat.summary(diagnostics.ERROR, 'not connected')
        c = self.counts
        stat.add('connections', self.reader.connections)
        stat.add('reconnects', max(0, self.reader.connections - 1))
        stat.add('bytes', self.reader.bytes_received)
        stat.add('lines', c['lines'])
        stat.add('rejected lines', c['rejected'])
        with self._rejected_lock:
            commonest = self._rejected_by.most_common(3)
        for reason, n in commonest:
            stat.add(f'rejected: {reason}', n)
        stat.add('over-long lines', self.reader.assembler.overflows)
        return stat

    # ------------------------------------------------------------------ reader thread side
    def _on_event(self, kind, text):
        if kind in ('connected', 'lost', 'open_failed'):
            self._link_up = kind == 'connected'
        if kind == 'connected':
            rospy.loginfo('reach_rs_driver: connected to %s', text)
        elif kind == 'lost':
            rospy.logwarn_throttle(WARN_PERIOD_S, f'reach_rs_driver: link lost: {text}')
        elif kind == 'open_failed':
            rospy.logwarn_throttle(WARN_PERIOD_S, f'reach_rs_driver: cannot open {text}')
        else:
            rospy.logerr_throttle(WARN_PERIOD_S, f'reach_rs_driver: {kind}: {text}')

    def _on_lines(self, lines):
        stamp = rospy.get_rostime()
        for line in lines:
            self.handle_line(line, stamp)
        # the counters every STATS_PERIOD_S (and at the first lines, or when ROS time went
        # back), built only then: rospy's loginfo_throttle would build the text and find
        # its caller (inspect) for every batch of lines
        now_s = stamp.to_sec()
        last = self._stats_logged_s
        if last is None or not 0.0 <= now_s - last < STATS_PERIOD_S:
            self._stats_logged_s = now_s
            rospy.loginfo(f'reach_rs_driver: {self.stats_text()}')

    def handle_line(self, line, stamp):
        """Parse one complete line received at ROS time ``stamp`` and publish."""
        self.counts['lines'] += 1
        result = parse_sentence(line)
        if isinstance(result, GgaFix):
            self._publish_fix(result, stamp)
        elif isinstance(result, GroundVelocity):
            self._publish_vel(result, stamp)
        elif isinstance(result, GstErrors):
            self.gst_pairing.add_gst(result)
            self.counts['gst'] += 1
        elif isinstance(result, Ignored):
            self.counts['ignored'] += 1
        elif isinstance(result, Rejected) and result.no_fix:
            self.counts['no_fix_vel'] += 1      # the receiver says "no fix": normal, no vel
        elif isinstance(result, Rejected):
            self.counts['rejected'] += 1
            with self._rejected_lock:
                self._rejected_by[' '.join(result.reason.split()[:3])] += 1
            rospy.logwarn_throttle(
                WARN_PERIOD_S, f'reach_rs_driver: NMEA line rejected ({result.reason}); '
                               f'{self.counts["rejected"]} rejected of {self.counts["lines"]}')

    def _measurement_stamp(self, utc_s, receipt):
        """header.stamp of a fix or velocity received at ``receipt`` (see ~stamp_source)."""
        if self.stamp_source != 'gnss' or utc_s is None:
            return receipt
        t, lag = gnss_stamp(utc_s, receipt.to_sec())
        if t is None:
            rospy.logwarn_throttle(
                WARN_PERIOD_S, f'reach_rs_driver: GNSS time {lag:+.3f} s before its receipt '
                               f'(allowed 0..{GNSS_MAX_AGE_S:g} s): is the system clock '
                               f'synchronised? using the receipt time')
            return receipt
        return rospy.Time.from_sec(t)

    def _publish_fix(self, gga, stamp):
        previous = self._last_gga
        self._last_gga = (gga, stamp.to_sec())
        if previous is not None and previous[0].quality != gga.quality \
                and self.diagnostics is not None:
            self.diagnostics.force_update()     # a change of fix type shows at once
        self._fix_rate.tick(stamp.to_sec())
        content = navsat_from_gga(gga, self.epe_by_quality, self.gst_pairing.for_gga(gga))
        msg = NavSatFix()
        msg.header.stamp = self._measurement_stamp(gga.utc_s, stamp)
        msg.header.frame_id = self.frame_id
        msg.status.status = content.status
        msg.status.service = content.service
        msg.latitude = content.latitude
        msg.longitude = content.longitude
        msg.altitude = content.altitude
        msg.position_covariance = list(content.position_covariance)
        msg.position_covariance_type = content.position_covariance_type
        # the status first: a consumer that takes the latest status with each fix (as
        # odometry_source does) never pairs a new fix with the epoch before's status
        self.status_pub.publish(self._gnss_status(gga, msg.header))
        self.fix_pub.publish(msg)
        if gga.has_fix:
            from_gst = content.position_covariance_type == COVARIANCE_TYPE_DIAGONAL_KNOWN
            self.counts['gst_covariance'] += from_gst
            self._last_covariance_source = 'GST' if from_gst else 'HDOP'
        else:
            self._last_covariance_source = ''
        self._last_gga_has_fix = gga.has_fix
        self.counts['fixes' if gga.has_fix else 'no_fix'] += 1
        t = gga_unix_time(gga.utc_s, stamp.to_sec())
        if t is not None:
            ref = TimeReference()
            ref.header.stamp = stamp
            ref.header.frame_id = self.frame_id
            ref.time_ref = rospy.Time.from_sec(t)
            ref.source = self.time_ref_source
            self.time_pub.publish(ref)
            self.counts['time_ref'] += 1

    @staticmethod
    def _gnss_status(gga, header):
        """The GnssStatus of ``gga``, with the header of its NavSatFix."""
        content = gnss_status_from_gga(gga)
        status = GnssStatus()
        status.header = header
        status.quality = content.quality
        status.fix_type = content.fix_type
        status.satellites = content.satellites
        status.hdop = content.hdop
        status.age_of_corrections_s = content.age_of_corrections_s
        return status

    def _publish_vel(self, vel, stamp):
        if vel.sentence == 'RMC':
            self._last_rmc_vel_stamp = stamp
        else:
            # VTG only as a fallback for a stream without RMC, and (as nmea_navsat_driver)
            # only while the last GGA had a fix: VTG carries no validity of its own.
            recent_rmc = (self._last_rmc_vel_stamp is not None
                          and (stamp - self._last_rmc_vel_stamp).to_sec() < VTG_FALLBACK_S)
            if recent_rmc or not self._last_gga_has_fix:
                self.counts['ignored'] += 1
                return
        msg = TwistStamped()
        msg.header.stamp = self._measurement_stamp(vel.utc_s, stamp)
        msg.header.frame_id = self.frame_id
        msg.twist.linear.x = vel.east_mps
        msg.twist.linear.y = vel.north_mps
        self.vel_pub.publish(msg)
        self.counts['vel'] += 1
        if vel.standstill:
            self.counts['standstill'] += 1

    def stats_text(self):
        c = self.counts
        return (f'{c["lines"]} lines: {c["fixes"]} fixes ({c["gst_covariance"]} with the '
                f'covariance of a GST), {c["no_fix"]} no-fix, {c["gst"]} GST, '
                f'{c["vel"]} velocities ({c["standstill"]} standing still), '
                f'{c["no_fix_vel"]} no-fix velocities, {c["ignored"]} ignored, '
                f'{c["rejected"]} rejected; '
                f'{self.reader.connections} connections, {self.reader.bytes_received} bytes, '
                f'{self.reader.assembler.overflows} over-long lines')

    def close(self):
        self.reader.stop()
        rospy.loginfo('reach_rs_driver: stopped; %s', self.stats_text())

