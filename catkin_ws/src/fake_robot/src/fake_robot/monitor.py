"""sim_monitor: ends a simulated run and reports how it went.

Subscribes ``ground_truth`` (fake_robot), ``reference_path`` and ``track_complete``
(point_creator), ``cmd_vel``; the run ends when the track is complete (after a stop
check), after ``~timeout_s``, or when the robot is stuck (see :mod:`fake_robot.run_judge`).
It then prints a summary, writes it to ``~summary_file`` (YAML, or JSON when the name ends
in .json) when set, publishes it latched on ``sim_summary`` (std_msgs/String, YAML), and
with ``~shutdown_on_end`` (true) ends the run: started by roslaunch, it asks roslaunch to
shut down as Ctrl-C does (SIGINT to its parent), so a run that ended well ends quietly;
else it shuts itself down. sim.launch starts it with required="true", so a sim_monitor
that dies also ends the run, loudly.

For rviz it also republishes, in ``map``: ``fix_point`` (geometry_msgs/PointStamped, each
raw GPS fix of ``fix`` converted with the datum of ``map_datum``), ``fix_path`` (the same
as a nav_msgs/Path), ``odom_path`` (the trail of ``odom``) and ``ground_truth_path``.

Parameters: ``~timeout_s`` (600), ``~stuck_timeout_s`` (30), ``~stuck_progress_m`` (0.1),
``~stop_check_s`` (3), ``~stopped_speed_mps`` (0.02), ``~settle_distance_m`` (0: no extra
statistics), ``~progress_period_s`` (10: a progress line every 10 s of sim time from the
first motion: station, error, speed, ETA; 0: none), ``~summary_file`` (''),
``~shutdown_on_end`` (true), ``~track_file`` ('': used only if ``reference_path`` never
arrives; datum = its first point or ``~datum_lat``/``~datum_lon``), ``~rate_hz`` (5),
``~path_max_len`` (20000), ``~map_frame`` (map). All times are ROS (sim) time.
"""
import json
import math
import os
import signal
import threading

import rospy
import yaml
from geometry_msgs.msg import PointStamped, PoseStamped, Twist
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import NavSatFix, NavSatStatus
from std_msgs.msg import Bool, String

from p2p_nav_core.geo.geodesy import GeodesyError, LocalFrame
from p2p_nav_core.geo.waypoints import WaypointError, load_waypoints

from fake_robot.run_judge import RunJudge, format_summary


def progress_line(elapsed_s, progress):
    """The sim's progress line: time since the first motion, station and fraction,
    cross-track error, speed and ETA; None without a ``progress`` (RunJudge.progress)."""
    if progress is None:
        return None
    station, fraction, error, speed, eta = progress
    eta_text = f'ETA {eta:.0f} s' if eta is not None else 'ETA -'
    return (f'[sim {elapsed_s:5.0f} s] {station:6.2f} m ({100 * fraction:3.0f} %), '
            f'error {error:+.3f} m, {speed:.2f} m/s, {eta_text}')


def write_summary(path, data, text, who):
    """Write a run's summary to ``path`` (its directories made): JSON for a ``.json`` file,
    else ``text`` (the YAML published on the summary topic); an OSError is logged as
    ``who``'s, and the run goes on."""
    try:
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        with open(path, 'w') as f:
            if path.endswith('.json'):
                json.dump(data, f, indent=2)
            else:
                f.write(text)
        rospy.loginfo('%s: summary written to %s', who, path)
    except OSError as e:
        rospy.logerr('%s: cannot write ~summary_file %s: %s', who, path, e)


def end_roslaunch(pid=None):
    """SIGINT to the roslaunch that started this process, the clean end of a launch (as
    Ctrl-C; a required node's exit would print roslaunch's red "REQUIRED process has
    died" banner even for a run that went well). False when the parent is not roslaunch
    (``pid``: the parent's, default os.getppid()) or cannot be signalled."""
    pid = os.getppid() if pid is None else pid
    try:
        with open(f'/proc/{pid}/cmdline', 'rb') as f:
            argv = f.read().split(b'\0')
    except OSError:
        return False
    if not any(os.path.basename(a) == b'roslaunch' for a in argv[:2]):
        return False
    try:
        os.kill(pid, signal.SIGINT)
    except OSError:
        return False
    return True


class SimMonitor:
    """Watches a sim run, ends it (complete, timeout, stuck) and writes the summary."""

    BAD_INPUT = (ValueError,)       # the track file, the datum (WaypointError is one)

    def __init__(self, runtime):
        params = runtime.params
        stop_check_s = params.number('stop_check_s', 3.0, positive=True)
        self.judge = RunJudge(
            timeout_s=params.number('timeout_s', 600.0, positive=True),
            stuck_timeout_s=params.number('stuck_timeout_s', 30.0, positive=True),
            stuck_progress_m=params.number('stuck_progress_m', 0.1, positive=True),
            stop_check_s=stop_check_s,
            stop_window_s=min(1.0, stop_check_s),
            stopped_speed_mps=params.number('stopped_speed_mps', 0.02, positive=True),
            settle_distance_m=params.number('settle_distance_m', 0.0, nonnegative=True))
        self.summary_file = params.string('summary_file', '', allow_empty=True)
        self.shutdown_on_end = params.boolean('shutdown_on_end', True)
        self.track_file = params.string('track_file', '', allow_empty=True)
        # checked only if the fallback track is needed (see _fallback_track)
        self.datum = (params.raw('datum_lat', None), params.raw('datum_lon', None))
        self.rate_hz = params.number('rate_hz', 5.0, positive=True)
        self.path_max_len = params.integer('path_max_len', 20000, lo=1)
        self.map_frame = params.string('map_frame', 'map')
        self.progress_period_s = params.number('progress_period_s', 10.0, nonnegative=True)
        self._next_progress_s = None

        self._lock = threading.Lock()
        self._truth = []            # (t, x, y, v) since the last timer tick
        self._cmds = []
        self._complete_t = None
        self._path = None           # latest reference_path as (N, 2) list
        self._track_set = False
        self._frame = None          # LocalFrame of map_datum
        self._fix_poses = []
        self._odom_poses = []
        self._truth_poses = []
        self._paths_dirty = False
        self._done = False
        self._tick = 0

        self.pub_summary = rospy.Publisher('sim_summary', String, queue_size=1, latch=True)
        self.pub_fix_path = rospy.Publisher('fix_path', Path, queue_size=1, latch=True)
        self.pub_fix_point = rospy.Publisher('fix_point', PointStamped, queue_size=20)
        self.pub_odom_path = rospy.Publisher('odom_path', Path, queue_size=1, latch=True)
        self.pub_truth_path = rospy.Publisher('ground_truth_path', Path, queue_size=1, latch=True)
        # ground_truth is what the run is judged on: a queue of 20 s at its 50 Hz, so that a
        # busy machine delays this callback instead of dropping samples
        rospy.Subscriber('ground_truth', Odometry, self._on_truth, queue_size=1000)
        rospy.Subscriber('reference_path', Path, self._on_path, queue_size=1)
        rospy.Subscriber('track_complete', Bool, self._on_complete, queue_size=5)
        rospy.Subscriber('cmd_vel', Twist, self._on_cmd, queue_size=50)
        rospy.Subscriber('fix', NavSatFix, self._on_fix, queue_size=20)
        rospy.Subscriber('map_datum', NavSatFix, self._on_datum, queue_size=1)
        rospy.Subscriber('odom', Odometry, self._on_odom, queue_size=20)
        self.timer = runtime.timer(1.0 / self.rate_hz, self._on_timer)

    # -- callbacks store -------------------------------------------------------------

    def _pose(self, stamp, x, y, q=None):
        p = PoseStamped()
        p.header.stamp = stamp
        p.header.frame_id = self.map_frame
        p.pose.position.x, p.pose.position.y = x, y
        if q is not None:
            p.pose.orientation = q
        else:
            p.pose.orientation.w = 1.0
        return p

    def _append(self, poses, pose, min_step_m=0.01):
        if poses:
            last = poses[-1].pose.position
            step = math.hypot(pose.pose.position.x - last.x, pose.pose.position.y - last.y)
            if step < min_step_m:
                return
        poses.append(pose)
        if len(poses) > self.path_max_len:
            del poses[:len(poses) - self.path_max_len]
        self._paths_dirty = True

    def _on_truth(self, msg):
        p = msg.pose.pose.position
        t = msg.header.stamp.to_sec()
        with self._lock:
            self._truth.append((t, p.x, p.y, msg.twist.twist.linear.x))
            self._append(self._truth_poses, self._pose(msg.header.stamp, p.x, p.y,
                                                       msg.pose.pose.orientation))

    def _on_odom(self, msg):
        p = msg.pose.pose.position
        with self._lock:
            self._append(self._odom_poses, self._pose(msg.header.stamp, p.x, p.y,
                                                      msg.pose.pose.orientation))

    def _on_path(self, msg):
        pts = [(ps.pose.position.x, ps.pose.position.y) for ps in msg.poses]
        if len(pts) < 2:
            rospy.logwarn_throttle(10.0, 'sim_monitor: reference_path has %d poses; ignored',
                                   len(pts))
            return
        with self._lock:
            self._path = pts

    def _on_complete(self, msg):
        if msg.data:
            with self._lock:
                if self._complete_t is None:
                    self._complete_t = rospy.get_rostime().to_sec()

    def _on_cmd(self, msg):
        with self._lock:
            self._cmds.append((rospy.get_rostime().to_sec(), msg.linear.x, msg.angular.z))

    def _on_datum(self, msg):
        try:
            frame = LocalFrame(msg.latitude, msg.longitude)
        except GeodesyError as e:
            rospy.logwarn_throttle(10.0, 'sim_monitor: unusable map_datum: %s', e)
            return
        with self._lock:
            self._frame = frame

    def _on_fix(self, msg):
        with self._lock:
            frame = self._frame
        if frame is None or msg.status.status < NavSatStatus.STATUS_FIX:
            return
        try:
            x, y = frame.to_local(msg.latitude, msg.longitude)
        except GeodesyError:
            return
        with self._lock:
            self._append(self._fix_poses, self._pose(msg.header.stamp, x, y), min_step_m=0.0)
        pt = PointStamped()
        pt.header.stamp = msg.header.stamp
        pt.header.frame_id = self.map_frame
        pt.point.x, pt.point.y = x, y
        try:
            self.pub_fix_point.publish(pt)
        except rospy.ROSException:
            # closed under a callback during shutdown: fine. is_shutdown() is still false
            # while the shutdown hooks close the topics; is_shutdown_requested() is not.
            if not rospy.core.is_shutdown_requested():
                raise

    # -- the timer ---------------------------------------------------------------------

    def _fallback_track(self):
        if not self.track_file:
            return None
        try:
            track = load_waypoints(self.track_file)
            if self.datum[0] is not None and self.datum[1] is not None:
                frame = LocalFrame(float(self.datum[0]), float(self.datum[1]))
            else:
                frame = LocalFrame(*track.first)
            return frame.points_to_local(track.latlon)
        except (WaypointError, GeodesyError, ValueError) as e:
            rospy.logwarn_throttle(30.0, 'sim_monitor: cannot use ~track_file: %s', e)
            return None

    def _on_timer(self, _event):
        if self._done:
            return
        now = rospy.get_rostime().to_sec()
        if now <= 0.0:
            return
        with self._lock:
            truth, self._truth = self._truth, []
            cmds, self._cmds = self._cmds, []
            path, complete_t = self._path, self._complete_t
        j = self.judge
        if path is not None and not self._track_set:
            j.set_track(path)
            self._track_set = True
        for s in truth:
            j.add_truth(*s)
        for c in cmds:
            j.add_cmd(*c)
        if complete_t is not None:
            j.set_complete(complete_t)
        if not self._track_set and j.t_start is not None and now - j.t_start > 10.0:
            xy = self._fallback_track()
            if xy is not None:
                rospy.logwarn('sim_monitor: no reference_path after 10 s; evaluating against '
                              '~track_file')
                j.set_track(xy)
                self._track_set = True
        self._tick += 1
        if self._tick % max(1, int(round(self.rate_hz / 2.0))) == 0:
            self._publish_paths()
        reason = j.check(now)
        if reason is not None:
            self._finish()
        elif self.progress_period_s > 0 and j.t_motion is not None:
            if self._next_progress_s is None:
                self._next_progress_s = j.t_motion + self.progress_period_s
            if now >= self._next_progress_s:
                self._next_progress_s += self.progress_period_s
                line = progress_line(now - j.t_motion, j.progress())
                if line:
                    print(line, flush=True)

    def _publish_paths(self):
        with self._lock:
            if not self._paths_dirty:
                return
            self._paths_dirty = False
            sets = ((self.pub_fix_path, list(self._fix_poses)),
                    (self.pub_odom_path, list(self._odom_poses)),
                    (self.pub_truth_path, list(self._truth_poses)))
        for pub, poses in sets:
            m = Path()
            m.header.stamp = rospy.get_rostime()
            m.header.frame_id = self.map_frame
            m.poses = poses
            pub.publish(m)

    def _finish(self):
        self._done = True
        s = self.judge.summary()
        for line in format_summary(s):
            print(line, flush=True)         # once: a loginfo would show it a second time
        rospy.loginfo('sim_monitor: run ended (%s); the summary is on sim_summary',
                      s['reason'])
        text = yaml.safe_dump(s, sort_keys=False, default_flow_style=False)
        # the file first: in a fleet, fleet_monitor ends the launch on the last summary it
        # receives, and a node ends 0.1 s after the SIGINT (p2p_nav_runtime.node.QuickExit)
        if self.summary_file:
            write_summary(self.summary_file, s, text, 'sim_monitor')
        self.pub_summary.publish(String(data=text))
        self._publish_paths()
        if self.shutdown_on_end:
            if not end_roslaunch():
                rospy.signal_shutdown(f'sim run ended ({s["reason"]})')

