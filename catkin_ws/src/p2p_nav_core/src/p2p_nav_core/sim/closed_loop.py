"""A ROS-free closed loop of the robot, in sim time, over the code the nodes run.

One process, no master, no sockets, and no copies of the nodes' logic:

* fake_robot's plant and sensor models (:mod:`p2p_nav_core.sim.plant`) and the NMEA text
  it sends (:func:`~p2p_nav_core.sim.plant.gps_sentences`);
* reach_rs_driver's parsing of that text (:func:`~p2p_nav_core.nmea.parse.parse_sentence`,
  :func:`~p2p_nav_core.nmea.parse.navsat_from_gga` with its error table, the GNSS-time
  stamp :func:`~p2p_nav_core.nmea.parse.gnss_stamp`), so the fix is the one the graph's
  odometry_source gets, to the NMEA text's resolution;
* imu_driver's Angle answer (``heading_from_imu`` and its age check);
* point_creator's tracker (eq. 1, :class:`PointTracker`) and its stop_points;
* odometry_source's cycle: :class:`~p2p_nav_core.control.autopilot.Autopilot`, the class
  the node runs (estimator, fix gate, fix-type policy, heading bias, turn in place, path
  preview, controller, speed caps);
* drive_controller's twist-to-DAC mapping (``dac_pair``),

called in the graph's order at the graph's rates: the plant every ``step_s`` (0.01 s), the
IMU at 50 Hz, the GPS at 10 Hz with its latency, the control cycle at 20 Hz. What it
leaves out: the ROS transport (a few milliseconds of delay inside one 50 ms tick) and the
GPS/IMU fault windows. The graph-against-loop rostests (rt_sim_track.py test_7) check that
the two agree.

It is the benchmark's loop (``scripts/benchmark_controllers``) and the calibrated twin's
(issue 13). :func:`run_loop` returns a :class:`LoopResult` with the ground truth at 50 Hz,
the commands and the controller's compute time per cycle; score it with fake_robot's
``RunJudge`` as sim_monitor does.
"""
from dataclasses import dataclass, field
import math

import numpy as np

from p2p_nav_core.control import make_controller
from p2p_nav_core.control.autopilot import (Autopilot, CallFailed, GpsFix, GpsVelocity,
                                            TrackDone)
from p2p_nav_core.control.kinematics import WHEEL_TRACK_M, DacFit, dac_pair
from p2p_nav_core.control.path import PathTracker
from p2p_nav_core.control.pivot import (DEFAULT_ENTER_RAD, DEFAULT_EXIT_RAD,
                                        DEFAULT_MAX_OMEGA_RADPS, DEFAULT_OMEGA_RADPS,
                                        PivotTurn)
from p2p_nav_core.control.speed import (DEFAULT_CURVATURE_PREVIEW_S, DEFAULT_END_DECEL_MPS2,
                                        DEFAULT_END_SPEED_MPS, DEFAULT_MAX_LATERAL_ACCEL_MPS2,
                                        DEFAULT_MAX_TURN_RATE_RADPS)
from p2p_nav_core.control.trajectory import (DEFAULT_ARRLENGTH, DEFAULT_CORNER_ANGLE_RAD,
                                             DEFAULT_CORNER_SIMPLIFY_M, DEFAULT_D_E_SWITCH,
                                             DEFAULT_D_SWITCH_M, DEFAULT_END_TOLERANCE_M,
                                             DEFAULT_MAX_ADVANCE_PER_CALL, PointTracker,
                                             TrackComplete)
from p2p_nav_core.estimation.estimator import DEFAULT_FIX_TIMEOUT_S, PoseEstimator
from p2p_nav_core.estimation.fix_gate import (DEFAULT_CONSISTENT_FIXES, DEFAULT_GATE_CHI2,
                                              DEFAULT_MAX_REJECTED_S, FixGate)
from p2p_nav_core.estimation.fix_policy import (DEFAULT_FIX_TYPE_HOLD_S,
                                                DEFAULT_FLOAT_SPEED_MPS, DEFAULT_ON_DGPS,
                                                DEFAULT_ON_FLOAT, DEFAULT_ON_SINGLE,
                                                FixTypePolicy)
from p2p_nav_core.estimation.heading_bias import (DEFAULT_MAX_BIAS_RAD, DEFAULT_TIME_CONSTANT_S,
                                                  HeadingBiasEstimator)
from p2p_nav_core.estimation.imu import DEFAULT_TIMEOUT_S as DEFAULT_IMU_TIMEOUT_S
from p2p_nav_core.estimation.imu import angle_problem, heading_from_imu
from p2p_nav_core.estimation.kalman import DEFAULT_MODEL
from p2p_nav_core.estimation.measurements import DEFAULT_PROCESS_NOISE
from p2p_nav_core.geo.angles import yaw_to_quaternion
from p2p_nav_core.geo.geodesy import LocalFrame
from p2p_nav_core.nmea.parse import (DEFAULT_EPE_BY_QUALITY, GgaFix, GroundVelocity,
                                     gnss_stamp, gnss_status_from_gga, navsat_from_gga,
                                     parse_sentence)
from p2p_nav_core.nmea.write import DEFAULT_HDOP
from p2p_nav_core.sim.plant import (DiffDrivePlant, GpsModel, GpsParams, ImuModel, ImuParams,
                                    PlantParams, SimRandom, StateHistory, gps_sentences)

@dataclass
class LoopSettings:
    """The graph's parameters that shape the loop (config/robot.yaml's names and units).

    The defaults are config/robot.yaml's; ``scripts/benchmark_controllers`` reads them from
    that file through the nodes' own config readers, so a change there reaches the loop.
    """

    control_period_s: float = 0.05         # odometry_source 1 / rate_hz
    gps_rate_hz: float = 10.0               # fake_robot gps_rate_hz
    imu_rate_hz: float = 50.0               # fake_robot imu_rate_hz
    gps_hdop: float = DEFAULT_HDOP          # fake_robot gps_hdop, gps_num_sats
    gps_num_sats: int = 18
    start_time_unix_s: float = 1535018400.0     # fake_robot: sim time 0 (the NMEA UTC)
    datum_lat: float = 50.98                # the map datum (point_creator's; only its
    datum_lon: float = 3.78                 # frame matters)
    epe_by_quality: dict = field(default_factory=lambda: dict(DEFAULT_EPE_BY_QUALITY))
    stamp_source: str = 'gnss'              # reach_rs_driver (config/sim.yaml's)
    controller: str = 'smc'
    gains: dict = field(default_factory=dict)
    arrlength: int = DEFAULT_ARRLENGTH      # point_creator
    d_switch: float = DEFAULT_D_SWITCH_M
    d_e_switch: int = DEFAULT_D_E_SWITCH
    end_tolerance_m: float = DEFAULT_END_TOLERANCE_M
    corner_angle_rad: float = DEFAULT_CORNER_ANGLE_RAD
    corner_simplify_m: float = DEFAULT_CORNER_SIMPLIFY_M
    max_advance_per_call: int = DEFAULT_MAX_ADVANCE_PER_CALL
    start_at: str = 'first'                 # first | nearest (at the first call)
    authors_axes: bool = False              # eq. 1 in the authors' axes
    authors_pose: bool = False              # odometry_source: point asked as they did
    authors_omega: bool = False             # odometry_source: controller's omega about 0
    kalman_model: str = DEFAULT_MODEL       # odometry_source
    process_noise: tuple = DEFAULT_PROCESS_NOISE
    gate_chi2: float = DEFAULT_GATE_CHI2
    max_rejected_s: float = DEFAULT_MAX_REJECTED_S
    consistent_fixes: int = DEFAULT_CONSISTENT_FIXES
    fix_timeout_s: float = DEFAULT_FIX_TIMEOUT_S
    on_float: str = DEFAULT_ON_FLOAT
    on_dgps: str = DEFAULT_ON_DGPS
    on_single: str = DEFAULT_ON_SINGLE
    float_speed_mps: float = DEFAULT_FLOAT_SPEED_MPS
    fix_type_hold_s: float = DEFAULT_FIX_TYPE_HOLD_S
    imu_timeout_s: float = DEFAULT_IMU_TIMEOUT_S    # imu_driver timeout_s
    end_decel_mps2: float = DEFAULT_END_DECEL_MPS2
    end_speed_mps: float = DEFAULT_END_SPEED_MPS
    max_lateral_accel_mps2: float = DEFAULT_MAX_LATERAL_ACCEL_MPS2
    max_turn_rate_radps: float = DEFAULT_MAX_TURN_RATE_RADPS
    curvature_preview_s: float = DEFAULT_CURVATURE_PREVIEW_S
    pivot_enter_rad: float = DEFAULT_ENTER_RAD
    pivot_exit_rad: float = DEFAULT_EXIT_RAD
    pivot_omega_radps: float = DEFAULT_OMEGA_RADPS
    pivot_max_omega_radps: float = DEFAULT_MAX_OMEGA_RADPS
    heading_bias_time_constant_s: float = DEFAULT_TIME_CONSTANT_S
    heading_bias_max_rad: float = DEFAULT_MAX_BIAS_RAD
    antenna_x_m: float = 0.0
    antenna_y_m: float = 0.0
    allow_pivot: bool = True                # drive_controller
    allow_reverse: bool = False
    # drive_controller's DAC fit and wheel track (m): what the robot believes its motors
    # do, which a twin's true motors (PlantParams) may differ from
    drive_fit: DacFit = field(default_factory=DacFit)
    drive_wheel_track_m: float = WHEEL_TRACK_M
    max_time_s: float = 600.0               # sim time after which the run is abandoned
    stop_after_s: float = 1.0               # sim time kept after the track's completion


@dataclass
class LoopResult:
    """One closed-loop run."""

    finished: bool
    reason: str
    t_motion_s: float                       # first non-zero wheel command (sim time)
    t_complete_s: float                     # track_complete (NaN if not finished)
    truth: np.ndarray                       # (N, 4): t s, x m, y m, v m/s at 50 Hz
    commands: np.ndarray                    # (M, 3): t s, v m/s, omega rad/s per cycle
    compute_s: np.ndarray                   # wall time of controller.compute per cycle (s)
    controller: object                      # the controller, e.g. for its solve statistics
    bias_rad: float = float('nan')          # the heading-bias estimate at the end
    bias_history: np.ndarray = None         # (K, 2): t s, the estimate (rad) per cycle
    fixes: np.ndarray = None                # (F, 3): receipt t s, lat, lon deg of each fix
                                            # with a position (what a field log records)
    held: str = ''                          # the last reason a cycle commanded zero for


def _imu_answer(yaw_rad, gyro_radps, imu_params):
    """imu_driver's Angle answer to the IMU message fake_robot publishes for a reading."""
    qx, qy, qz, qw = yaw_to_quaternion(yaw_rad)
    yaw_var = max(imu_params.heading_noise_rad ** 2 + imu_params.heading_bias_rad ** 2, 3.0e-6)
    gyro_var = max(imu_params.gyro_noise_radps ** 2, 1.0e-8)
    return heading_from_imu((qw, qx, qy, qz), [0.0] * 8 + [yaw_var], (0.0, 0.0, gyro_radps),
                            [gyro_var, 0, 0, 0, gyro_var, 0, 0, 0, gyro_var])


def run_loop(track_xy, start, settings=None, plant_params=None, gps_params=None,
             imu_params=None, seed=1):
    """Run the robot on a track until it is complete (plus ``stop_after_s``) or timed out.

    ``track_xy``: (N, 2) m, map frame; ``start``: (x m, y m, theta rad); ``max_time_s``
    of sim time at most.

    ``settings``: :class:`LoopSettings`; the models' parameters as fake_robot takes them
    (config/sim.yaml); ``seed``: fake_robot's ``~seed`` (the same noise streams).
    """
    cfg = settings or LoopSettings()
    pp = plant_params or PlantParams()
    gp = gps_params or GpsParams()
    ip = imu_params or ImuParams()
    rng = SimRandom(seed)
    plant = DiffDrivePlant(pp, *start)
    gps, imu = GpsModel(gp, rng.gps), ImuModel(ip, rng.imu)
    history = StateHistory(max(1.0, 2.0 * gp.latency_s))
    history.append(plant.state)
    step = pp.step_s

    def every(period_s):
        n = int(round(period_s / step))
        if n < 1 or abs(n * step - period_s) > 1e-9:
            raise ValueError(f'period {period_s} s is not a whole number of plant steps '
                             f'({step} s)')
        return n

    gps_every, imu_every = every(1.0 / cfg.gps_rate_hz), every(1.0 / cfg.imu_rate_hz)
    ctl_every = every(cfg.control_period_s)
    truth_every = every(0.02)
    period = cfg.control_period_s

    tracker = PointTracker(track_xy, cfg.arrlength, cfg.d_switch, cfg.d_e_switch,
                           end_tolerance_m=cfg.end_tolerance_m,
                           corner_angle_rad=cfg.corner_angle_rad,
                           corner_simplify_m=cfg.corner_simplify_m,
                           max_advance_per_call=cfg.max_advance_per_call,
                           authors_axes=cfg.authors_axes, start_at=cfg.start_at)
    gate = FixGate(cfg.gate_chi2, cfg.max_rejected_s, cfg.consistent_fixes)
    est = PoseEstimator(cfg.kalman_model, cfg.process_noise, gate, period,
                        history_s=max(1.0, cfg.fix_timeout_s + 2 * period),
                        antenna=(cfg.antenna_x_m, cfg.antenna_y_m))
    bias = (HeadingBiasEstimator(cfg.heading_bias_time_constant_s,
                                 max_bias_rad=cfg.heading_bias_max_rad)
            if cfg.heading_bias_time_constant_s > 0.0 else None)
    pilot = Autopilot(
        est, gate, make_controller(cfg.controller, **cfg.gains),
        PivotTurn(cfg.pivot_enter_rad, cfg.pivot_exit_rad, cfg.pivot_omega_radps,
                  cfg.pivot_max_omega_radps),
        FixTypePolicy(cfg.on_float, cfg.on_dgps, cfg.on_single, cfg.float_speed_mps,
                      cfg.fix_type_hold_s),
        bias, period_s=period, fix_timeout_s=cfg.fix_timeout_s,
        end_decel_mps2=cfg.end_decel_mps2, end_speed_mps=cfg.end_speed_mps,
        max_lateral_accel_mps2=cfg.max_lateral_accel_mps2,
        max_turn_rate_radps=cfg.max_turn_rate_radps,
        curvature_preview_s=cfg.curvature_preview_s, authors_axes=cfg.authors_axes,
        authors_pose=cfg.authors_pose, authors_omega=cfg.authors_omega)
    # point_creator's stop_points (every corner and the last point, facing into it) and
    # the path odometry_source builds from reference_path split at them
    pilot.stops = _stop_points(tracker)
    pilot.path = PathTracker(track_xy, stops_xy=[(sx, sy) for sx, sy, _, _ in pilot.stops])
    frame = LocalFrame(cfg.datum_lat, cfg.datum_lon)
    fit, wheel_track_m = cfg.drive_fit, cfg.drive_wheel_track_m

    truth, cmds, compute, bias_hist = [], [], [], []
    gps_in = _Receiver(cfg)
    # imu_driver: the last reading (yaw, gyro), its receipt, and its Angle answer, which
    # is computed when a cycle asks for it (20 Hz), not for every reading (50 Hz)
    imu_in = [None, None, None]

    def angle():
        """imu_driver's Angle service."""
        problem = angle_problem(imu_in[0] is not None, t - (imu_in[1] or 0.0),
                                cfg.imu_timeout_s)
        if problem:
            raise CallFailed(problem)
        if imu_in[2] is None:
            imu_in[2] = _imu_answer(*imu_in[0], ip)
        return imu_in[2]

    def point(x, y, theta):
        """point_creator's GetPoint service."""
        try:
            return tracker.update(x, y, theta)
        except TrackComplete as done:
            raise TrackDone(str(done)) from None

    t_motion = t_complete = math.nan
    reason, finished, held = 'timeout', False, ''
    n_steps = int(round(cfg.max_time_s / step))
    k = 0
    while k < n_steps:
        state = plant.step()
        k += 1
        t = state.t_s
        history.append(state)
        if k % truth_every == 0:
            truth.append((t, state.x_m, state.y_m, state.v_mps))
        if k % imu_every == 0:
            imu_in[:] = imu.measure(state), t, None
        if k % gps_every == 0:
            epoch = history.at(t - gp.latency_s)
            sample = gps.measure(epoch)
            if sample is not None:
                lat = lon = None
                if sample.status != 'no_fix':
                    lat, lon = frame.to_geodetic(sample.x_m, sample.y_m)
                # fake_robot: the epoch's UTC, sent latency_s after it
                utc_s = cfg.start_time_unix_s + epoch.t_s
                gps_in.receive(gps_sentences(sample, utc_s, lat, lon, cfg.gps_num_sats,
                                             cfg.gps_hdop), t)
        if k % ctl_every:
            continue
        if not math.isnan(t_complete):
            if t - t_complete >= cfg.stop_after_s:
                break
            plant.set_dac(0, 0)
            continue
        fix, fix_new = gps_in.fix, gps_in.fix_new
        vel, gps_in.fix_new, gps_in.vel = gps_in.vel, False, None
        cmd, why = pilot.cycle(t, frame, fix, fix_new, vel, angle, point, gnss=gps_in.gnss)
        if why == 'track complete':
            t_complete, finished, reason = t, True, 'complete'
        if why:
            pilot.reset()
            held = why
        if math.isfinite(pilot.compute_s):      # the controller ran in this cycle
            compute.append(pilot.compute_s)
            pilot.compute_s = math.nan
        est.set_command(t, cmd)
        cmds.append((t, cmd[0], cmd[1]))
        if bias is not None:
            bias_hist.append((t, bias.bias_rad))
        left, right = dac_pair(cmd[0], cmd[1], fit, wheel_track_m, cfg.allow_reverse,
                               cfg.allow_pivot)
        plant.set_dac(left, right)
        if math.isnan(t_motion) and (left or right):
            t_motion = t
    return LoopResult(finished, reason, t_motion, t_complete, np.array(truth),
                      np.array(cmds), np.array(compute), pilot.controller,
                      bias.bias_rad if bias is not None else float('nan'),
                      np.array(bias_hist).reshape(-1, 2),
                      np.array(gps_in.positions, dtype=float).reshape(-1, 3), held)


def _stop_points(tracker):
    """point_creator's stop_points: (x, y, direction x, y) of each stop, facing into it.

    As odometry_source reads them from the topic: the direction through its yaw."""
    stops = []
    for index, direction in tracker.stops:
        if direction is None:           # a one-point track: no end line
            continue
        x, y = tracker.points[index][:2]
        yaw = math.atan2(direction[1], direction[0])
        stops.append((float(x), float(y), math.cos(yaw), math.sin(yaw)))
    return stops


class _Receiver:
    """reach_rs_driver for the loop: NMEA text in, the latest fix, status and velocity out.

    Stamped and converted as the node does (``~stamp_source``, the error table of
    ``~epe_quality*``, gnss_status's fix type of each GGA)."""

    def __init__(self, cfg):
        self.cfg = cfg
        self.fix = None             # the latest GpsFix
        self.fix_new = False
        self.vel = None             # a GpsVelocity since the last cycle, or None
        self.gnss = None            # gnss_status: (fix type, receipt time s) of the last GGA
        self.positions = []         # (receipt s, lat, lon) of every fix with a position

    def _stamp(self, utc_s, receipt_s):
        """A sentence's header.stamp (loop time, s), as the node's ~stamp_source has it."""
        if self.cfg.stamp_source != 'gnss' or utc_s is None:
            return receipt_s
        unix_s, _ = gnss_stamp(utc_s, self.cfg.start_time_unix_s + receipt_s)
        return receipt_s if unix_s is None else unix_s - self.cfg.start_time_unix_s

    def receive(self, text, receipt_s):
        """The lines of one epoch, received at loop time ``receipt_s`` (s)."""
        for line in text.split('\r\n'):
            if not line:
                continue
            result = parse_sentence(line)
            if isinstance(result, GgaFix):
                c = navsat_from_gga(result, self.cfg.epe_by_quality)
                self.fix = GpsFix(self._stamp(result.utc_s, receipt_s), receipt_s, c.status,
                                  c.latitude, c.longitude, c.position_covariance,
                                  c.position_covariance_type)
                self.fix_new = True
                if c.latitude is not None and math.isfinite(c.latitude):
                    self.positions.append((receipt_s, c.latitude, c.longitude))
                self.gnss = (gnss_status_from_gga(result).fix_type, receipt_s)
            elif isinstance(result, GroundVelocity):
                self.vel = GpsVelocity(self._stamp(result.utc_s, receipt_s), receipt_s,
                                       result.east_mps, result.north_mps)
