"""Shared recorder of the sim rostests (rt_sim_*.py): subscribes what a checker needs to judge
a run of launch/sim.launch independently of sim_monitor.

Times are ROS (sim) time: ground_truth and sim_gps_event carry stamps; cmd_vel and
track_complete (no stamp) are timed at receipt with rospy.get_rostime().
"""
import math
import threading
import time

import numpy as np
import rospy
import yaml
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry, Path
from std_msgs.msg import Bool, Header, String

from p2p_nav_core.geo.polyline import Polyline
from p2p_nav_core.runs.evaluation import cross_track_errors, error_stats

CHUNK = 400


def wait_connected(subscribers, wall_timeout_s=20.0):
    """Wait until every one of ``subscribers`` has a publisher connection; True if in time.

    For a checker's subscriptions whose first messages count (sim_start_nearest's first
    target_point): call it before subscribing what releases the sim clock. fake_robot
    holds the clock until the checkers of the .test's ``wait_for_subscribers`` are
    connected to ``ground_truth`` (SimRecorder subscribes it), but every other
    subscription connects on its own; one still connecting when the clock starts misses
    the first messages (as CI once did: the first target received lay 1 m ahead). rospy
    counts a connection as it starts it, before the handshake ends; the first message
    comes after fixes and a point call, far longer. fake_robot holds the clock for 10 s
    at most (~wait_for_subscribers_s); a node that takes longer to come up (the
    publisher here) delays the checker's ground_truth beyond that, harmless while the
    robot cannot move without that node. Latched topics need no wait.
    """
    return wait_until(lambda: all(s.get_num_connections() > 0 for s in subscribers),
                      wall_timeout_s)


def wait_until(predicate, wall_timeout_s, poll_s=0.05):
    """Poll ``predicate()`` (wall time) until it is true or ``wall_timeout_s`` has passed, or
    ROS shuts down; its last value, checked once more at the end."""
    deadline = time.monotonic() + wall_timeout_s
    while time.monotonic() < deadline and not rospy.is_shutdown():
        if predicate():
            return True
        time.sleep(poll_s)
    return bool(predicate())


class SimRecorder:
    def __init__(self):
        self._lock = threading.Lock()
        self.truth = []          # (t, x, y, v)
        self.cmds = []           # (t, v, omega)
        self.events = []         # (t, kind) from fake_robot's sim_gps_event
        self.complete_t = None
        self.path_xy = None
        self.summary = None
        # tcp_nodelay: receipt times are what is checked. ground_truth last: once it is
        # connected, fake_robot may start the clock (wait_for_subscribers), so the other
        # subscriptions get a head start
        rospy.Subscriber('cmd_vel', Twist, self._on_cmd, queue_size=200, tcp_nodelay=True)
        rospy.Subscriber('track_complete', Bool, self._on_complete, queue_size=5,
                         tcp_nodelay=True)
        rospy.Subscriber('sim_gps_event', Header, self._on_event, queue_size=20)
        rospy.Subscriber('reference_path', Path, self._on_path, queue_size=1)
        rospy.Subscriber('sim_summary', String, self._on_summary, queue_size=1)
        rospy.Subscriber('ground_truth', Odometry, self._on_truth, queue_size=200,
                         tcp_nodelay=True)

    # -- callbacks --------------------------------------------------------------------
    def _on_truth(self, m):
        p = m.pose.pose.position
        with self._lock:
            self.truth.append((m.header.stamp.to_sec(), p.x, p.y, m.twist.twist.linear.x))

    def _on_cmd(self, m):
        with self._lock:
            self.cmds.append((rospy.get_rostime().to_sec(), m.linear.x, m.angular.z))

    def _on_complete(self, m):
        if m.data:
            with self._lock:
                if self.complete_t is None:
                    self.complete_t = rospy.get_rostime().to_sec()

    def _on_event(self, m):
        with self._lock:
            self.events.append((m.stamp.to_sec(), m.frame_id))

    def _on_path(self, m):
        pts = [(ps.pose.position.x, ps.pose.position.y) for ps in m.poses]
        if len(pts) >= 2:
            with self._lock:
                self.path_xy = np.array(pts)

    def _on_summary(self, m):
        with self._lock:
            self.summary = yaml.safe_load(m.data)

    # -- waiting (wall-clock bounds: these are generous limits, not timing asserts) ------
    def wait_for(self, predicate, wall_timeout_s):
        """:func:`wait_until` of ``predicate`` under the recorder's lock."""
        def locked():
            with self._lock:
                return predicate()
        return wait_until(locked, wall_timeout_s)

    def wait_summary(self, wall_timeout_s):
        return self.wait_for(lambda: self.summary is not None, wall_timeout_s)

    def wait_sim_time(self, t_s, wall_timeout_s):
        """Until a ground-truth sample at or after sim time t_s arrived."""
        return self.wait_for(lambda: bool(self.truth) and self.truth[-1][0] >= t_s,
                             wall_timeout_s)

    # -- analysis ---------------------------------------------------------------------
    def truth_array(self):
        with self._lock:
            return np.array(self.truth, dtype=float).reshape(-1, 4)

    def cmd_array(self):
        with self._lock:
            return np.array(self.cmds, dtype=float).reshape(-1, 3)

    def cmds_from_first_zero(self, t0):
        """cmd_vel (t, v, omega) in the order received, from the first zero command
        received at or after ``t0`` on (empty if none). By arrival, not by time alone: the
        sim clock ticks every 50 ms (clock_period_s), so the last command before the zero can
        carry the zero's receipt time."""
        c = self.cmd_array()
        first = np.nonzero((c[:, 0] >= t0) & (np.abs(c[:, 1]) < 1e-9)
                           & (np.abs(c[:, 2]) < 1e-9))[0]
        return c[first[0]:] if len(first) else c[:0]

    def first_motion_t(self, speed_mps=0.01):
        a = self.truth_array()
        moving = np.nonzero(np.abs(a[:, 3]) > speed_mps)[0]
        return float(a[moving[0], 0]) if len(moving) else None

    def error_stats(self, t0=None, t1=None, min_along_m=0.0):
        """ErrorStats of ground truth against reference_path between t0 and t1 (sim s),
        for samples at least min_along_m along the track; and the stations."""
        a = self.truth_array()
        line = Polyline(self.path_xy)
        sel = np.ones(len(a), dtype=bool)
        if t0 is not None:
            sel &= a[:, 0] >= t0
        if t1 is not None:
            sel &= a[:, 0] <= t1
        pts = a[sel][:, 1:3]
        errs, along = [], []
        for i in range(0, len(pts), CHUNK):
            e, s = cross_track_errors(line, pts[i:i + CHUNK])
            errs.append(e)
            along.append(s)
        e, s = np.concatenate(errs), np.concatenate(along)
        keep = s >= min_along_m
        e, s = e[keep], s[keep]
        covered = (s.max() - s.min()) / line.length_m if len(s) else 0.0
        return error_stats(e, line.length_m, covered)

    def max_speed(self, t0, t1):
        a = self.truth_array()
        sel = (a[:, 0] >= t0) & (a[:, 0] <= t1)
        return float(np.max(np.abs(a[sel, 3]))) if np.any(sel) else math.nan

    def displacement(self, t0, t1):
        a = self.truth_array()
        sel = np.nonzero((a[:, 0] >= t0) & (a[:, 0] <= t1))[0]
        if len(sel) < 2:
            return math.nan
        p0, p1 = a[sel[0], 1:3], a[sel[-1], 1:3]
        return float(np.hypot(*(p1 - p0)))

    def distance_driven(self, t0, t1):
        a = self.truth_array()
        sel = (a[:, 0] >= t0) & (a[:, 0] <= t1)
        p = a[sel][:, 1:3]
        return float(np.sum(np.hypot(*np.diff(p, axis=0).T))) if len(p) > 1 else 0.0


def param(name, default=None):
    """A private param of the checker (given as <param> in the .test file)."""
    if default is None:
        return rospy.get_param('~' + name)
    return rospy.get_param('~' + name, default)
