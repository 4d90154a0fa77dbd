"""odometry_source node: Kalman filter (paper eqs. 6-9) + path-tracking controller (eq. 5).

The cycle itself is ROS-free, :class:`p2p_nav_core.control.autopilot.Autopilot`, which the
ROS-free closed loop (p2p_nav_core.sim.closed_loop) runs too; this node feeds it its
messages and service answers, publishes what it decides and logs through rospy.

Subscribes ``fix`` (sensor_msgs/NavSatFix), ``vel`` (geometry_msgs/TwistStamped,
east/north), ``map_datum`` (latched NavSatFix: origin of the map frame; nothing is
controlled before it is known), ``track_complete`` (std_msgs/Bool, point_creator's
end-of-track signal), ``stop_topic`` (std_msgs/Bool) and ``teleop_lock`` (std_msgs/Bool:
while true teleop drives, drive_controller does not hear cmd_vel, and this node holds its
command at zero with the controller reset, so the hand-back starts from the current error).
Calls ``Angle`` (imu_driver/Angle) and ``point`` (point_creator/GetPoint) every cycle
through persistent proxies with a timeout. Publishes ``cmd_vel`` (geometry_msgs/Twist) every
cycle, ``odom`` (nav_msgs/Odometry map -> base_link) and TF map -> base_link, and
``run_status`` (odometry_source/RunStatus, latched, every 0.5 s: state, station, cross-track
error, ETA; scripts/watch_run prints it) with its rviz text on ``run_status_marker``;
/diagnostics (control: the loop's period, why it stops).

Each cycle at ~rate_hz the estimate (:class:`p2p_nav_core.estimation.estimator.
PoseEstimator`) is brought to now: a new fix and velocity are fused at their header stamps
(the filter goes back to the cycle before the stamp and replays; see that module), the
heading from Angle now; then point is called with the estimated pose and the controller runs
with the interval measured since its previous cycle. The command is zero while there is no
map datum, no valid fix (status < 0, NaN, older than ~fix_timeout_s), a service fails or
times out, stop_topic or teleop_lock is true, or the track is complete; the filter is reset
after a fix loss and re-initialised from the next fix + Angle. Every cycle that does not
track also resets the controller (its integrator and previous error), and so does a change
of gains or controller: a resume starts from the current error alone.

Parameters: :mod:`odometry_source.config` (defaults = config/robot.yaml, docs/interfaces.md).
The controller and its gains can be changed live with dynamic_reconfigure
(``cfg/OdometrySource.cfg``, generated from the controllers: ``rosrun dynamic_reconfigure
dynparam set /odometry_source k2 0.2``): a value out of its range is refused, the change
takes effect at the next cycle and resets the controller.

Fix gate: a fix whose squared Mahalanobis distance from the prediction at its stamp exceeds
~gate_chi2 is dropped; the fix timeout counts from the last accepted fix, so the robot stops
~fix_timeout_s after the last good one. After ~max_rejected_s of rejections the filter
re-initialises from the next fix, and the command stays zero until ~consistent_fixes fixes
in a row pass the gate.

Deadline rule: a command is held by drive_controller until the next cycle, so the node
stops at the last cycle before a deadline (fix age + one period > ~fix_timeout_s), not at
the first cycle after it.

End of track: point_creator publishes track_complete true (latched) before it answers the
last call with a failure; a failed point call is taken as the end when track_complete comes
within :data:`COMPLETE_GRACE_S`, as a service failure otherwise.
"""
import math
import threading
import time

import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped, Twist, TwistStamped
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import NavSatFix
from std_msgs.msg import Bool, String
from visualization_msgs.msg import Marker

from imu_driver.srv import Angle, AngleRequest
from reach_rs_driver.msg import GnssStatus
from odometry_source.config import read_config, read_controller
from p2p_nav_core.control import make_controller
from p2p_nav_core.control.autopilot import (ZERO, Autopilot, CallFailed, GpsFix, GpsVelocity,
                                            TrackDone)
from p2p_nav_core.control.path import PathTracker
from p2p_nav_core.control.kinematics import DAC_GAIN_PER_MPS, DAC_OFFSET
from p2p_nav_core.control.pivot import PivotTurn
from p2p_nav_core.control.trajectory import end_direction
from p2p_nav_core.estimation.estimator import PoseEstimator
from p2p_nav_core.estimation.fix_gate import FixGate
from p2p_nav_core.estimation.fix_policy import FixTypePolicy
from p2p_nav_core.estimation.heading_bias import HeadingBiasEstimator
from p2p_nav_core.estimation.imu import ImuInvalid, yaw_from_quaternion
from p2p_nav_core.estimation.measurements import body_velocity, fix_type, odom_covariances
from p2p_nav_core.geo.polyline import Polyline
from p2p_nav_core.geo.angles import yaw_to_quaternion
from p2p_nav_core.geo.geodesy import GeodesyError, LocalFrame
from odometry_source.cfg import OdometrySourceConfig
from odometry_source.msg import RunStatus
from p2p_nav_runtime import diagnostics
from p2p_nav_runtime.params import ParamError, Params
from p2p_nav_runtime.reconfigure import StrictServer
from p2p_nav_runtime.timed_service import ServiceFailed, TimedService
from point_creator.srv import GetPoint, GetPointRequest

REASON_LOG_PERIOD_S = 5.0       # a persisting zero-command reason is repeated this often
TELEOP_REASON = 'teleop has control (teleop_lock)'
INFO_REASONS = ('waiting for map_datum', 'waiting for a GPS fix', 'track complete',
                'waiting for ', 'stop_topic', TELEOP_REASON)
COMPLETE_GRACE_S = 0.02         # wait this long for track_complete after a failed point call
STATUS_PERIOD_S = 0.5           # run_status and its marker
STATUS_SPEED_ALPHA = 0.05       # the ETA's speed: an average over about 1 s of cycles
STATUS_MIN_SPEED_MPS = 0.05     # slower: no ETA


def status_marker(status, x, y):
    """An rviz text above the robot: fix type, progress, cross-track error, ETA, state."""
    m = Marker()
    m.header = status.header
    m.ns, m.id = 'run_status', 0
    m.type, m.action = Marker.TEXT_VIEW_FACING, Marker.ADD
    m.pose.position.x, m.pose.position.y, m.pose.position.z = x, y, 1.0
    m.pose.orientation.w = 1.0
    m.scale.z = 0.35
    m.color.r = m.color.g = m.color.b = m.color.a = 1.0
    parts = [status.fix_type]
    if math.isfinite(status.fraction):
        parts.append(f'{100.0 * status.fraction:.0f} %')
    if math.isfinite(status.cross_track_m):
        parts.append(f'{status.cross_track_m:+.2f} m')
    if math.isfinite(status.eta_s):
        parts.append(f'ETA {status.eta_s:.0f} s')
    state = status.state + (f': {status.reason}' if status.state == 'stopped' else '')
    m.text = ' | '.join(parts) + '\n' + state
    m.lifetime = rospy.Duration(2.0 * STATUS_PERIOD_S)
    return m


# the policy's fix types as the operator reads them (run_status, diagnostics)
FIX_TYPE_NAMES = {'rtk_fixed': 'RTK fixed', 'rtk_float': 'RTK float', 'dgps': 'DGPS',
                  'single': 'single', 'none': 'none', 'dead_reckoning': 'dead reckoning',
                  'other': 'other'}


class RospyLog:
    """The Autopilot's log, through rospy.

    Its throttled warnings are throttled per kind here: rospy throttles per calling line,
    which would be this class's one line for all of them."""

    def __init__(self):
        self._last = {}             # kind -> ROS time (s) it was last logged

    info = staticmethod(rospy.loginfo)
    warn = staticmethod(rospy.logwarn)
    debug = staticmethod(rospy.logdebug)

    def warn_throttle(self, kind, period_s, text):
        """``text`` at most once per ``period_s`` of ROS time for each ``kind``."""
        now = rospy.get_rostime().to_sec()
        last = self._last.get(kind)
        if last is None or not 0.0 <= now - last < period_s:
            self._last[kind] = now
            rospy.logwarn(text)


class InjectedFault(Exception):
    """The test hook's error (``~fault_injection``): a bug the runner must catch."""


class OdometrySourceNode:
    """Estimate the pose, ask for the target, command the robot; zero when unsure."""

    def __init__(self, runtime):
        self.cfg = cfg = read_config(runtime.params)
        self.period_s = cfg.period_s
        gate = FixGate(cfg.gate_chi2, cfg.max_rejected_s, cfg.consistent_fixes)
        self.estimator = PoseEstimator(cfg.kalman_model, cfg.process_noise, gate, self.period_s,
                                       history_s=max(1.0, cfg.fix_timeout_s + 2 * self.period_s),
                                       antenna=(cfg.antenna_x_m, cfg.antenna_y_m))
        self.fix_policy = FixTypePolicy(cfg.on_float, cfg.on_dgps, cfg.on_single,
                                        cfg.float_speed_mps, cfg.fix_type_hold_s)
        dead_band_mps = -DAC_OFFSET / DAC_GAIN_PER_MPS
        for name in ('float_speed_mps', 'end_speed_mps'):
            if getattr(cfg, name) <= dead_band_mps:
                rospy.logwarn(f'odometry_source: ~{name} {getattr(cfg, name):g} m/s is in the '
                              f'DAC dead band of the authors\' fit ({dead_band_mps:.2f} m/s): '
                              f'a straight wheel command that slow does not turn the wheels')
        self.gate = gate
        self.pivot = PivotTurn(cfg.pivot_enter_rad, cfg.pivot_exit_rad, cfg.pivot_omega_radps,
                               cfg.pivot_max_omega_radps)
        self.heading_bias = (HeadingBiasEstimator(cfg.heading_bias_time_constant_s,
                                                  max_bias_rad=cfg.heading_bias_max_rad)
                             if cfg.heading_bias_time_constant_s > 0.0 else None)
        self.controller_name, self._gains = cfg.controller, dict(cfg.gains)

        self._lock = threading.Lock()
        # the cycle itself, ROS-free: the ROS-free closed loop runs the same class
        self.autopilot = Autopilot(
            self.estimator, gate, make_controller(cfg.controller, **cfg.gains), self.pivot,
            self.fix_policy, self.heading_bias, period_s=self.period_s,
            fix_timeout_s=cfg.fix_timeout_s, end_decel_mps2=cfg.end_decel_mps2,
            end_speed_mps=cfg.end_speed_mps, max_lateral_accel_mps2=cfg.max_lateral_accel_mps2,
            max_turn_rate_radps=cfg.max_turn_rate_radps,
            curvature_preview_s=cfg.curvature_preview_s, log=RospyLog(), lock=self._lock,
            authors_axes=cfg.authors_axes, authors_pose=cfg.authors_pose,
            authors_omega=cfg.authors_omega)
        self._fix = None            # (msg, receipt time)
        self._fix_new = False
        self._vel = None
        self._vel_new = False
        self._gnss = None           # (reach_rs_driver/GnssStatus, receipt time)
        self._frame = None          # LocalFrame of the map datum
        self._datum = None
        self._complete = False
        self._complete_event = threading.Event()
        self._stopped = False
        self._teleop = False        # teleop_lock
        self._inject = None         # a pending injected fault (test hook)
        self._reason = 'starting'
        self._reason_logged = rospy.Time(0)
        self._datum_changed = False
        self._shutting_down = False
        self._cmd_lock = threading.Lock()   # the shutdown's zero command is the last one

        self.cmd_pub = rospy.Publisher('cmd_vel', Twist, queue_size=1)
        self.odom_pub = rospy.Publisher('odom', Odometry, queue_size=5)
        self.tf_pub = tf2_ros.TransformBroadcaster() if cfg.publish_tf else None
        self.angle_srv = TimedService('Angle', Angle, cfg.service_timeout_s)
        self.point_srv = TimedService('point', GetPoint, cfg.service_timeout_s)
        # tcp_nodelay: a fix (or its loss) is not held back by Nagle's algorithm
        rospy.Subscriber('fix', NavSatFix, self._on_fix, queue_size=5, tcp_nodelay=True)
        rospy.Subscriber('vel', TwistStamped, self._on_vel, queue_size=5, tcp_nodelay=True)
        rospy.Subscriber('gnss_status', GnssStatus, self._on_gnss, queue_size=5,
                         tcp_nodelay=True)
        rospy.Subscriber('map_datum', NavSatFix, self._on_datum, queue_size=1)
        rospy.Subscriber('track_complete', Bool, self._on_complete, queue_size=1)
        rospy.Subscriber('stop_topic', Bool, self._on_stop, queue_size=10, tcp_nodelay=True)
        rospy.Subscriber('teleop_lock', Bool, self._on_teleop_lock, queue_size=10)
        if cfg.authors_pose:
            rospy.logwarn('odometry_source: ~authors_pose is on: point is asked with the last '
                          'fix on the authors\' single-precision UTM grid (0.5 m of northing), '
                          'not the estimate (reproducing their runs, never for driving)')
        if cfg.authors_omega:
            rospy.logwarn('odometry_source: ~authors_omega is on: the controller sees a turn '
                          'rate of 0, as the authors\' imu_driver answered the gyro\'s pitch '
                          'rate, about 0 (reproducing their runs, never for driving)')
        if cfg.fault_injection:
            rospy.Subscriber('~inject_fault', String, self._on_inject, queue_size=1)
            rospy.logwarn('odometry_source: ~fault_injection is on: a message on %s makes '
                          'the next cycle raise (a test hook)', rospy.resolve_name('~inject_fault'))
        self._config = None         # the dynamic_reconfigure configuration in force
        self._period = diagnostics.PeriodMeter()
        self._cycle_time = diagnostics.DurationMeter()     # wall time of a cycle's work
        self._gps_fix = (None, None)        # (NavSatFix, its GpsFix): one per message
        self._snapshot = None       # (x, y, speed, position sigma) of the last estimate
        self._fix_type = 'unknown'
        self._speed_ema = 0.0
        self._track = None          # Polyline of reference_path
        self._path_lock = threading.Lock()      # _track, _stops and the path change together
        self._stops = None          # point_creator's stop_points: [(x, y, dir x, dir y)]
        self._path_stops = None     # until they come: reference_path's end (_on_path)
        self.status_pub = rospy.Publisher('run_status', RunStatus, queue_size=1, latch=True)
        self.marker_pub = rospy.Publisher('run_status_marker', Marker, queue_size=1)
        rospy.Subscriber('reference_path', Path, self._on_path, queue_size=1)
        rospy.Subscriber('stop_points', Path, self._on_stops, queue_size=1)
        self.diagnostics = diagnostics.start(runtime, rospy.resolve_name('cmd_vel'),
                                             [('control', self._diagnose)])
        self.timer = runtime.timer(self.period_s, self._on_timer)
        self.status_timer = runtime.timer(STATUS_PERIOD_S, self._publish_status)
        # live tuning: rosrun dynamic_reconfigure dynparam set /odometry_source k2 0.2
        self.reconfigure = StrictServer(OdometrySourceConfig, self._on_reconfigure, rospy)
        rospy.loginfo('odometry_source: controller %s %s, Kalman model %s, Q %s, %.1f Hz, '
                      'fix timeout %.2f s, service timeout %.2f s, fix gate chi2 %g '
                      '(re-init after %.2f s of rejections, %d consistent fixes to start), '
                      'fixes fused %s', cfg.controller, self._gains, cfg.kalman_model,
                      list(cfg.process_noise), cfg.rate_hz, cfg.fix_timeout_s,
                      cfg.service_timeout_s, gate.chi2, gate.max_rejected_s,
                      gate.consistent_fixes,
                      'at their stamps' if self.estimator.fuse_at_stamps else 'at the cycle')

    # --- parameters -----------------------------------------------------------------
    def _on_reconfigure(self, config, _level):
        """dynamic_reconfigure: the controller and its gains, checked as at start-up (the
        ranges were checked by the server); a change takes effect at the next cycle and
        resets the controller. Returns the configuration in force (the old one when the
        change is refused)."""
        try:
            name, gains = read_controller(Params(lambda n, d: config.get(n, d)))
        except ParamError as e:
            rospy.logwarn(f'odometry_source: refused the new controller parameters: {e}; '
                          f'keeping {self.controller_name} {self._gains}')
            return self._config if self._config is not None else config
        if name != self.controller_name or gains != self._gains:
            with self._lock:
                ap = self.autopilot
                if name != self.controller_name:
                    ap.controller = make_controller(name, **gains)
                else:
                    ap.controller.set_params(**gains)
                ap.controller.reset()
                ap.controller_changed()
                self.controller_name, self._gains = name, dict(gains)
            rospy.loginfo('odometry_source: controller now %s %s (state reset)', name, gains)
        self._config = config
        return config

    # --- callbacks: store only ------------------------------------------------------
    def _on_fix(self, msg):
        with self._lock:
            self._fix = (msg, rospy.get_rostime())
            self._fix_new = True

    def _on_vel(self, msg):
        with self._lock:
            self._vel = (msg, rospy.get_rostime())
            self._vel_new = True

    def _on_gnss(self, msg):
        with self._lock:
            self._gnss = (msg, rospy.get_rostime())

    def _on_datum(self, msg):
        key = (msg.latitude, msg.longitude)
        if key == self._datum:
            return
        try:
            frame = LocalFrame(msg.latitude, msg.longitude)
        except (GeodesyError, ValueError) as e:
            rospy.logwarn_throttle(5.0, f'odometry_source: ignoring invalid map_datum: {e}')
            return
        with self._lock:
            changed = self._frame is not None
            self._frame, self._datum = frame, key
            self._datum_changed = changed       # the timer resets the filter
        rospy.loginfo('odometry_source: map datum lat %.8f lon %.8f%s', key[0], key[1],
                      ' (changed: filter reset)' if changed else '')

    def _on_complete(self, msg):
        with self._lock:
            self._complete = bool(msg.data)
        if msg.data:
            self._complete_event.set()
        else:
            self._complete_event.clear()

    def _on_path(self, msg):
        pts = [(p.pose.position.x, p.pose.position.y) for p in msg.poses]
        try:
            track = Polyline(pts)
        except ValueError as e:
            rospy.logwarn(f'odometry_source: reference_path unusable for the run status: {e}')
            return
        # the stop to slow down for until point_creator's stop_points come (_stop_ahead):
        # the last point, facing along the track's end direction
        d = end_direction(track.points)
        end = track.points[-1]
        self._path_stops = None if d is None else [(end[0], end[1], d[0], d[1])]
        # the path around the robot for the controllers that steer by it (pure pursuit,
        # Stanley, smc_i, MPC) and for the curvature speed cap; replaced whole, under the
        # lock _on_stops takes too (each subscription has its own thread)
        with self._path_lock:
            self._track = track
            self.autopilot.path = self._path_tracker(track.points, self._stops)
            if self._stops is None:
                self.autopilot.stops = self._path_stops

    def _on_stops(self, msg):
        stops = []
        for p in msg.poses:
            o = p.pose.orientation
            try:
                yaw = yaw_from_quaternion(o.w, o.x, o.y, o.z)
            except ImuInvalid as e:
                rospy.logwarn(f'odometry_source: stop_points unusable, ignored: {e}')
                return
            stops.append((p.pose.position.x, p.pose.position.y, math.cos(yaw), math.sin(yaw)))
        with self._path_lock:
            self._stops = self.autopilot.stops = stops
            if self._track is not None:
                self.autopilot.path = self._path_tracker(self._track.points, stops)

    @staticmethod
    def _path_tracker(points, stops):
        """A PathTracker of reference_path split at point_creator's stops (when known)."""
        return PathTracker(points, stops_xy=[(s[0], s[1]) for s in stops or ()])

    def _on_stop(self, msg):
        with self._lock:
            self._stopped = bool(msg.data)

    def _on_teleop_lock(self, msg):
        with self._lock:
            self._teleop = bool(msg.data)

    def _on_inject(self, msg):
        with self._lock:
            self._inject = msg.data or 'fault'

    # --- the cycle ------------------------------------------------------------------
    def _on_timer(self, _event):
        if self._shutting_down or rospy.is_shutdown():
            return
        start = time.perf_counter()
        try:
            self._run_cycle()
        except Exception:  # noqa: BLE001 -- re-raised unless the node is stopping
            # a cycle that was running when the shutdown began meets closed publishers and
            # services: the safe output is already written, this is no bug
            if self._shutting_down or rospy.is_shutdown():
                return
            raise
        self._cycle_time.add(time.perf_counter() - start)

    def _run_cycle(self):
        now = rospy.get_rostime()
        self._period.tick(now.to_sec())
        with self._lock:
            fix, fix_new, self._fix_new = self._fix, self._fix_new, False
            vel, vel_new, self._vel_new = self._vel, self._vel_new, False
            gnss = self._gnss
            frame, complete = self._frame, self._complete
            stopped = ('stop_topic is true' if self._stopped else
                       TELEOP_REASON if self._teleop else '')
            datum_changed, self._datum_changed = self._datum_changed, False
            inject, self._inject = self._inject, None
        if inject is not None:
            raise InjectedFault(f'injected by ~inject_fault: {inject}')
        if datum_changed:
            self.estimator.reset()
            if self.heading_bias is not None:
                self.heading_bias.reset_history()     # its fixes were in the old frame
        ap = self.autopilot
        cmd, reason = ap.cycle(
            now.to_sec(), frame, self._as_gps_fix(fix), fix_new,
            self._as_gps_velocity(vel) if vel_new else None, self._angle, self._point,
            stopped, complete,
            None if gnss is None else (gnss[0].fix_type, gnss[1].to_sec()),
            on_estimate=lambda: self._publish_estimate(now))
        if reason:
            # a pivot stopped by a fault resumes after it; one stopped by teleop does not
            # (the operator may have driven elsewhere)
            ap.reset(resume_pivot=reason != TELEOP_REASON)
        with self._cmd_lock:
            if self._shutting_down:
                return
            self._publish_cmd(cmd)
        self.estimator.set_command(now.to_sec(), cmd)
        if ap.policy_type is not None:
            self._fix_type = FIX_TYPE_NAMES.get(ap.policy_type, ap.policy_type)
        elif fix is not None:
            m = fix[0]
            self._fix_type = fix_type(m.status.status, m.position_covariance,
                                      m.position_covariance_type)
        if self.estimator.initialized:
            s = self.estimator.x
            speed = math.hypot(s[1], s[3])
            self._speed_ema += STATUS_SPEED_ALPHA * (speed - self._speed_ema)
            pv = self.estimator.P
            # one tuple, replaced whole: the status and diagnostics timers read it in their
            # threads and never see the estimator half-reset by a fault
            self._snapshot = (float(s[0]), float(s[2]), speed,
                              math.sqrt(pv[0, 0] + pv[2, 2]))
        else:
            self._snapshot = None
        if reason != self._reason or (
                reason and (now - self._reason_logged).to_sec() >= REASON_LOG_PERIOD_S):
            log = rospy.loginfo if not reason or reason.startswith(INFO_REASONS) \
                else rospy.logwarn
            log(f'odometry_source: zero command: {reason}' if reason
                else 'odometry_source: tracking')
            self._reason_logged = now
        changed = reason != self._reason
        self._reason = reason
        if changed:
            self.diagnostics.force_update()     # why it stopped shows at once

    def _as_gps_fix(self, fix):
        """The Autopilot's GpsFix of a stored (NavSatFix, receipt), or None.

        The same object for the same message: the cycle converts each fix once."""
        if fix is None:
            return None
        msg, receipt = fix
        if self._gps_fix[0] is not msg:
            self._gps_fix = (msg, GpsFix(
                msg.header.stamp.to_sec(), receipt.to_sec(), msg.status.status, msg.latitude,
                msg.longitude, tuple(msg.position_covariance), msg.position_covariance_type))
        return self._gps_fix[1]

    @staticmethod
    def _as_gps_velocity(vel):
        """The Autopilot's GpsVelocity of a stored (TwistStamped, receipt), or None."""
        if vel is None:
            return None
        msg, receipt = vel
        return GpsVelocity(msg.header.stamp.to_sec(), receipt.to_sec(), msg.twist.linear.x,
                           msg.twist.linear.y)

    def _angle(self):
        """imu_driver's Angle answer; CallFailed when the call fails."""
        try:
            return self.angle_srv.call(AngleRequest())
        except ServiceFailed as e:
            raise CallFailed(str(e)) from e

    def _point(self, x, y, theta):
        """point_creator's eq. 1 errors for the pose.

        TrackDone when the call fails because the track is complete (track_complete comes
        within COMPLETE_GRACE_S), CallFailed when it fails otherwise."""
        try:
            return self.point_srv.call(GetPointRequest(x=x, y=y, theta=theta))
        except ServiceFailed as e:
            if self._complete_event.wait(COMPLETE_GRACE_S):
                raise TrackDone() from e
            raise CallFailed(str(e)) from e

    # --- output ---------------------------------------------------------------------
    def _publish_cmd(self, cmd):
        t = Twist()
        t.linear.x, t.angular.z = cmd
        self.cmd_pub.publish(t)

    def _publish_estimate(self, now):
        s = self.estimator.x
        theta = float(s[4])
        q = yaw_to_quaternion(theta)
        odom = Odometry()
        odom.header.stamp = now
        odom.header.frame_id = self.cfg.map_frame
        odom.child_frame_id = self.cfg.base_frame
        p = odom.pose.pose
        p.position.x, p.position.y = float(s[0]), float(s[2])
        p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = q
        fwd, left = body_velocity(s[1], s[3], theta)
        odom.twist.twist.linear.x, odom.twist.twist.linear.y = fwd, left
        odom.twist.twist.angular.z = float(s[5])
        odom.pose.covariance, odom.twist.covariance = odom_covariances(self.estimator.P, theta)
        self.odom_pub.publish(odom)
        if self.tf_pub is not None:
            tf = TransformStamped()
            tf.header = odom.header
            tf.child_frame_id = self.cfg.base_frame
            tf.transform.translation.x, tf.transform.translation.y = p.position.x, p.position.y
            tf.transform.rotation = p.orientation
            self.tf_pub.sendTransform(tf)

    # --- status ---------------------------------------------------------------------
    def _state(self, reason):
        if not reason:
            return 'driving'
        if reason.startswith('track complete'):
            return 'complete'
        if reason.startswith(('waiting for', 'starting')):
            return 'waiting'
        return 'stopped'

    def _diagnose(self, stat):
        """control: OK while tracking or at the end of the track, WARN while waiting (for
        the datum, a fix, consistent fixes) or held by stop_topic, ERROR when a fault zeroes
        the command; the loop's period, the reason, gate rejections, the estimate's sigma."""
        reason = self._reason
        state = self._state(reason)
        if state in ('driving', 'complete'):
            stat.summary(diagnostics.OK, 'tracking' if state == 'driving' else reason)
        elif state == 'waiting' or reason.startswith(('stop_topic', TELEOP_REASON)):
            stat.summary(diagnostics.WARN, reason)
        else:
            stat.summary(diagnostics.ERROR, reason)
        p50, p99, worst = self._period.stats()
        stat.add('loop period p50 / p99 / max (ms)',
                 f'{1e3 * p50:.1f} / {1e3 * p99:.1f} / {1e3 * worst:.1f}')
        p50, p99, worst = self._cycle_time.stats()
        stat.add('cycle time p50 / p99 / max (ms)',
                 f'{1e3 * p50:.2f} / {1e3 * p99:.2f} / {1e3 * worst:.2f}')
        stat.add('zero-command reason', reason)
        cap, why, _ = self.autopilot.speed_cap
        stat.add('speed cap (m/s)', f'{cap:.2f}: {why}' if cap < float('inf') else 'none')
        stat.add('fixes rejected by the gate', self.gate.rejected_total)
        stat.add('fixes accepted', self.gate.accepted_total)
        snap = self._snapshot
        stat.add('position sigma (m)', f'{snap[3]:.3f}' if snap is not None else '')
        stat.add('fix type', self._fix_type)
        est = self.heading_bias
        stat.add('IMU heading bias (deg, from the GPS course)',
                 f'{math.degrees(est.bias_rad):+.2f} ({est.updates} chords)' if est is not None
                 else 'not estimated')
        stat.add('turning in place', 'yes' if self.pivot.active else 'no')
        stat.add('controller', f'{self.controller_name} {self._gains}')
        return stat

    def _publish_status(self, _event):
        """run_status (latched) and its rviz marker: state, station, cross-track, ETA."""
        reason, snap, track = self._reason, self._snapshot, self._track
        msg = RunStatus()
        msg.header.stamp = rospy.get_rostime()
        msg.header.frame_id = self.cfg.map_frame
        msg.state, msg.reason = self._state(reason), reason
        msg.fix_type, msg.controller = self._fix_type, self.controller_name
        nan = float('nan')
        msg.station_m = msg.cross_track_m = msg.eta_s = msg.speed_mps = nan
        msg.track_length_m = track.length_m if track is not None else nan
        msg.fraction = nan
        if snap is not None:
            msg.speed_mps = snap[2]
            if track is not None:
                p = track.project(snap[0], snap[1])
                msg.station_m = min(max(p.along_track_m, 0.0), track.length_m)
                msg.cross_track_m = p.cross_track_m
                msg.fraction = msg.station_m / track.length_m
                if self._speed_ema > STATUS_MIN_SPEED_MPS:
                    msg.eta_s = (track.length_m - msg.station_m) / self._speed_ema
        self.status_pub.publish(msg)
        if snap is not None:
            self.marker_pub.publish(status_marker(msg, snap[0], snap[1]))

    def safe_output(self):
        """Zero on cmd_vel as the last command (on shutdown and on an unexpected error)."""
        with self._cmd_lock:        # waits for a cycle publishing its command right now
            self._shutting_down = True
            try:
                self._publish_cmd(ZERO)
            except rospy.ROSException:
                pass

    def close(self):
        self.timer.shutdown()
        self.status_timer.shutdown()
        g = self.gate
        rospy.loginfo('odometry_source: fix gate: %d fixes accepted (largest d^2 %.2f, gate '
                      '%.2f), %d rejected', g.accepted_total, g.max_accepted_nis, g.chi2,
                      g.rejected_total)
        self.angle_srv.close()
        self.point_srv.close()
