"""odometry_source node: Kalman filter (paper eqs. 6-9) + path-tracking controller (eq. 5).

Subscribes ``fix`` (sensor_msgs/NavSatFix), ``vel`` (geometry_msgs/TwistStamped, east/north),
``map_datum`` (latched NavSatFix: origin of the map frame; nothing is controlled before it is
known) and ``track_complete`` (std_msgs/Bool). Calls ``Angle`` (imu_driver/Angle) and
``point`` (point_creator/GetPoint) every cycle through persistent proxies with a timeout.
Publishes ``cmd_vel`` (geometry_msgs/Twist) every cycle, ``odom`` (nav_msgs/Odometry
map -> base_link) and TF map -> base_link.

Each cycle at ~rate_hz: predict with the last command, update with the measurements that
arrived since the previous cycle (fix, vel) and the Angle response, call point with the
estimated pose, run the controller, publish. The command is zero while there is no map
datum, no valid fix (status < 0, NaN, older than ~fix_timeout_s), a service fails or times
out, or the track is complete; the filter is reset after a fix loss and re-initialised from
the next fix + Angle.

Parameters (docs/interfaces.md): ~rate_hz (20), ~controller (smc), the controller's gains
(smc: ~k1 0.2, ~k2 0.12, ~k3 0.0, ~vr 0.3; re-read every second, so they can be changed
live with rosparam set), ~kalman_model (cv or paper; default p2p_nav_core.estimation.kalman.
DEFAULT_MODEL), ~process_noise (6 per-cycle variances,
p2p_nav_core.estimation.measurements.DEFAULT_PROCESS_NOISE),
~fix_timeout_s (0.5), ~service_timeout_s (0.2), ~gate_chi2 (18.42; 0 = no gate),
~max_rejected_s (1.0), ~consistent_fixes (3), ~map_frame (map), ~base_frame (base_link),
~publish_tf (true).

Fix gate: a fix whose squared Mahalanobis distance from the prediction exceeds ~gate_chi2
is dropped (a jump far outside its covariance); the fix timeout counts from the last
accepted fix, so the robot stops ~fix_timeout_s after the last good one. After
~max_rejected_s of rejections the filter re-initialises from the next fix, and the
command stays zero until ~consistent_fixes fixes in a row pass the gate.

Deadline rule: a command is held by drive_controller until the next cycle, so the node
stops at the last cycle before a deadline (fix age + one period > ~fix_timeout_s), not at
the first cycle after it.
"""
import concurrent.futures
import math
import sys
import threading

import numpy as np
import rosgraph
import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped, Twist, TwistStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import NavSatFix
from std_msgs.msg import Bool

from imu_driver.srv import Angle, AngleRequest
from point_creator.srv import GetPoint, GetPointRequest
from p2p_nav_core.control import ControlInput, make_controller
from p2p_nav_core.estimation.kalman import DEFAULT_MODEL, MODELS, PoseKalman
from p2p_nav_core.geo.geodesy import GeodesyError, LocalFrame
from p2p_nav_runtime.master_watch import watch_node
from p2p_nav_runtime.params import ParamError, Params

from p2p_nav_core.estimation.fix_gate import DEFAULT_GATE_CHI2, FixGate
from p2p_nav_core.estimation.measurements import (DEFAULT_PROCESS_NOISE, DEFAULT_VEL_VARIANCE_M2PS2,
                                                  angle_variances, body_velocity, fix_covariance,
                                                  fix_problem, odom_covariances, process_noise)
from p2p_nav_core.geo.angles import yaw_to_quaternion

MAX_PREDICT_DT_S = 1.0          # a longer gap (stalled timer) is predicted as this
PARAM_REREAD_S = 1.0
REASON_LOG_PERIOD_S = 5.0       # a persisting zero-command reason is repeated this often
INFO_REASONS = ('waiting for map_datum', 'waiting for a GPS fix', 'track complete',
                'waiting for ')


class ServiceFailed(Exception):
    pass


class TimedService:
    """A persistent service proxy whose calls give up after ``timeout_s``.

    rospy calls cannot time out by themselves; the call runs in a worker thread. After a
    timeout or an error the connection is closed and re-opened on the next call.
    """

    def __init__(self, name, srv_type, timeout_s):
        self.name, self.srv_type, self.timeout_s = name, srv_type, timeout_s
        self._proxy = None
        self._pool = concurrent.futures.ThreadPoolExecutor(max_workers=1)

    def call(self, req):
        if self._proxy is None:
            self._proxy = rospy.ServiceProxy(self.name, self.srv_type, persistent=True)
        future = self._pool.submit(self._proxy.call, req)
        try:
            return future.result(timeout=self.timeout_s)
        except concurrent.futures.TimeoutError:
            self._drop(abandon_worker=True)
            raise ServiceFailed(f'{self.name}: no answer within {self.timeout_s:g} s') from None
        except (rospy.ServiceException, rospy.ROSException, OSError) as e:
            self._drop()
            raise ServiceFailed(f'{self.name}: {e}') from None

    def _drop(self, abandon_worker=False):
        proxy, self._proxy = self._proxy, None
        if abandon_worker:
            # the stuck call keeps its thread until its socket closes; start a fresh one
            self._pool.shutdown(wait=False)
            self._pool = concurrent.futures.ThreadPoolExecutor(max_workers=1)
        if proxy is not None:
            try:
                proxy.close()
            except (OSError, rospy.ROSException):
                pass

    def close(self):
        self._drop()
        self._pool.shutdown(wait=False)


class OdometrySourceNode:
    def __init__(self):
        params = Params(lambda n, d: rospy.get_param('~' + n, d))
        self.rate_hz = params.number('rate_hz', 20.0, positive=True)
        self.period_s = 1.0 / self.rate_hz
        self.fix_timeout_s = params.timeout_longer_than_period(
            'fix_timeout_s', params.number('fix_timeout_s', 0.5, positive=True), 'rate_hz',
            self.period_s)
        self.service_timeout_s = params.number('service_timeout_s', 0.2, positive=True)
        self.map_frame = params.string('map_frame', 'map')
        self.base_frame = params.string('base_frame', 'base_link')
        self.publish_tf = params.boolean('publish_tf', True)
        model = params.string('kalman_model', DEFAULT_MODEL, choices=MODELS)
        gate_args = (params.number('gate_chi2', DEFAULT_GATE_CHI2, nonnegative=True),
                     params.number('max_rejected_s', 1.0, positive=True),
                     params.integer('consistent_fixes', 3, 1, 1000))
        try:
            q = process_noise(params.raw('process_noise', list(DEFAULT_PROCESS_NOISE)))
        except ValueError as e:
            raise ParamError(f'~{e}') from None
        self.gate = FixGate(*gate_args)
        self.kalman = PoseKalman(model, q=q)
        self._last_accepted = None  # ROS time of the last fix the gate accepted
        name = params.string('controller', 'smc')
        try:
            self.controller = make_controller(name)
            self.controller.set_params(**self._gain_params())
        except ValueError as e:
            raise ParamError(f'~controller {name!r}: {e}') from None
        self._gains = dict(self.controller.params)

        self._lock = threading.Lock()
        self._fix = None            # (msg, receipt time)
        self._fix_new = False
        self._vel = None
        self._vel_new = False
        self._frame = None          # LocalFrame of the map datum
        self._datum = None
        self._complete = False
        self._last_cmd = (0.0, 0.0)
        self._last_predict = None
        self._reason = 'starting'
        self._reason_logged = rospy.Time(0)
        self._datum_changed = False
        self._shutting_down = False
        self._cmd_lock = threading.Lock()   # the shutdown's zero command is the last one

        self.cmd_pub = rospy.Publisher('cmd_vel', Twist, queue_size=1)
        self.odom_pub = rospy.Publisher('odom', Odometry, queue_size=5)
        self.tf_pub = tf2_ros.TransformBroadcaster() if self.publish_tf else None
        self.angle_srv = TimedService('Angle', Angle, self.service_timeout_s)
        self.point_srv = TimedService('point', GetPoint, self.service_timeout_s)
        # tcp_nodelay: a fix (or its loss) is not held back by Nagle's algorithm
        rospy.Subscriber('fix', NavSatFix, self._on_fix, queue_size=5, tcp_nodelay=True)
        rospy.Subscriber('vel', TwistStamped, self._on_vel, queue_size=5, tcp_nodelay=True)
        rospy.Subscriber('map_datum', NavSatFix, self._on_datum, queue_size=1)
        rospy.Subscriber('track_complete', Bool, self._on_complete, queue_size=1)
        rospy.on_shutdown(self._on_shutdown)
        self.timer = rospy.Timer(rospy.Duration(1.0 / self.rate_hz), self._on_timer)
        self.param_timer = rospy.Timer(rospy.Duration(PARAM_REREAD_S), self._reread_params)
        rospy.loginfo('odometry_source: controller %s %s, Kalman model %s, Q %s, %.1f Hz, '
                      'fix timeout %.2f s, service timeout %.2f s, fix gate chi2 %g '
                      '(re-init after %.2f s of rejections, %d consistent fixes to start)',
                      name, self._gains, model, list(q), self.rate_hz, self.fix_timeout_s,
                      self.service_timeout_s, self.gate.chi2, self.gate.max_rejected_s,
                      self.gate.consistent_fixes)

    # --- parameters -----------------------------------------------------------------
    def _gain_params(self):
        out = {}
        for k in self.controller.PARAMS:
            if rospy.has_param('~' + k):
                out[k] = rospy.get_param('~' + k)
        return out

    def _reread_params(self, _event):
        try:
            gains = {k: float(v) for k, v in self._gain_params().items()}
        except (TypeError, ValueError, rospy.ROSException, OSError) as e:
            rospy.logwarn_throttle(10.0, f'odometry_source: cannot use the gain parameters: '
                                         f'{e}; keeping {self._gains}')
            return
        if all(self._gains.get(k) == v for k, v in gains.items()):
            return
        try:
            with self._lock:
                self.controller.set_params(**gains)
                self._gains = dict(self.controller.params)
            rospy.loginfo('odometry_source: gains now %s', self._gains)
        except ValueError as e:
            rospy.logwarn_throttle(10.0, f'odometry_source: refused new gains {gains}: {e}; '
                                         f'keeping {self._gains}')

    # --- callbacks: store only ------------------------------------------------------
    def _on_fix(self, msg):
        with self._lock:
            self._fix = (msg, rospy.get_rostime())
            self._fix_new = True

    def _on_vel(self, msg):
        with self._lock:
            self._vel = (msg, rospy.get_rostime())
            self._vel_new = True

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

    # --- the cycle ------------------------------------------------------------------
    def _on_timer(self, _event):
        if self._shutting_down or rospy.is_shutdown():
            return
        try:
            self._run_cycle()
        except rospy.ROSException:
            # a publisher closed under a cycle that was running when shutdown began
            if self._shutting_down or rospy.is_shutdown():
                return
            raise

    def _run_cycle(self):
        now = rospy.get_rostime()
        with self._lock:
            fix, fix_new, self._fix_new = self._fix, self._fix_new, False
            vel, vel_new, self._vel_new = self._vel, self._vel_new, False
            frame, complete = self._frame, self._complete
            datum_changed, self._datum_changed = self._datum_changed, False
        if datum_changed:
            self._reset_filter()
        try:
            cmd, reason = self._cycle(now, frame, fix, fix_new, vel, vel_new, complete)
        except (ValueError, RuntimeError, np.linalg.LinAlgError) as e:
            self._reset_filter()
            cmd, reason = (0.0, 0.0), f'estimation failed ({e}); filter reset'
        with self._cmd_lock:
            if self._shutting_down:
                return
            self._publish_cmd(cmd)
        self._last_cmd = cmd
        if reason != self._reason or (
                reason and (now - self._reason_logged).to_sec() >= REASON_LOG_PERIOD_S):
            log = rospy.loginfo if not reason or reason.startswith(INFO_REASONS) \
                else rospy.logwarn
            log(f'odometry_source: zero command: {reason}' if reason
                else 'odometry_source: tracking')
            self._reason_logged = now
        self._reason = reason

    def _reset_filter(self):
        self.kalman.reset()
        self.gate.restart()
        self._last_predict = None
        self._last_accepted = None

    def _cycle(self, now, frame, fix, fix_new, vel, vel_new, complete):
        """One cycle; returns the (v, omega) to command and why it is zero ('' if not)."""
        zero = (0.0, 0.0)
        if frame is None:
            return zero, 'waiting for map_datum'
        if fix is None:
            return zero, 'waiting for a GPS fix'
        msg, stamp = fix
        # The command published now is held until the next cycle: stop when the fix will
        # be older than the timeout by then (the last cycle before the deadline).
        problem = fix_problem(msg.status.status, msg.latitude, msg.longitude,
                              (now - stamp).to_sec() + self.period_s, self.fix_timeout_s)
        if problem:
            if self.kalman.initialized:
                self._reset_filter()
                problem += '; filter reset'
            return zero, problem
        try:
            pos = frame.to_local(msg.latitude, msg.longitude)
        except GeodesyError as e:
            return zero, f'GPS fix not convertible: {e}'
        pos_cov, defaulted = fix_covariance(msg.position_covariance,
                                            msg.position_covariance_type)
        if defaulted and fix_new:
            rospy.logwarn_throttle(10.0, 'odometry_source: fix without a usable covariance; '
                                         'assuming 1 m standard deviation')
        vel_xy = None
        if vel is not None and vel_new:
            vx, vy = vel[0].twist.linear.x, vel[0].twist.linear.y
            if math.isfinite(vx) and math.isfinite(vy):
                vel_xy = (vx, vy)
            else:
                rospy.logwarn_throttle(10.0, 'odometry_source: ignoring non-finite vel')

        try:
            ang = self.angle_srv.call(AngleRequest())
        except ServiceFailed as e:
            self._predict_only(now)
            return zero, f'Angle service failed: {e}'
        if not (math.isfinite(ang.angle) and math.isfinite(ang.omega)):
            self._predict_only(now)
            return zero, 'Angle returned a non-finite heading or turn rate'
        var_ang, var_om = angle_variances(ang.std_dev_ang, ang.std_dev_omega)

        if not self.kalman.initialized:
            vx, vy = vel_xy if vel_xy is not None else (0.0, 0.0)
            self.kalman.initialize([pos[0], vx, pos[1], vy, ang.angle, ang.omega], 1.0)
            self.gate.initialized_from_fix()
            self._last_predict = now
            self._last_accepted = stamp
            rospy.loginfo('odometry_source: filter initialised at x %.3f y %.3f theta %.3f',
                          pos[0], pos[1], ang.angle)
        else:
            self._predict_only(now)
            if fix_new:
                nis = self.kalman.position_nis(pos[0], pos[1], pos_cov)
                verdict = self.gate.judge(nis, stamp.to_sec())
                if verdict == 'accept':
                    self.kalman.update_position(pos[0], pos[1], pos_cov)
                    self._last_accepted = stamp
                elif verdict == 'reinit':
                    self._reset_filter()
                    return zero, (f'GPS fixes inconsistent with the estimate for '
                                  f'{self.gate.max_rejected_s:g} s (last d^2 {nis:.0f}); '
                                  f'filter reset')
                else:
                    rospy.logwarn_throttle(
                        2.0, f'odometry_source: fix rejected: {math.sqrt(nis):.1f} sigma '
                             f'from the estimate (gate {math.sqrt(self.gate.chi2):.1f}); '
                             f'{self.gate.rejected_total} rejected so far')
            if vel_xy is not None:
                self.kalman.update_velocity(vel_xy[0], vel_xy[1], DEFAULT_VEL_VARIANCE_M2PS2)
            self.kalman.update_heading(ang.angle, var_ang, ang.omega, var_om)
        self._publish_estimate(now)

        if (now - self._last_accepted).to_sec() + self.period_s > self.fix_timeout_s:
            return zero, f'no fix consistent with the estimate for {self.fix_timeout_s:g} s'
        if not self.gate.trusted:
            return zero, (f'waiting for {self.gate.consistent_fixes} consistent GPS fixes '
                          f'in a row')
        if complete:
            return zero, 'track complete'
        x, y, theta = self.kalman.pose
        try:
            err = self.point_srv.call(GetPointRequest(x=x, y=y, theta=theta))
        except ServiceFailed as e:
            if 'track complete' in str(e):     # point_creator's answer at the last point,
                return zero, 'track complete (point service)'   # before track_complete
            return zero, f'point service failed: {e}'
        state = self.kalman.x
        with self._lock:
            out = self.controller.compute(ControlInput(
                x_e=err.x_e, y_e=err.y_e, theta_e=err.theta_e, omega=ang.omega,
                v=math.hypot(state[1], state[3]), dt=1.0 / self.rate_hz))
        if not (math.isfinite(out.v) and math.isfinite(out.omega)):
            return zero, f'controller gave a non-finite command {out}'
        return (out.v, out.omega), ''

    def _predict_only(self, now):
        if not self.kalman.initialized:
            return
        if self._last_predict is None:
            self._last_predict = now
            return
        dt = (now - self._last_predict).to_sec()
        if dt <= 0.0:
            return                  # the clock did not advance (or jumped back)
        self.kalman.predict(min(dt, MAX_PREDICT_DT_S), self._last_cmd)
        self._last_predict = now

    # --- output ---------------------------------------------------------------------
    def _publish_cmd(self, cmd):
        t = Twist()
        t.linear.x, t.angular.z = cmd
        self.cmd_pub.publish(t)

    def _publish_estimate(self, now):
        s = self.kalman.x
        theta = float(s[4])
        q = yaw_to_quaternion(theta)
        odom = Odometry()
        odom.header.stamp = now
        odom.header.frame_id = self.map_frame
        odom.child_frame_id = self.base_frame
        p = odom.pose.pose
        p.position.x, p.position.y = float(s[0]), float(s[2])
        p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = q
        fwd, left = body_velocity(s[1], s[3], theta)
        odom.twist.twist.linear.x, odom.twist.twist.linear.y = fwd, left
        odom.twist.twist.angular.z = float(s[5])
        odom.pose.covariance, odom.twist.covariance = odom_covariances(self.kalman.P, theta)
        self.odom_pub.publish(odom)
        if self.tf_pub is not None:
            tf = TransformStamped()
            tf.header = odom.header
            tf.child_frame_id = self.base_frame
            tf.transform.translation.x, tf.transform.translation.y = p.position.x, p.position.y
            tf.transform.rotation = p.orientation
            self.tf_pub.sendTransform(tf)

    def _on_shutdown(self):
        with self._cmd_lock:        # waits for a cycle publishing its command right now
            self._shutting_down = True
            try:
                self._publish_cmd((0.0, 0.0))
            except rospy.ROSException:
                pass
        self.timer.shutdown()
        self.param_timer.shutdown()
        g = self.gate
        rospy.loginfo('odometry_source: fix gate: %d fixes accepted (largest d^2 %.2f, gate '
                      '%.2f), %d rejected', g.accepted_total, g.max_accepted_nis, g.chi2,
                      g.rejected_total)
        self.angle_srv.close()
        self.point_srv.close()


def main():
    rospy.init_node('odometry_source')
    try:
        OdometrySourceNode()
        watch_node(rospy, rosgraph.get_master_uri())
    except ParamError as e:
        rospy.logfatal(f'odometry_source: {e}')
        sys.exit(1)
    rospy.spin()
