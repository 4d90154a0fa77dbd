"""measure_gps_pos node: writes every fix on `fix` (sensor_msgs/NavSatFix) to ~log_file.

Parameters: ~log_file (required, no default; appended to, '~' expanded), ~with_stamp (false:
`lat,lon` per line as the authors' field logs; true: `lat,lon,stamp_s` with the fix's
header stamp). Each line is flushed as it is written. Fixes with status NO_FIX or a NaN /
out-of-range position are not written (a throttled warning counts them).
"""
import threading

import rospy
from sensor_msgs.msg import NavSatFix

from measure_gps_pos.config import read_config
from measure_gps_pos.logformat import FixLog
from p2p_nav_runtime.params import ParamError

WARN_PERIOD_S = 10.0


class MeasureGpsPos:
    """Every fix on ``fix`` as a line of ~log_file."""

    def __init__(self, runtime):
        cfg = read_config(runtime.params)
        path, with_stamp = cfg.log_file, cfg.with_stamp
        try:
            self.log = FixLog(path, with_stamp)
        except OSError as e:
            raise ParamError(f'~log_file {path!r} cannot be opened for writing: '
                             f'{e.strerror}') from None
        self._lock = threading.Lock()
        self.sub = rospy.Subscriber('fix', NavSatFix, self.on_fix, queue_size=100)
        rospy.loginfo('measure_gps_pos: logging fixes to %s (%s)', path,
                      'lat,lon,stamp_s' if with_stamp else 'lat,lon')

    def on_fix(self, msg):
        # Every fix is a line of the log: written here, not sampled by a timer.
        with self._lock:
            if self.log is None:
                return
            ok = self.log.write(msg.status.status, msg.latitude, msg.longitude,
                                msg.header.stamp.secs, msg.header.stamp.nsecs)
            skipped = self.log.skipped
        if not ok:
            rospy.logwarn_throttle(
                WARN_PERIOD_S, f'measure_gps_pos: fix without a position not logged (status '
                               f'{msg.status.status}, lat {msg.latitude}, lon {msg.longitude}); '
                               f'{skipped} skipped so far')

    def close(self):
        with self._lock:
            if self.log is not None:
                rospy.loginfo('measure_gps_pos: %d fixes written to %s, %d without position '
                              'skipped', self.log.written, self.log.path, self.log.skipped)
                self.log.close()
                self.log = None

