"""ntrip_client node: RTCM 3 corrections from an NTRIP caster to the GNSS receiver.

For a receiver that does not fetch its own corrections (a u-blox ZED-F9P on serial or
USB); an Emlid Reach fetches its own (its web app: Correction input > NTRIP) and needs
no node (docs/ntrip.md). The node connects to ~host:~port, asks for ~mountpoint (NTRIP
~ntrip_version 1 or 2, Basic auth with ~username/~password), checks every RTCM 3 frame's
CRC-24Q and writes the valid frames to the receiver: ~output serial (~output_serial_port at
~output_baud) or tcp (~output_host:~output_port). Both links reconnect on their own with
exponential back-off up to ~reconnect_max_backoff_s; a caster silent for ~read_timeout_s
is reconnected. It commands no motion: losing corrections drops the receiver's fix type
to float or single, and odometry_source acts on that.

Subscribes (relative names, docs/interfaces.md):
  fix   sensor_msgs/NavSatFix   with ~send_gga true, the latest fix becomes a GGA sent to
                                the caster every ~gga_interval_s (a VRS mount point needs
                                the rover's position; nothing is sent without a fix)

Parameters (config/robot.yaml, ntrip_client section): ~host, ~port (2101), ~mountpoint,
~username, ~password, ~ntrip_version (2), ~send_gga (false), ~gga_interval_s (10 s),
~output (serial | tcp), ~output_serial_port (/dev/ttyACM0), ~output_baud (115200),
~output_host (127.0.0.1), ~output_port (9002), ~connect_timeout_s (5 s),
~read_timeout_s (10 s), ~reconnect_max_backoff_s (30 s), ~max_correction_age_s (5 s).

Diagnostics (/diagnostics):
  ntrip_client: NTRIP caster   ERROR while not connected (the last error: refused
                               credentials, unknown mount point, connection); WARN while
                               connected without a frame yet or with the last one older
                               than ~max_correction_age_s; OK otherwise. Connections,
                               reconnects, bytes, frames and frames per message type,
                               bad CRCs, skipped bytes, age of the last frame, GGAs sent.
  ntrip_client: RTCM output    ERROR while the receiver's port is not open; frames and
                               bytes written, frames dropped.
"""
import collections
import threading

import rospy
from sensor_msgs.msg import NavSatFix

from p2p_nav_core.ntrip.client import gga_from_fix
from p2p_nav_runtime import diagnostics
from ntrip_client.config import read_config
from ntrip_client.link import CasterLink, OutputLink, SerialOutput, TcpOutput

WARN_PERIOD_S = 5.0      # throttle of the link warnings
STATS_PERIOD_S = 60.0    # period of the info line with the counters


class NtripClient:
    """Caster in, receiver out; the fix in for the GGA."""

    def __init__(self, runtime):
        cfg = self.cfg = read_config(runtime.params)
        self._lock = threading.Lock()
        self._by_type = collections.Counter()   # message number -> frames
        self._last_frame_s = None               # ROS time of the last valid frame
        self._caster_up = False
        self._latest_fix = None                 # NavSatFix, stored by the callback
        self._gga = None                        # (sequence, sentence), built by the timer
        self._gga_seq = 0
        self._gga_built_s = None                # ROS time the last GGA was built
        self.diagnostics = None
        if cfg.output == 'serial':
            transport = SerialOutput(cfg.output_serial_port, cfg.output_baud,
                                     cfg.connect_timeout_s)
        else:
            transport = TcpOutput(cfg.output_host, cfg.output_port, cfg.connect_timeout_s)
        self.output = OutputLink(transport, self._on_output_event,
                                 reconnect_max_backoff_s=cfg.reconnect_max_backoff_s)
        self.caster = CasterLink(
            cfg.host, cfg.port, cfg.mountpoint, cfg.username, cfg.password,
            cfg.ntrip_version, self._on_frames, self._on_caster_event,
            gga_source=self._current_gga if cfg.send_gga else None,
            connect_timeout_s=cfg.connect_timeout_s, read_timeout_s=cfg.read_timeout_s,
            reconnect_max_backoff_s=cfg.reconnect_max_backoff_s)
        if cfg.send_gga:
            self.fix_sub = rospy.Subscriber('fix', NavSatFix, self._on_fix, queue_size=1)
            # ticks at most 1 s apart, so the first GGA goes out within 1 s of the first fix
            # (a VRS caster sends nothing before it), later ones every ~gga_interval_s
            self.gga_timer = runtime.timer(min(1.0, cfg.gga_interval_s), self._on_gga_timer)
        rospy.loginfo('ntrip_client: %s (NTRIP %d, user %r%s) -> %s, back-off up to %.1f s',
                      self.caster.describe(), cfg.ntrip_version, cfg.username,
                      f', GGA every {cfg.gga_interval_s:g} s' if cfg.send_gga else '',
                      transport.describe(), cfg.reconnect_max_backoff_s)
        self.output.start()
        self.caster.start()
        self.diagnostics = diagnostics.start(runtime, self.caster.describe(), [
            ('NTRIP caster', self._diagnose_caster), ('RTCM output', self._diagnose_output)])

    # --------------------------------------------------------------------- ROS callbacks
    def _on_fix(self, msg):
        self._latest_fix = msg

    def _on_gga_timer(self, _event):
        """Build the GGA of the latest fix for the caster thread (none without a fix)."""
        fix = self._latest_fix
        if fix is None:
            return
        now_s = rospy.get_rostime().to_sec()
        if self._gga is not None and self._gga_built_s is not None and \
                0.0 <= now_s - self._gga_built_s < self.cfg.gga_interval_s - 1e-3:
            return
        gga = gga_from_fix(fix.header.stamp.to_sec(), fix.latitude, fix.longitude,
                           fix.altitude, fix.status.status)
        if gga is None:
            return
        self._gga_seq += 1
        self._gga = (self._gga_seq, gga)
        self._gga_built_s = now_s

    def _current_gga(self):
        """The latest GGA for the caster thread: (sequence, sentence) or None."""
        return self._gga

    # ---------------------------------------------------------------- link threads' side
    def _on_frames(self, frames):
        now = rospy.get_rostime().to_sec()
        for frame in frames:
            self.output.write(frame.raw)
        with self._lock:
            for frame in frames:
                self._by_type[frame.number] += 1
            first = self._last_frame_s is None
            self._last_frame_s = now
        if first:
            number = frames[0].number
            rospy.loginfo('ntrip_client: first RTCM frame (%s)',
                          'empty' if number is None else number)
        rospy.loginfo_throttle(STATS_PERIOD_S, f'ntrip_client: {self.stats_text()}')

    def _on_caster_event(self, kind, text):
        up = kind == 'connected'
        changed = up != self._caster_up
        self._caster_up = up
        if up:
            rospy.loginfo('ntrip_client: connected to %s', text)
        elif kind == 'refused':
            rospy.logerr_throttle(WARN_PERIOD_S, f'ntrip_client: {text}')
        else:
            rospy.logwarn_throttle(WARN_PERIOD_S, f'ntrip_client: caster {kind}: {text}')
        if changed and self.diagnostics is not None:
            self.diagnostics.force_update()     # a lost caster shows at once

    def _on_output_event(self, kind, text):
        if kind == 'connected':
            rospy.loginfo('ntrip_client: writing RTCM to %s', text)
        else:
            rospy.logwarn_throttle(WARN_PERIOD_S, f'ntrip_client: output {kind}: {text}')

    # ---------------------------------------------------------------------- diagnostics
    def _diagnose_caster(self, stat):
        """NTRIP caster: ERROR disconnected, WARN stale or no corrections, OK otherwise."""
        now = rospy.get_rostime().to_sec()
        with self._lock:
            last = self._last_frame_s
            by_type = sorted(self._by_type.items(), key=lambda kv: (kv[0] is None, kv[0]))
        age = now - last if last is not None else float('inf')
        c = self.caster
        if not self._caster_up:
            stat.summary(diagnostics.ERROR, f'not connected: {c.last_error}'
                         if c.last_error else 'not connected yet')
        elif last is None:
            stat.summary(diagnostics.WARN, 'connected, no RTCM frame yet')
        elif age > self.cfg.max_correction_age_s:
            stat.summary(diagnostics.WARN, f'corrections {age:.1f} s old')
        else:
            stat.summary(diagnostics.OK, 'connected, corrections flowing')
        stat.add('caster', c.describe())
        stat.add('connected', self._caster_up)
        stat.add('connections', c.connections)
        stat.add('reconnects', max(0, c.connections - 1))
        stat.add('bytes received', c.bytes_received)
        stat.add('frames', c.framer.frames)
        for number, n in by_type:
            stat.add(f'frames {"empty" if number is None else number}', n)
        stat.add('bad CRCs', c.framer.bad_crc)
        stat.add('skipped bytes', c.framer.skipped_bytes)
        stat.add('age of the last frame (s)', f'{age:.2f}')
        stat.add('GGAs sent', c.ggas_sent)
        stat.add('last error', c.last_error)
        stat.add('event callback errors', c.event_errors)
        if c.event_errors:
            stat.add('last event callback error', c.event_error)
        return stat

    def _diagnose_output(self, stat):
        """RTCM output: ERROR while the receiver's port is down; frames written, dropped."""
        o = self.output
        if o.connected:
            stat.summary(diagnostics.OK, f'writing to {o.transport.describe()}')
        else:
            stat.summary(diagnostics.ERROR, f'not open: {o.last_error}' if o.last_error
                         else 'not open yet')
        stat.add('output', o.transport.describe())
        stat.add('connections', o.connections)
        stat.add('frames written', o.frames_written)
        stat.add('bytes written', o.bytes_written)
        stat.add('frames dropped', o.frames_dropped)
        stat.add('event callback errors', o.event_errors)
        if o.event_errors:
            stat.add('last event callback error', o.event_error)
        return stat

    def stats_text(self):
        """One line of counters for the log."""
        c, o = self.caster, self.output
        return (f'{c.connections} connections, {c.bytes_received} bytes, '
                f'{c.framer.frames} frames, {c.framer.bad_crc} bad CRCs; '
                f'{o.frames_written} frames written, {o.frames_dropped} dropped')

    def close(self):
        self.caster.stop()
        self.output.stop()
        rospy.loginfo('ntrip_client: stopped; %s', self.stats_text())
