"""point_creator: trajectory points for the controller (service ``point``).

Loads ``~waypoint_file`` (required), converts it to the ``map`` frame (datum
``~datum_lat``/``~datum_lon`` or the first waypoint), optionally resamples it to
``~d_traject`` metres, and publishes, latched, the whole track on ``reference_path``
(nav_msgs/Path), the datum on ``map_datum`` (sensor_msgs/NavSatFix) and ``track_complete``
(std_msgs/Bool, false at start). The ``point`` service (point_creator/GetPoint) runs the
authors' window algorithm (:class:`p2p_nav_core.control.trajectory.PointTracker`) for the request
pose, publishes the target on ``target_point`` and returns x_e, y_e (paper eq. 1) and
theta_e. At the end of the track the service fails and ``track_complete`` becomes true.
"""
import math
import sys
import threading

import rosgraph
import rospy
from geometry_msgs.msg import PointStamped, PoseStamped
from nav_msgs.msg import Path
from sensor_msgs.msg import NavSatFix, NavSatStatus
from std_msgs.msg import Bool

from p2p_nav_core.control.trajectory import (DEFAULT_ARRLENGTH, DEFAULT_D_E_SWITCH,
                                             DEFAULT_D_SWITCH_M, PointTracker, TrackComplete)
from p2p_nav_core.geo.angles import yaw_to_quaternion
from p2p_nav_core.geo.geodesy import GeodesyError
from p2p_nav_core.geo.waypoints import DEFAULT_MAX_GAP_M, WaypointError
from p2p_nav_runtime.master_watch import watch_node
from p2p_nav_runtime.params import REQUIRED, ParamError, Params
from point_creator.srv import GetPoint, GetPointResponse
from point_creator.track import load_map_track, path_yaws


class PointCreator:
    def __init__(self):
        params = Params(lambda n, d: rospy.get_param('~' + n, d))
        waypoint_file = params.string('waypoint_file', REQUIRED)
        arrlength = params.integer('arrlength', DEFAULT_ARRLENGTH, lo=1)
        d_switch = params.number('d_switch', DEFAULT_D_SWITCH_M, positive=True)
        d_e_switch = params.integer('d_e_switch', DEFAULT_D_E_SWITCH, lo=1)
        d_traject = params.number('d_traject', 0.0, nonnegative=True)
        max_gap_m = params.number('max_gap_m', DEFAULT_MAX_GAP_M, positive=True)
        self.frame_id = params.string('frame_id', 'map')
        has_lat, has_lon = rospy.has_param('~datum_lat'), rospy.has_param('~datum_lon')
        if has_lat != has_lon:
            raise ParamError('~datum_lat and ~datum_lon must be set together (or neither: '
                             'the first waypoint is the datum)')
        datum_lat = params.number('datum_lat', REQUIRED) if has_lat else None
        datum_lon = params.number('datum_lon', REQUIRED) if has_lon else None
        try:
            track = load_map_track(waypoint_file, datum_lat, datum_lon, d_traject, max_gap_m)
        except GeodesyError as e:
            raise ParamError(f'~datum_lat/~datum_lon: {e}') from None
        except WaypointError:
            raise
        except ValueError as e:      # resampling of a track without length
            raise ParamError(f'~waypoint_file {waypoint_file}: {e}') from None
        self.track = track
        self.tracker = PointTracker(track.points_xy, arrlength, d_switch, d_e_switch)
        self._lock = threading.Lock()
        self._complete_published = False

        self.path_pub = rospy.Publisher('reference_path', Path, queue_size=1, latch=True)
        self.datum_pub = rospy.Publisher('map_datum', NavSatFix, queue_size=1, latch=True)
        self.complete_pub = rospy.Publisher('track_complete', Bool, queue_size=1, latch=True)
        self.target_pub = rospy.Publisher('target_point', PointStamped, queue_size=10)
        now = rospy.get_rostime()
        self.path_pub.publish(self._path_msg(now))
        self.datum_pub.publish(self._datum_msg(now))
        self.complete_pub.publish(Bool(data=False))
        self.service = rospy.Service('point', GetPoint, self._handle_point)
        rospy.loginfo('point_creator: %d points from %s (%d in the file, d_traject %g m), '
                      'datum %.9f, %.9f; arrlength %d, d_switch %g m, d_e_switch %d',
                      len(track.points_xy), track.source, track.n_file_points, d_traject,
                      track.frame.datum_lat, track.frame.datum_lon, arrlength, d_switch,
                      d_e_switch)

    def _path_msg(self, stamp):
        msg = Path()
        msg.header.stamp = stamp
        msg.header.frame_id = self.frame_id
        for (x, y), yaw in zip(self.track.points_xy, path_yaws(self.track.points_xy)):
            pose = PoseStamped()
            pose.header = msg.header
            pose.pose.position.x = float(x)
            pose.pose.position.y = float(y)
            o = pose.pose.orientation
            o.x, o.y, o.z, o.w = yaw_to_quaternion(yaw)
            msg.poses.append(pose)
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

    def _handle_point(self, req):
        if not all(math.isfinite(v) for v in (req.x, req.y, req.theta)):
            rospy.logwarn_throttle(5.0, 'point: request pose is not finite (x=%s, y=%s, '
                                   'theta=%s); refused' % (req.x, req.y, req.theta))
            raise rospy.ServiceException(
                f'request pose must be finite, got x={req.x}, y={req.y}, theta={req.theta}')
        with self._lock:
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
        msg = PointStamped()
        msg.header.stamp = rospy.get_rostime()
        msg.header.frame_id = self.frame_id
        msg.point.x, msg.point.y = tx, ty
        self.target_pub.publish(msg)
        return GetPointResponse(x_e=e.x_e, y_e=e.y_e, theta_e=e.theta_e)


def main():
    rospy.init_node('point_creator')
    try:
        PointCreator()
        watch_node(rospy, rosgraph.get_master_uri())
    except (ParamError, WaypointError) as e:
        rospy.logfatal('point_creator: %s', e)
        sys.exit(1)
    rospy.spin()
