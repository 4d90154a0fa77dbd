"""odometry_source's control cycle without ROS: from one cycle's inputs to the command.

The node (``odometry_source``) and the ROS-free closed loop
(:mod:`p2p_nav_core.sim.closed_loop`) run this one class, so a change of the cycle is a
change of both (issue 13: "no copies"). What stays outside is what only one of them has:
the node turns its ROS messages into a :class:`GpsFix` and a :class:`GpsVelocity`, calls
the ``Angle`` and ``point`` services, publishes and logs through rospy; the loop makes the
same inputs from its models and calls imu_driver's and point_creator's code directly.

One :meth:`Autopilot.cycle`, in order (the node's docstring says why each stop):

* no datum or no fix: wait; a fix stamped in the future (ROS time went back), a fix that is
  no fix or too old by the next cycle (:func:`fix_problem`): zero, the filter reset, and
  the fix-type policy sees ``none``;
* the fix in the map frame and its covariance, once per fix;
* the heading (``angle()``, imu_driver's ``Angle``), less the bias estimated from the GPS
  course; without it the fix and the velocity are still fused, at their stamps;
* the estimator's step (fusion at the stamps, the fix gate), then ``on_estimate()``;
* the checks that stop it: no consistent fix for ``fix_timeout_s``, not yet trusted,
  ``stopped`` (stop_topic, teleop), the track complete, the fix-type policy (updated once
  the filter is trusted, before the ``stopped`` and complete checks, so that its hold runs
  while stop_topic or teleop hold the robot; after a filter restart it starts when the
  filter is trusted again);
* eq. 1's errors (``point(x, y, theta)``, point_creator's ``GetPoint``), the target they
  point at, the turn in place at a corner, the path preview of the robot's leg, the
  controller, and the speed caps (fix type, bend ahead, approach to a stop).

A service that fails raises :class:`CallFailed` (its text goes into the reason); the point
call raises :class:`TrackDone` at the end of the track. ``log`` is an object with
``info``, ``warn``, ``debug`` and ``warn_throttle(kind, period_s, text)`` (at most once
per ``period_s`` for each ``kind``): rospy's in the node,
:class:`QuietLog` in the loop.
"""
from dataclasses import dataclass
import math
import threading
import time

import numpy as np

from p2p_nav_core.control.base import ControlInput, controller_dt
from p2p_nav_core.control.pivot import STALL_S
from p2p_nav_core.control.speed import (DEFAULT_CURVATURE_PREVIEW_S, DEFAULT_END_DECEL_MPS2,
                                        DEFAULT_END_SPEED_MPS, DEFAULT_MAX_LATERAL_ACCEL_MPS2,
                                        DEFAULT_MAX_TURN_RATE_RADPS, approach_speed,
                                        curvature_speed, limit_speed)
from p2p_nav_core.control.trajectory import paper_axes
from p2p_nav_core.estimation.estimator import DEFAULT_FIX_TIMEOUT_S, Fix, Heading, Velocity
from p2p_nav_core.estimation.fix_policy import NAVSAT_FIX_TYPES
from p2p_nav_core.estimation.heading_bias import (DEFAULT_GATE_RAD, DEFAULT_MAX_BIAS_RAD,
                                                  DISAGREEMENT_S, CourseCheck)
from p2p_nav_core.estimation.measurements import (angle_variances, fix_covariance,
                                                  fix_problem, fix_type)
from p2p_nav_core.geo.geodesy import Float32Utm, GeodesyError

ZERO = (0.0, 0.0)
NO_CAP = (float('inf'), '', '')     # no speed cap: (m/s, why, what caps it)
BIAS_LOG_STEP_RAD = math.radians(0.5)   # the bias estimate is logged when it moved this far
# the policy's view of gnss_status: trusted while it comes with the fixes
GNSS_FRESH_TIMEOUTS = 2.0


class CallFailed(Exception):
    """A service call of the cycle (Angle, point) failed; the text says why."""


class TrackDone(Exception):
    """The point call's answer: the track is complete."""


@dataclass(frozen=True, eq=False)
class GpsFix:
    """A GPS fix as the receiver driver gives it (sensor_msgs/NavSatFix's content).

    ``stamp_s``: when it was taken, ``receipt_s``: when it came (ROS time, s); ``status``:
    NavSatStatus.status; ``latitude``, ``longitude`` (deg); ``cov9``: the row-major 3x3 ENU
    position_covariance (m^2) and ``cov_type`` its type. Compared by identity: the cycle
    converts each one once (the cycle runs at twice the GPS rate)."""

    stamp_s: float
    receipt_s: float
    status: int
    latitude: float
    longitude: float
    cov9: tuple
    cov_type: int


@dataclass(frozen=True)
class GpsVelocity:
    """A GPS velocity east, north (m/s) taken at ``stamp_s`` and come at ``receipt_s`` (s)."""

    stamp_s: float
    receipt_s: float
    vx_mps: float
    vy_mps: float


class QuietLog:
    """A ``log`` that drops everything (the ROS-free loop has no operator to tell)."""

    def info(self, text):
        """Drop an info line."""

    def warn(self, text):
        """Drop a warning."""

    def debug(self, text):
        """Drop a debug line."""

    def warn_throttle(self, kind, period_s, text):
        """Drop a throttled warning."""


class Autopilot:
    """One control cycle of odometry_source (module doc), ROS-free.

    The parts are built by the owner from its configuration: ``estimator``
    (:class:`~p2p_nav_core.estimation.estimator.PoseEstimator` with its ``gate``),
    ``controller``, ``pivot`` (:class:`~p2p_nav_core.control.pivot.PivotTurn`),
    ``heading_bias`` (or None), ``fix_policy``
    (:class:`~p2p_nav_core.estimation.fix_policy.FixTypePolicy`). ``lock`` guards the
    controller against a thread that swaps it (dynamic_reconfigure in the node). Set
    :attr:`path` (a :class:`~p2p_nav_core.control.path.PathTracker` or None) and
    :attr:`stops` ([(x, y, direction x, direction y)], point_creator's stop_points) as
    they come.
    """

    def __init__(self, estimator, gate, controller, pivot, fix_policy, heading_bias=None,
                 *, period_s, fix_timeout_s=DEFAULT_FIX_TIMEOUT_S,
                 end_decel_mps2=DEFAULT_END_DECEL_MPS2, end_speed_mps=DEFAULT_END_SPEED_MPS,
                 max_lateral_accel_mps2=DEFAULT_MAX_LATERAL_ACCEL_MPS2,
                 max_turn_rate_radps=DEFAULT_MAX_TURN_RATE_RADPS,
                 curvature_preview_s=DEFAULT_CURVATURE_PREVIEW_S, log=None, lock=None,
                 authors_axes=False, authors_pose=False, authors_omega=False):
        self.estimator, self.gate, self.controller = estimator, gate, controller
        # point's errors are in the authors' axes (p2p_nav_core.control.trajectory
        # .authors_axes: x_e to the right, y_e ahead): point_creator's ~authors_axes
        self.authors_axes = bool(authors_axes)
        # point is asked with the authors' pose (their odometry_source, to reproduce
        # their runs): the last fix, not the estimate, on the single-precision UTM grid of
        # their Eigen::MatrixXf filter (p2p_nav_core.geo.geodesy.Float32Utm), and the
        # heading as corrected (the IMU's yaw without the heading-bias estimator, as their
        # robot drove). Their filter's Q = I against the fix's centimetre R made its gain
        # 1: its position was the last fix, neither predicted to its stamp's present nor
        # moved by the 2 mm per 5 ms cycle of dead reckoning that single precision lost.
        # They had no gate either: a fix the gate rejects is still the pose asked with,
        # while the stop rules keep following the gated estimate.
        self.authors_pose = bool(authors_pose)
        # the controller's measured turn rate (ControlInput.omega, for every controller)
        # is the authors' one: their imu_driver.cpp answered Angle's omega with the gyro's
        # y axis (angular_velocity.y), a pitch rate, about 0 on a level robot and taken as
        # 0, so eq. 5's speed term y_e omega was never there on their field (their
        # odometry_source used omega nowhere else). Only the controller's input: the
        # filter and the turn in place keep the yaw rate.
        self.authors_omega = bool(authors_omega)
        self._float32 = (None, None)    # (frame, its Float32Utm)
        self.pivot, self.fix_policy, self.heading_bias = pivot, fix_policy, heading_bias
        # the IMU heading against the GPS course, sample by sample: wrong beyond learning
        self.course_check = CourseCheck(
            heading_bias.max_bias_rad + heading_bias.gate_rad if heading_bias is not None
            else DEFAULT_MAX_BIAS_RAD + DEFAULT_GATE_RAD)
        self.period_s, self.fix_timeout_s = float(period_s), float(fix_timeout_s)
        self.end_decel_mps2, self.end_speed_mps = end_decel_mps2, end_speed_mps
        self.max_lateral_accel_mps2 = max_lateral_accel_mps2
        self.max_turn_rate_radps = max_turn_rate_radps
        self.curvature_preview_s = curvature_preview_s
        self.log = log if log is not None else QuietLog()
        self.lock = lock if lock is not None else threading.Lock()
        self.path = None            # PathTracker of reference_path, or None
        self.stops = None           # [(x, y, dir x, dir y)] of the stops, or None
        self.decision = None        # the fix-type policy's last Decision
        self.policy_type = None     # the fix type it acted on in the last cycle
        self.speed_cap = NO_CAP     # the last cycle's cap (m/s), why, what
        self.target = None          # the target of the last point answer (x, y), map frame
        self.preview = None         # this cycle's PathPreview, or None
        self.compute_s = math.nan   # wall time of the last controller.compute (s)
        self._cap_logged = ''       # the kind of cap last logged ('' none; not 'bend')
        self._bias_logged_rad = 0.0
        self._last_corner = None    # (x, y) of the corner the target was at last cycle
        self._last_control_s = None     # time of the controller's previous cycle
        self._fix_cache = (None, None, None, None)  # (fix, frame, converted, type shown)

    # --- the cycle ------------------------------------------------------------------
    def cycle(self, now_s, frame, fix, fix_new, vel, angle, point, stopped='',
              complete=False, gnss=None, on_estimate=None):
        """One cycle at ``now_s`` (s): the (v, omega) to command and why it is zero.

        The reason is '' when the command is not held at zero. ``frame``: the map datum's
        LocalFrame (None: not known yet); ``fix``: the latest :class:`GpsFix` or None and
        ``fix_new`` whether it came since the last cycle;
        ``vel``: a :class:`GpsVelocity` new since the last cycle, or None; ``angle()``: the
        heading answer (``angle``, ``omega``, ``std_dev_ang``, ``std_dev_omega``);
        ``point(x, y, theta)``: eq. 1's errors (``x_e``, ``y_e``, ``theta_e``);
        ``stopped``: why the robot is held ('' when it is not); ``complete``: the track is;
        ``gnss``: (the receiver's fix type, its receipt time s) or None; ``on_estimate()``:
        called once the estimate is at ``now_s``."""
        if frame is None:
            return ZERO, 'waiting for map_datum'
        if fix is None:
            return ZERO, 'waiting for a GPS fix'
        # fused at its stamp, which cannot be later than its receipt (a clock ahead)
        stamp_s = min(fix.stamp_s, fix.receipt_s)
        if stamp_s > now_s + self.period_s:
            if self.estimator.initialized:
                self._reset_filter()
            return ZERO, (f'GPS fix stamped {stamp_s - now_s:.2f} s in the future: ROS time '
                          f'went back; filter reset, waiting for a new fix')
        # The command published now is held until the next cycle: stop when the fix will
        # be older than the timeout by then (the last cycle before the deadline).
        problem = fix_problem(fix.status, fix.latitude, fix.longitude,
                              now_s - stamp_s + self.period_s, self.fix_timeout_s)
        if problem:
            # no usable fix is the worst fix type: coming back needs the policy's hold
            self.decision = self.fix_policy.update(now_s, 'none')
            self.policy_type = 'none'
            if self.estimator.initialized:
                self._reset_filter()
                problem += '; filter reset'
            return ZERO, problem
        converted = self._converted(frame, fix)
        if isinstance(converted, GeodesyError):
            return ZERO, f'GPS fix not convertible: {converted}'
        pos, pos_cov, defaulted = converted
        if defaulted and fix_new:
            self.log.warn_throttle('no covariance', 10.0,
                                  'odometry_source: fix without a usable covariance; '
                                  'assuming 1 m standard deviation')
        velocity = None
        if vel is not None:
            if math.isfinite(vel.vx_mps) and math.isfinite(vel.vy_mps):
                velocity = Velocity(min(vel.stamp_s, vel.receipt_s), vel.vx_mps, vel.vy_mps)
            else:
                self.log.warn_throttle('non-finite vel', 10.0,
                                      'odometry_source: ignoring non-finite vel')

        fix_now = Fix(stamp_s, pos[0], pos[1], pos_cov)
        try:
            ang = angle()
        except CallFailed as e:
            return ZERO, self._without_heading(now_s, fix_now, fix_new, velocity) or \
                f'Angle service failed: {e}'
        if not (math.isfinite(ang.angle) and math.isfinite(ang.omega)):
            return ZERO, self._without_heading(now_s, fix_now, fix_new, velocity) or \
                'Angle returned a non-finite heading or turn rate'
        var_ang, var_om = angle_variances(ang.std_dev_ang, ang.std_dev_omega)
        heading = self._unbiased(now_s, ang.angle)
        if velocity is not None:
            self.course_check.add(velocity.stamp_s, velocity.vx_mps, velocity.vy_mps,
                                  ang.angle, ang.omega, self._bias_rad())

        result, failed = self._estimate(
            self.estimator.step, now_s, fix_now, fix_new, velocity,
            Heading(heading, var_ang, ang.omega, var_om))
        if failed:
            return ZERO, failed
        if fix_new and result.verdict == 'accept':
            self._bias_fix(fix_now)
        if result.verdict == 'init':
            self.log.info(f'odometry_source: filter initialised at x {pos[0]:.3f} y '
                          f'{pos[1]:.3f} theta {ang.angle:.3f}')
        elif result.verdict == 'reinit':
            return ZERO, (f'GPS fixes inconsistent with the estimate for '
                          f'{self.gate.max_rejected_s:g} s (last d^2 {result.nis:.0f}); '
                          f'filter reset')
        elif result.verdict == 'reject':
            self.log.warn_throttle(
                'fix rejected', 2.0,
                f'odometry_source: fix rejected: {math.sqrt(result.nis):.1f} sigma from the '
                f'estimate (gate {math.sqrt(self.gate.chi2):.1f}); '
                f'{self.gate.rejected_total} rejected so far')
        if on_estimate is not None:
            on_estimate()

        if now_s - self.estimator.last_accepted_s + self.period_s > self.fix_timeout_s:
            return ZERO, f'no fix consistent with the estimate for {self.fix_timeout_s:g} s'
        if not self.estimator.trusted:
            return ZERO, (f'waiting for {self.gate.consistent_fixes} consistent GPS fixes '
                          f'in a row')
        self.policy_type = self._policy_fix_type(now_s, fix, gnss)
        self.decision = self.fix_policy.update(now_s, self.policy_type)
        if stopped:
            return ZERO, stopped
        if complete:
            return ZERO, 'track complete'
        if self.decision.action == 'stop':
            return ZERO, self.decision.reason
        wrong = self._heading_wrong()
        if wrong:
            return ZERO, wrong
        if self.authors_pose:
            x, y = self._float32_grid(frame).round(pos[0], pos[1])
            theta = heading
        else:
            x, y, theta = self.estimator.pose
        try:
            err = point(x, y, theta)
        except TrackDone:
            return ZERO, 'track complete'
        except CallFailed as e:
            return ZERO, f'point service failed: {e}'
        # the target from the answer itself (eq. 1's errors to it, in the robot frame of the
        # pose asked with), not target_point, which can be a cycle old
        c, s = math.cos(theta), math.sin(theta)
        e = paper_axes(err) if self.authors_axes else err
        self.target = (x + c * e.x_e - s * e.y_e, y + s * e.x_e + c * e.y_e)
        # the target just left a corner (point_creator's stop): turn in place down to the
        # exit threshold, also for a corner below pivot_enter_rad (PivotTurn.arm)
        stop = self._stop_ahead()
        corner = (stop[0], stop[1]) if stop is not None and not stop[4] else None
        if self._last_corner is not None and corner != self._last_corner:
            self.pivot.arm()                    # (also from one corner straight to the next)
        self._last_corner = corner
        was_pivoting = self.pivot.active
        turn = self.pivot.update(err.theta_e, now_s, ang.omega)
        if turn is not None:
            if self.pivot.stalled:
                at_max = self.pivot.rate_radps >= self.pivot.max_omega_radps
                self.log.warn_throttle(
                    'pivot stalled', 10.0,
                    f'odometry_source: the turn in place stalls (gyro {ang.omega:+.2f} rad/s '
                    f'for {STALL_S:g} s at {turn:+.2f} rad/s): ' +
                    ('at pivot_max_omega_radps, the wheels do not turn the robot' if at_max
                     else f'raising its rate up to {self.pivot.max_omega_radps:g} rad/s'))
            if not was_pivoting:
                why = ('the turn resumed after a stop' if self.pivot.resumed else
                       f'> {math.degrees(self.pivot.enter_rad):.0f} deg')
                self.log.info(f'odometry_source: turning in place at {turn:+.2f} rad/s: '
                              f'heading error {math.degrees(err.theta_e):+.0f} deg ({why})')
            with self.lock:
                self.controller.reset()          # it takes over afresh after the turn
                self._last_control_s = None
            self.speed_cap = NO_CAP
            return (0.0, turn), ''
        if was_pivoting:
            self.log.info(f'odometry_source: turn in place done: heading error '
                          f'{math.degrees(err.theta_e):+.1f} deg')
        state = self.estimator.x
        path = self.path
        if path is not None:
            floor, horizon = path.leg_for(self.target)
            self.preview = preview = path.preview(x, y, theta, horizon, floor)
        else:
            self.preview = preview = None
        with self.lock:
            dt = controller_dt(now_s, self._last_control_s, self.period_s)
            started = time.perf_counter()
            out = self.controller.compute(ControlInput(
                x_e=err.x_e, y_e=err.y_e, theta_e=err.theta_e,
                omega=0.0 if self.authors_omega else ang.omega,
                v=math.hypot(state[1], state[3]), dt=dt, path=preview))
            self.compute_s = time.perf_counter() - started
            self._last_control_s = now_s
        if not (math.isfinite(out.v) and math.isfinite(out.omega)):
            return ZERO, f'controller gave a non-finite command {out}'
        cmd = self._cap((out.v, out.omega))
        if cmd[0] < 0.0:
            # driven in reverse, the course reads the heading 180 deg off: no chord may span
            # it, and a run of them is no sign of a wrong IMU
            self._restart_heading_checks()
        return cmd, ''

    def reset(self, resume_pivot=True):
        """Start afresh after a cycle that commanded zero for a reason.

        The controller and the path search start again; a pivot stopped by a fault resumes after it
        (``resume_pivot``), one stopped by teleop does not (the operator may have driven
        elsewhere)."""
        with self.lock:
            self.controller.reset()
            self._last_control_s = None
        path = self.path
        if path is not None:
            path.reset()            # after a stop (teleop may have moved it) search it whole
        self.preview = None
        if self.pivot.active:
            self.log.info('odometry_source: turn in place interrupted%s' % (
                '; it resumes when the robot may move again' if resume_pivot else ''))
        if resume_pivot:
            self.pivot.interrupt()
        else:
            self.pivot.reset()
            # teleop may have driven elsewhere: no corner to turn at. After a fault the
            # robot stands where it stopped, and the corner its target was at is kept: the
            # target may leave it during the stop (the robot coasts past its end line),
            # and the turn in place must still be armed then (PivotTurn.arm)
            self._last_corner = None
            # the operator drove, perhaps backwards: no chord may span that (one from a fix
            # driven in reverse to one after it reads 180 deg), and the runs that said the
            # IMU is wrong start again, and with them their stop
            self._restart_heading_checks()
        self.speed_cap = NO_CAP

    def controller_changed(self):
        """Forget the controller's last cycle: it was replaced or retuned.

        Call under :attr:`lock`; its next dt starts afresh."""
        self._last_control_s = None

    # --- the parts of the cycle -----------------------------------------------------
    def _float32_grid(self, frame):
        """The :class:`Float32Utm` of ``frame``, built once per frame."""
        if self._float32[0] is not frame:
            self._float32 = (frame, Float32Utm(frame))
        return self._float32[1]

    def _converted(self, frame, fix):
        """The fix in the map frame: (position, covariance, defaulted) or the GeodesyError.

        Computed once per fix and frame: the cycle runs at twice the GPS rate, and the
        conversion was a fifth of the cycle's work."""
        cache = self._fix_cache
        if cache[0] is fix and cache[1] is frame and cache[2] is not None:
            return cache[2]
        try:
            pos = frame.to_local(fix.latitude, fix.longitude)
        except GeodesyError as e:
            converted = e
        else:
            cov, defaulted = fix_covariance(fix.cov9, fix.cov_type)
            cov.setflags(write=False)           # shared by the cycles that reuse the fix
            converted = (pos, cov, defaulted)
        shown = cache[3] if cache[0] is fix else None
        self._fix_cache = (fix, frame, converted, shown)
        return converted

    def _policy_fix_type(self, now_s, fix, gnss):
        """The fix type the policy acts on.

        The stricter of the receiver's own (gnss_status, while it comes with the fixes) and
        what the NavSatFix shows (RTK fixed or float by its covariance). The stricter,
        because the two can be one epoch apart (a new float fix with the last fixed status)
        and a NavSatFix from another driver has no status."""
        cache = self._fix_cache
        shown = cache[3] if cache[0] is fix else None
        if shown is None:                       # once per fix, not per cycle
            shown = NAVSAT_FIX_TYPES.get(fix_type(fix.status, fix.cov9, fix.cov_type),
                                         'other')
            if cache[0] is fix:
                self._fix_cache = cache[:3] + (shown,)
        if gnss is not None and now_s - gnss[1] <= GNSS_FRESH_TIMEOUTS * self.fix_timeout_s:
            return self.fix_policy.stricter(gnss[0], shown)
        return shown

    def _without_heading(self, now_s, fix, fix_new, velocity):
        """A cycle without a heading; returns a failure reason, or None.

        The fix and the velocity are still fused at their stamps: the filter keeps them
        for the next replay."""
        if not self.estimator.initialized:
            return None
        result, failed = self._estimate(self.estimator.step, now_s, fix, fix_new, velocity,
                                        None)
        if result is not None and result.verdict == 'reinit':
            return 'GPS fixes inconsistent with the estimate; filter reset'
        return failed

    def _estimate(self, fn, *args):
        """Run an estimator step: (its result, None), or (None, the reason) after a reset.

        A numerical failure resets the filter; a fix the gate rejected, or a re-initialised
        filter, ends the heading bias's chords (:meth:`_forget_chords`)."""
        try:
            result = fn(*args)
        except (ValueError, np.linalg.LinAlgError) as e:
            self._reset_filter()
            return None, f'estimation failed ({e}); filter reset'
        if result.verdict in ('reject', 'reinit'):
            self._forget_chords()
        return result, None

    def _reset_filter(self):
        """Reset the filter, and with it the heading bias's fix history."""
        self.estimator.reset()
        self._forget_chords()

    def _forget_chords(self):
        """The gate rejected a fix, or the filter starts again: the heading bias forgets its
        fixes and headings, keeping its estimate.

        A chord from a fix before that moment to one after it would span what the gate saw:
        a jump of the GPS solution, which the filter takes after a few rejections (a 25 cm
        step across a line driven at 0.3 m/s read as 2.5 deg of bias, decaying over the
        estimator's time constant; test_autopilot) or re-initialises on, or a gap without
        fixes. What is lost is at most max_chord_s of chords."""
        if self.heading_bias is not None:
            self.heading_bias.reset_history()

    def _heading_wrong(self):
        """Why the IMU heading cannot be trusted, or '': the GPS course has disagreed with it
        beyond what the bias estimate may learn (heading_bias_max_rad plus its gate) for
        DISAGREEMENT_S of chords in a row, or of GPS velocities (CourseCheck); a reverse
        command or teleop starts the runs again.

        A heading a quarter turn off (razor_imu_9dof's compass yaw taken for ENU, no
        yaw_offset_rad) drove the robot across its line and away, 320 m in 10 minutes in
        the closed loop: the bias estimate rejects every chord and learns nothing. The stop
        holds (the robot no longer moves, no chord can end it) until teleop, or a restart
        with the offset set."""
        est = self.heading_bias
        runs = [(est.disagreement if est is not None else None, 'chords'),
                (self.course_check.disagreement, 'GPS velocities')]
        for d, what in runs:
            if d is not None and d.duration_s >= DISAGREEMENT_S:
                learn = math.degrees(est.max_bias_rad) if est is not None else 0.0
                return (f'the IMU heading disagrees with the GPS course by '
                        f'{math.degrees(d.measured_rad):+.0f} deg ({d.samples} {what} over '
                        f'{d.duration_s:.1f} s of driving; the bias estimate may learn '
                        f'{learn:.0f} deg): check imu_driver yaw_offset_rad (razor_imu_9dof: '
                        f'+pi/2); held until teleop or a restart')
        return ''

    def _restart_heading_checks(self):
        """Teleop or a reverse command: the heading checks' runs start again, and no chord
        spans the reversing."""
        if self.heading_bias is not None:
            self.heading_bias.reset_history()
            self.heading_bias.clear_disagreement()
        self.course_check.clear()

    def _bias_rad(self):
        """The heading-bias estimate (rad), 0 without the estimator."""
        return self.heading_bias.bias_rad if self.heading_bias is not None else 0.0

    def _unbiased(self, now_s, yaw_rad):
        """The IMU heading less the bias estimated from the GPS course (heading_bias).

        The heading also updates the estimator; it is returned as it is when that is off."""
        est = self.heading_bias
        if est is None:
            return yaw_rad
        est.add_heading(now_s, yaw_rad)
        return est.corrected(yaw_rad)

    def _bias_fix(self, fix):
        """A fix the filter accepted, for the heading bias: RTK fixed (its sigma) only."""
        est = self.heading_bias
        if est is None:
            return
        sigma_m = math.sqrt(max(fix.cov[0][0], fix.cov[1][1]))
        est.add_fix(fix.stamp_s, fix.x_m, fix.y_m, sigma_m)
        if abs(est.bias_rad - self._bias_logged_rad) >= BIAS_LOG_STEP_RAD:
            self._bias_logged_rad = est.bias_rad
            self.log.info(f'odometry_source: IMU heading bias estimated at '
                          f'{math.degrees(est.bias_rad):+.2f} deg from the GPS course '
                          f'({est.updates} chords)')

    def _stop_ahead(self):
        """(x, y, direction x, y, is the last) of the stop the target is at, or None."""
        target, stops = self.target, self.stops
        if target is None or stops is None:
            return None
        for i, (sx, sy, dx, dy) in enumerate(stops):
            if math.hypot(target[0] - sx, target[1] - sy) < 1e-3:
                return sx, sy, dx, dy, i == len(stops) - 1
        return None

    def _cap(self, cmd):
        """The command under the speed caps: fix type, the curvature ahead, the approach.

        Logs when what caps the speed changes."""
        cap, why, kind = self.decision.speed_limit_mps, self.decision.reason, 'fix type'
        bend = curvature_speed(self.preview, abs(cmd[0]), self.max_lateral_accel_mps2,
                               self.max_turn_rate_radps, self.curvature_preview_s)
        if bend < cap:
            cap, why, kind = bend, 'a bend ahead', 'bend'
        stop = self._stop_ahead()
        if stop is not None:
            # the approach: only while the target is a stop (a corner or the last point),
            # so that a closed loop, whose start is as near to its end, does not start capped
            x, y, _ = self.estimator.pose
            sx, sy, dx, dy, last = stop
            remaining = -((x - sx) * dx + (y - sy) * dy)
            end = approach_speed(remaining, self.end_decel_mps2, self.end_speed_mps)
            if end < cap:
                what = 'the end of the track' if last else 'a corner'
                cap, why, kind = end, f'approaching {what} ({remaining:.2f} m)', 'end'
        if not cap < abs(cmd[0]):
            kind = ''                           # no cap, or one above the command
        # logged when the kind changes; the bend cap (it comes and goes with every bend)
        # at debug level only, so that 'fix type' and 'end' changes are always told
        logged = self._cap_logged
        if kind == 'bend':
            self.log.debug(f'odometry_source: speed capped at {cap:.2f} m/s: {why}')
        elif kind != logged:
            if kind:
                self.log.info(f'odometry_source: speed capped at {cap:.2f} m/s: {why}')
            else:
                self.log.info('odometry_source: speed cap lifted')
            self._cap_logged = kind
        self.speed_cap = (cap, why, kind)
        return limit_speed(cmd[0], cmd[1], cap)
