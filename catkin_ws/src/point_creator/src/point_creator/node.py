"""point_creator: trajectory points for the controller (service ``point``).

Loads ``~waypoint_file`` (required), converts it to the ``map`` frame (datum
``~datum_lat``/``~datum_lon`` or the first waypoint), optionally resamples it to
``~d_traject`` metres, and publishes, latched, the whole track on ``reference_path``
(nav_msgs/Path), the datum on ``map_datum`` (sensor_msgs/NavSatFix) and ``track_complete``
(std_msgs/Bool, false at start). The ``point`` service (point_creator/GetPoint) runs the
authors' window algorithm (:class:`p2p_nav_core.control.trajectory.PointTracker`) for the request
pose, publishes the target on ``target_point`` and returns x_e, y_e (paper eq. 1) and
theta_e. At the end of the track the service fails and ``track_complete`` becomes true.

``~start_at``: ``first`` (default) starts at point 0; ``nearest`` locks on, at the first
point call, to the nearest track point ahead of the request pose (track direction within
90 deg of its heading: :func:`p2p_nav_core.control.trajectory.nearest_ahead`), so a robot
placed mid-line, or this node restarted mid-run, drives on (the lock-on is at the first
call only: a stop or teleop does not redo it); the log says which point and why.

``~line_offset_m`` (live, dynamic_reconfigure): the whole track shifted that far to its
left (negative: right), point for point (:func:`p2p_nav_core.geo.polyline.offset_points`,
mitred corners); the target keeps its index, so it moves by the change of the offset (on a
straight part exactly), and ``reference_path`` and ``target_point`` are republished shifted.
"""
import math
import threading

import rospy
from geometry_msgs.msg import Point, PointStamped, PoseStamped
from nav_msgs.msg import Path
from sensor_msgs.msg import NavSatFix, NavSatStatus
from std_msgs.msg import Bool, ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from p2p_nav_core.control.trajectory import PointTracker, TrackComplete
from p2p_nav_core.geo.angles import yaw_to_quaternion
from p2p_nav_core.geo.geodesy import GeodesyError
from p2p_nav_core.geo.polyline import offset_points
from p2p_nav_core.geo.waypoints import WaypointError
from p2p_nav_runtime import diagnostics
from p2p_nav_runtime.params import ParamError, Params
from p2p_nav_runtime.reconfigure import StrictServer
from point_creator.cfg import PointCreatorConfig
from point_creator.config import read_config, read_live
from point_creator.srv import GetPoint, GetPointResponse
from point_creator.track import field_drawing, load_map_track, path_yaws

#: rviz colours (r, g, b, a) and line widths (m) of a field track's drawing
FIELD_STYLE = {'field': ((1.0, 1.0, 0.2, 1.0), 0.08), 'inner': ((0.2, 0.8, 1.0, 0.8), 0.04),
               'turn': ((1.0, 0.5, 0.0, 1.0), 0.06)}


class PointCreator:
    """The track, and the target point of eq. 1 for each pose asked."""

    BAD_INPUT = (WaypointError,)    # a bad track file: the file and line are named

    def __init__(self, runtime):
        cfg = read_config(runtime.params)
        self.frame_id = cfg.frame_id
        try:
            track = load_map_track(cfg.waypoint_file, cfg.datum_lat, cfg.datum_lon,
                                   cfg.d_traject, cfg.max_gap_m, cfg.corner_angle_rad,
                                   cfg.corner_simplify_m)
        except GeodesyError as e:
            raise ParamError(f'~datum_lat/~datum_lon: {e}') from None
        except WaypointError:
            raise
        except ValueError as e:      # resampling of a track without length
            raise ParamError(f'~waypoint_file {cfg.waypoint_file}: {e}') from None
        self.track = track
        self.start_at = cfg.start_at
        self.line_offset_m = cfg.line_offset_m
        try:
            points = offset_points(track.points_xy, cfg.line_offset_m)
        except ValueError as e:      # a track without length has no side
            raise ParamError(f'~line_offset_m {cfg.line_offset_m:g}: {e}') from None
        self.tracker = PointTracker(points, cfg.arrlength, cfg.d_switch, cfg.d_e_switch,
                                    end_tolerance_m=cfg.end_tolerance_m,
                                    corner_angle_rad=cfg.corner_angle_rad,
                                    corner_simplify_m=cfg.corner_simplify_m,
                                    max_advance_per_call=cfg.max_advance_per_call,
                                    authors_axes=cfg.authors_axes,
                                    start_at=cfg.start_at)
        self._lock = threading.Lock()
        self._calls = 0             # point service calls answered
        self._config = None         # the dynamic_reconfigure configuration in force
        self._complete_published = False

        self.path_pub = rospy.Publisher('reference_path', Path, queue_size=1, latch=True)
        self.datum_pub = rospy.Publisher('map_datum', NavSatFix, queue_size=1, latch=True)
        self.complete_pub = rospy.Publisher('track_complete', Bool, queue_size=1, latch=True)
        self.target_pub = rospy.Publisher('target_point', PointStamped, queue_size=10)
        # where the robot must stop (each corner, then the last point), each with the
        # direction into it: odometry_source slows down on the approach
        self.stops_pub = rospy.Publisher('stop_points', Path, queue_size=1, latch=True)
        now = rospy.get_rostime()
        self.path_pub.publish(self._path_msg(now))
        self.stops_pub.publish(self._stops_msg(now))
        # a field (make_track --field): its outline, inner field and turns for rviz
        self.field_pub = rospy.Publisher('field_markers', MarkerArray, queue_size=1,
                                         latch=True)
        self.field_pub.publish(self._field_msg(now, cfg.waypoint_file))
        self.datum_pub.publish(self._datum_msg(now))
        self.complete_pub.publish(Bool(data=False))
        # live: rosrun dynamic_reconfigure dynparam set /point_creator d_switch 0.3
        self.reconfigure = StrictServer(PointCreatorConfig, self._on_reconfigure, rospy)
        self.diagnostics = diagnostics.start(runtime, track.source, [('track', self._diagnose)])
        # last: a call may come the moment it is advertised, and its handler uses the above
        self.service = rospy.Service('point', GetPoint, self._handle_point)
        rospy.loginfo('point_creator: %d points from %s (%d in the file, d_traject %g m), '
                      'datum %.9f, %.9f; arrlength %d, d_switch %g m, d_e_switch %d; '
                      'start at %s point, line offset %+.3f m',
                      len(track.points_xy), track.source, track.n_file_points, cfg.d_traject,
                      track.frame.datum_lat, track.frame.datum_lon, cfg.arrlength,
                      cfg.d_switch, cfg.d_e_switch, cfg.start_at, cfg.line_offset_m)
        corners = self.tracker.corners
        if corners:
            rospy.loginfo('point_creator: %d corner%s where the robot stops and turns '
                          '(> %.0f deg): %s', len(corners), '' if len(corners) == 1 else 's',
                          math.degrees(cfg.corner_angle_rad),
                          ', '.join(f'point {c.index} ({math.degrees(c.turn_rad):+.0f} deg)'
                                    for c in corners[:10])
                          + (', ...' if len(corners) > 10 else ''))
        if cfg.max_advance_per_call or cfg.authors_axes:
            rospy.logwarn('point_creator: the authors\' tracker: %s%s (reproducing their '
                          'runs; odometry_source must have the same authors_axes)',
                          f'at most {cfg.max_advance_per_call} point(s) dropped per call'
                          if cfg.max_advance_per_call else 'no per-call limit',
                          ', eq. 1 in their axes (x_e right, y_e ahead)'
                          if cfg.authors_axes else '')

    def _diagnose(self, stat):
        """track: always OK (point_creator has no fault of its own: a bad file stops it at
        start); the target's index and the fraction of the track done."""
        with self._lock:
            index, n = self.tracker.index, len(self.track.points_xy)
            complete, calls = self._complete_published, self._calls
            offset = self.line_offset_m
        done = index / max(1, n - 1)
        stat.summary(diagnostics.OK, 'track complete' if complete else
                     f'target point {index + 1} of {n} ({100.0 * done:.0f} %)')
        stat.add('target index', index)
        stat.add('points', n)
        stat.add('fraction done', f'{done:.3f}')
        stat.add('point calls', calls)
        stat.add('start at', self.start_at)
        stat.add('line offset [m]', f'{offset:+.3f}')
        stat.add('file', self.track.source)
        return stat

    def _on_reconfigure(self, config, _level):
        """dynamic_reconfigure: arrlength, d_switch, d_e_switch from the next call on (the
        server refused values out of range); line_offset_m at once (:meth:`_shift`)."""
        try:
            live = read_live(Params(lambda n, d: config.get(n, d)))
        except ParamError as e:
            rospy.logwarn(f'point_creator: refused: {e}')
            return self._config if self._config is not None else config
        if live['line_offset_m'] != self.line_offset_m:
            try:
                self._shift(live['line_offset_m'])
            except ValueError as e:
                rospy.logwarn(f'point_creator: line_offset_m refused: {e}')
                return self._config if self._config is not None else config
        with self._lock:
            t = self.tracker
            changed = (t.arrlength, t.d_switch, t.d_e_switch) != (
                live['arrlength'], live['d_switch'], live['d_e_switch'])
            t.arrlength, t.d_switch, t.d_e_switch = (live['arrlength'], live['d_switch'],
                                                     live['d_e_switch'])
        if changed and self._config is not None:
            rospy.loginfo('point_creator: now arrlength %d, d_switch %g m, d_e_switch %d',
                          live['arrlength'], live['d_switch'], live['d_e_switch'])
        self._config = config
        return config

    def _shift(self, offset_m):
        """The whole track ``offset_m`` to its left, now: the tracker keeps its target index
        (no point is searched again), so the target moves sideways by the change of the
        offset (times the corner factor at a corner); reference_path and, once there is a
        target, target_point are republished. Raises ValueError (a track without length)."""
        points = offset_points(self.track.points_xy, offset_m)
        with self._lock:
            before = self.tracker.target
            self.tracker.set_points(points)
            old, self.line_offset_m = self.line_offset_m, offset_m
            index, target = self.tracker.index, self.tracker.target
            aiming = self._calls > 0 and not self._complete_published
        now = rospy.get_rostime()
        self.path_pub.publish(self._path_msg(now, points))
        self.stops_pub.publish(self._stops_msg(now))
        if aiming:
            self._publish_target(now, target)
        rospy.loginfo('point_creator: line offset now %+.3f m (was %+.3f m): target %d moved '
                      '%.3f m, reference_path republished', offset_m, old, index,
                      math.hypot(target[0] - before[0], target[1] - before[1]))

    def _publish_target(self, stamp, target):
        msg = PointStamped()
        msg.header.stamp = stamp
        msg.header.frame_id = self.frame_id
        msg.point.x, msg.point.y = target
        self.target_pub.publish(msg)

    def _path_msg(self, stamp, points=None):
        """The track (``points``, default the tracker's: shifted by the line offset)."""
        msg = Path()
        msg.header.stamp = stamp
        msg.header.frame_id = self.frame_id
        if points is None:
            points = self.tracker.points
        for (x, y), yaw in zip(points, path_yaws(points)):
            pose = PoseStamped()
            pose.header = msg.header
            pose.pose.position.x = float(x)
            pose.pose.position.y = float(y)
            o = pose.pose.orientation
            o.x, o.y, o.z, o.w = yaw_to_quaternion(yaw)
            msg.poses.append(pose)
        return msg

    def _stops_msg(self, stamp):
        """The stops (corners, then the last point): a Path whose poses face into them."""
        msg = Path()
        msg.header.stamp = stamp
        msg.header.frame_id = self.frame_id
        for index, direction in self.tracker.stops:
            if direction is None:       # a one-point track: no end line, no approach cap
                continue
            pose = PoseStamped()
            pose.header = msg.header
            x, y = self.tracker.points[index]
            pose.pose.position.x, pose.pose.position.y = float(x), float(y)
            yaw = math.atan2(direction[1], direction[0])
            o = pose.pose.orientation
            o.x, o.y, o.z, o.w = yaw_to_quaternion(yaw)
            msg.poses.append(pose)
        return msg

    def _field_msg(self, stamp, path):
        """The drawing of a field track (rviz); an empty MarkerArray for any other track."""
        msg = MarkerArray()
        try:
            with open(path, encoding='utf-8', errors='replace') as f:
                drawing = field_drawing(f.read(), self.track.frame)
        except (OSError, ValueError) as e:
            rospy.logwarn(f'point_creator: {path}: the field header cannot be drawn: {e}')
            return msg
        for i, (kind, xy) in enumerate(drawing):
            m = Marker()
            m.header.stamp = stamp
            m.header.frame_id = self.frame_id
            m.ns, m.id = kind, i
            m.type, m.action = Marker.LINE_STRIP, Marker.ADD
            m.pose.orientation.w = 1.0
            rgba, width = FIELD_STYLE[kind]
            m.scale.x = width
            m.color = ColorRGBA(*rgba)
            m.points = [Point(float(x), float(y), 0.0) for x, y in xy]
            msg.markers.append(m)
        if drawing:
            rospy.loginfo('point_creator: field track: drawing %s on field_markers',
                          ', '.join(sorted({k for k, _ in drawing})))
        return msg

    def _datum_msg(self, stamp):
        msg = NavSatFix()
        msg.header.stamp = stamp
        msg.header.frame_id = self.frame_id
        msg.status.status = NavSatStatus.STATUS_FIX
        msg.status.service = NavSatStatus.SERVICE_GPS
        msg.latitude = self.track.frame.datum_lat
        msg.longitude = self.track.frame.datum_lon
        msg.altitude = 0.0
        msg.position_covariance_type = NavSatFix.COVARIANCE_TYPE_UNKNOWN
        return msg

    def _log_lock_on(self, lock, req):
        """Which point start_at nearest locked on to, and why (once, at the first call)."""
        n = len(self.tracker.points)
        if lock is None:
            rospy.logwarn('point_creator: start_at nearest: no track point ahead of the robot '
                          '(x %.3f, y %.3f, heading %.1f deg): every point\'s track direction '
                          'is more than 90 deg off; starting at point 0 as start_at first',
                          req.x, req.y, math.degrees(req.theta))
            return
        rospy.loginfo('point_creator: start_at nearest: locked on to point %d of %d: the '
                      'nearest (%.3f m) of the %d points whose track direction is within 90 '
                      'deg of the robot heading (x %.3f, y %.3f, heading %.1f deg; %.1f deg '
                      'off there)%s', lock.index, n, lock.distance_m, lock.candidates,
                      req.x, req.y, math.degrees(req.theta),
                      math.degrees(lock.heading_diff_rad),
                      f', point {lock.nearest} lay behind the robot' if lock.behind else '')

    def _handle_point(self, req):
        if not all(math.isfinite(v) for v in (req.x, req.y, req.theta)):
            rospy.logwarn_throttle(5.0, 'point: request pose is not finite (x=%s, y=%s, '
                                   'theta=%s); refused' % (req.x, req.y, req.theta))
            raise rospy.ServiceException(
                f'request pose must be finite, got x={req.x}, y={req.y}, theta={req.theta}')
        with self._lock:
            self._calls += 1
            locked_now, lock = self.tracker.lock_on_first_call(req.x, req.y, req.theta)
            if locked_now:
                self._log_lock_on(lock, req)
            before = self.tracker.index
            try:
                e = self.tracker.update(req.x, req.y, req.theta)
            except TrackComplete as done:
                if not self._complete_published:
                    self._complete_published = True
                    self.complete_pub.publish(Bool(data=True))
                    rospy.loginfo('point_creator: track complete (%s)', done)
                raise rospy.ServiceException(f'track complete: {done}') from None
            index = self.tracker.index
            tx, ty = self.tracker.target
        if index != before:
            rospy.logdebug('point_creator: target %d/%d (%.3f, %.3f)', index,
                           len(self.track.points_xy) - 1, tx, ty)
        if lock is not None:
            rospy.loginfo('point_creator: start_at nearest: first target point %d (%.3f, '
                          '%.3f) after the d_switch rule', index, tx, ty)
        self._publish_target(rospy.get_rostime(), (tx, ty))
        return GetPointResponse(x_e=e.x_e, y_e=e.y_e, theta_e=e.theta_e)

