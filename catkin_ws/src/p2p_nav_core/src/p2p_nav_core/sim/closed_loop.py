"""A ROS-free closed loop of the robot, in sim time, over the code the nodes run.

One process, no master, no sockets: fake_robot's plant and sensor models
(:mod:`p2p_nav_core.sim.plant`), imu_driver's Angle answer (``heading_from_imu``),
point_creator's tracker (eq. 1, :class:`PointTracker`), odometry_source's estimator, fix
gate, heading-bias estimator, turn in place, controller and speed caps, and
drive_controller's twist-to-DAC mapping (``dac_pair``), called in the graph's order at the
graph's rates: the plant every ``step_s`` (0.01 s), the IMU at 50 Hz, the GPS at 10 Hz
with its latency, the control cycle at 20 Hz. A field-line run of 44 s of sim time takes
about 0.4 s here (about 110 x real time), against 44 s (or 6 s at speedup 20) for the
graph.

What it leaves out, and why the result still matches the graph's: the NMEA round trip
(fake_robot writes GGA/RMC, reach_rs_driver parses them: the same positions to well under a
millimetre), the ROS transport (a few milliseconds of delay inside one 50 ms tick), the
fix-type policy (the default sim is RTK fixed throughout) and the GPS/IMU fault windows.
The fix covariance is reach_rs_driver's for an RTK-fixed GGA, (HDOP x epe_quality4)^2.

It is the benchmark's loop (``scripts/benchmark_controllers``) and the start of the
calibrated twin's (issue 13). :func:`run_loop` returns a :class:`LoopResult` with the
ground truth at 50 Hz, the commands and the controller's compute time per cycle; score it
with fake_robot's ``RunJudge`` as sim_monitor does.
"""
from dataclasses import dataclass, field
import math
import time

import numpy as np

from p2p_nav_core.control import ControlInput, make_controller
from p2p_nav_core.control.base import controller_dt
from p2p_nav_core.control.kinematics import dac_pair
from p2p_nav_core.control.path import PathTracker
from p2p_nav_core.control.pivot import (DEFAULT_ENTER_RAD, DEFAULT_EXIT_RAD,
                                        DEFAULT_OMEGA_RADPS, PivotTurn)
from p2p_nav_core.control.speed import (DEFAULT_CURVATURE_PREVIEW_S, DEFAULT_END_DECEL_MPS2,
                                        DEFAULT_END_SPEED_MPS, DEFAULT_MAX_LATERAL_ACCEL_MPS2,
                                        DEFAULT_MAX_TURN_RATE_RADPS, approach_speed,
                                        curvature_speed, limit_speed)
from p2p_nav_core.control.trajectory import (DEFAULT_ARRLENGTH, DEFAULT_CORNER_ANGLE_RAD,
                                             DEFAULT_CORNER_SIMPLIFY_M, DEFAULT_D_E_SWITCH,
                                             DEFAULT_D_SWITCH_M, DEFAULT_END_TOLERANCE_M,
                                             PointTracker, TrackComplete)
from p2p_nav_core.estimation.estimator import (DEFAULT_FIX_TIMEOUT_S, Fix, Heading,
                                               PoseEstimator, Velocity)
from p2p_nav_core.estimation.fix_gate import (DEFAULT_CONSISTENT_FIXES, DEFAULT_GATE_CHI2,
                                              DEFAULT_MAX_REJECTED_S, FixGate)
from p2p_nav_core.estimation.heading_bias import (DEFAULT_MAX_BIAS_RAD, DEFAULT_TIME_CONSTANT_S,
                                                  HeadingBiasEstimator)
from p2p_nav_core.estimation.imu import DEFAULT_TIMEOUT_S as DEFAULT_IMU_TIMEOUT_S
from p2p_nav_core.estimation.imu import heading_from_imu
from p2p_nav_core.estimation.kalman import DEFAULT_MODEL
from p2p_nav_core.estimation.measurements import DEFAULT_PROCESS_NOISE, angle_variances
from p2p_nav_core.geo.angles import yaw_to_quaternion
from p2p_nav_core.nmea.parse import DEFAULT_EPE_BY_QUALITY
from p2p_nav_core.nmea.write import DEFAULT_HDOP, QUALITY_RTK_FIXED
from p2p_nav_core.sim.plant import (DiffDrivePlant, GpsModel, GpsParams, ImuModel, ImuParams,
                                    PlantParams, SimRandom, StateHistory)

ZERO = (0.0, 0.0)


@dataclass
class LoopSettings:
    """The graph's parameters that shape the loop (config/robot.yaml's names and units).

    The defaults are config/robot.yaml's; ``scripts/benchmark_controllers`` reads them from
    that file through the nodes' own config readers, so a change there reaches the loop.
    """

    control_period_s: float = 0.05         # odometry_source 1 / rate_hz
    gps_rate_hz: float = 10.0               # fake_robot gps_rate_hz
    imu_rate_hz: float = 50.0               # fake_robot imu_rate_hz
    # reach_rs_driver's sigma of an RTK-fixed GGA: HDOP (fake_robot's) x epe_quality4
    fix_sigma_m: float = DEFAULT_HDOP * DEFAULT_EPE_BY_QUALITY[QUALITY_RTK_FIXED]
    controller: str = 'smc'
    gains: dict = field(default_factory=dict)
    arrlength: int = DEFAULT_ARRLENGTH      # point_creator
    d_switch: float = DEFAULT_D_SWITCH_M
    d_e_switch: int = DEFAULT_D_E_SWITCH
    end_tolerance_m: float = DEFAULT_END_TOLERANCE_M
    corner_angle_rad: float = DEFAULT_CORNER_ANGLE_RAD
    corner_simplify_m: float = DEFAULT_CORNER_SIMPLIFY_M
    kalman_model: str = DEFAULT_MODEL       # odometry_source
    process_noise: tuple = DEFAULT_PROCESS_NOISE
    gate_chi2: float = DEFAULT_GATE_CHI2
    max_rejected_s: float = DEFAULT_MAX_REJECTED_S
    consistent_fixes: int = DEFAULT_CONSISTENT_FIXES
    fix_timeout_s: float = DEFAULT_FIX_TIMEOUT_S
    imu_timeout_s: float = DEFAULT_IMU_TIMEOUT_S    # imu_driver timeout_s
    end_decel_mps2: float = DEFAULT_END_DECEL_MPS2
    end_speed_mps: float = DEFAULT_END_SPEED_MPS
    max_lateral_accel_mps2: float = DEFAULT_MAX_LATERAL_ACCEL_MPS2
    max_turn_rate_radps: float = DEFAULT_MAX_TURN_RATE_RADPS
    curvature_preview_s: float = DEFAULT_CURVATURE_PREVIEW_S
    pivot_enter_rad: float = DEFAULT_ENTER_RAD
    pivot_exit_rad: float = DEFAULT_EXIT_RAD
    pivot_omega_radps: float = DEFAULT_OMEGA_RADPS
    heading_bias_time_constant_s: float = DEFAULT_TIME_CONSTANT_S
    heading_bias_max_rad: float = DEFAULT_MAX_BIAS_RAD
    antenna_x_m: float = 0.0
    antenna_y_m: float = 0.0
    allow_pivot: bool = True                # drive_controller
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
                           corner_simplify_m=cfg.corner_simplify_m)
    # point_creator's stop_points (every corner and the last point) split the path
    path = PathTracker(track_xy, stops_xy=[tracker.points[i][:2] for i, _ in tracker.stops])
    gate = FixGate(cfg.gate_chi2, cfg.max_rejected_s, cfg.consistent_fixes)
    est = PoseEstimator(cfg.kalman_model, cfg.process_noise, gate, period,
                        history_s=max(1.0, cfg.fix_timeout_s + 2 * period),
                        antenna=(cfg.antenna_x_m, cfg.antenna_y_m))
    bias = (HeadingBiasEstimator(cfg.heading_bias_time_constant_s,
                                 max_bias_rad=cfg.heading_bias_max_rad)
            if cfg.heading_bias_time_constant_s > 0.0 else None)
    pivot = PivotTurn(cfg.pivot_enter_rad, cfg.pivot_exit_rad, cfg.pivot_omega_radps)
    ctrl = make_controller(cfg.controller, **cfg.gains)
    fit = pp.fit()
    fix_var = cfg.fix_sigma_m ** 2
    fix_cov = np.array([[fix_var, 0.0], [0.0, fix_var]])
    fix_cov.setflags(write=False)

    truth, cmds, compute, bias_hist = [], [], [], []
    fix = vel = None
    fix_new = vel_new = False
    angle = None                        # (Heading answer, receipt time)
    last_corner = None
    last_control_s = None
    t_motion = t_complete = math.nan
    reason, finished = 'timeout', False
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
            angle = (_imu_answer(*imu.measure(state), ip), t)
        if k % gps_every == 0:
            sample = gps.measure(history.at(t - gp.latency_s))
            if sample is not None and sample.status == 'fix':
                # the sim's reach_rs_driver stamps a fix with its sentence's UTC time
                # (stamp_source: gnss), the epoch measured latency_s ago
                epoch_s = t - gp.latency_s
                fix, fix_new = Fix(epoch_s, sample.x_m, sample.y_m, fix_cov), True
                vel, vel_new = Velocity(epoch_s, sample.vx_mps, sample.vy_mps), True
        if k % ctl_every:
            continue
        if not math.isnan(t_complete):
            if t - t_complete >= cfg.stop_after_s:
                break
            plant.set_dac(0, 0)
            continue
        # --- odometry_source's cycle -------------------------------------------------
        cmd, why = ZERO, ''
        if fix is None or t - fix.stamp_s + period > cfg.fix_timeout_s:
            why = 'no fix'
            est.reset()
        elif angle is None or t - angle[1] > cfg.imu_timeout_s:
            why = 'no heading'
        else:
            a = angle[0]
            var_ang, var_om = angle_variances(a.std_dev_ang, a.std_dev_omega)
            yaw = a.angle
            if bias is not None:
                bias.add_heading(t, yaw)
                yaw = bias.corrected(yaw)
            result = est.step(t, fix, fix_new, vel if vel_new else None,
                              Heading(yaw, var_ang, a.omega, var_om))
            if fix_new and result.verdict == 'accept' and bias is not None:
                bias.add_fix(fix.stamp_s, fix.x_m, fix.y_m, cfg.fix_sigma_m)
            fix_new = vel_new = False
            if result.verdict == 'reinit':
                why = 'filter reset'
            elif t - est.last_accepted_s + period > cfg.fix_timeout_s:
                why = 'no consistent fix'
            elif not est.trusted:
                why = 'waiting for consistent fixes'
        if not why:
            x, y, theta = est.pose
            try:
                err = tracker.update(x, y, theta)          # point_creator's GetPoint
            except TrackComplete:
                t_complete, finished, reason = t, True, 'complete'
                plant.set_dac(0, 0)
                continue
            cmd, why, computed = _control(cfg, t, est, tracker, path, pivot, ctrl, err,
                                          angle[0], last_control_s, last_corner, compute)
            last_corner = _corner_at_target(tracker)
            last_control_s = t if computed else None
        if why:
            ctrl.reset()
            path.reset()
            last_control_s = None
            last_corner = None
            if pivot.active:
                pivot.interrupt()
        est.set_command(t, cmd)
        cmds.append((t, cmd[0], cmd[1]))
        if bias is not None:
            bias_hist.append((t, bias.bias_rad))
        left, right = dac_pair(cmd[0], cmd[1], fit, pp.wheel_track_m,
                               allow_pivot=cfg.allow_pivot)
        plant.set_dac(left, right)
        if math.isnan(t_motion) and (left or right):
            t_motion = t
    return LoopResult(finished, reason, t_motion, t_complete, np.array(truth),
                      np.array(cmds), np.array(compute), ctrl,
                      bias.bias_rad if bias is not None else float('nan'),
                      np.array(bias_hist).reshape(-1, 2))


def _stop_at_target(tracker):
    """(stop x, y, direction x, y, is the last) when the target is a stop, else None."""
    i = tracker.index
    d = tracker.stop_direction(i)
    if d is None:
        return None
    p = tracker.points[i]
    return float(p[0]), float(p[1]), float(d[0]), float(d[1]), i == len(tracker.points) - 1


def _corner_at_target(tracker):
    stop = _stop_at_target(tracker)
    return (stop[0], stop[1]) if stop is not None and not stop[4] else None


def _control(cfg, t, est, tracker, path, pivot, ctrl, err, ang, last_control_s, last_corner,
             compute):
    """The tracking part of odometry_source's cycle: pivot, controller, caps; returns the
    command, why it is zero ('' if not) and whether the controller computed it."""
    corner = _corner_at_target(tracker)
    if last_corner is not None and corner != last_corner:
        pivot.arm()
    turn = pivot.update(err.theta_e)
    if turn is not None:
        ctrl.reset()                    # it takes over afresh after the turn
        return (0.0, turn), '', False
    x, y, theta = est.pose
    s = est.x
    floor, horizon = path.leg_for(tracker.target)
    preview = path.preview(x, y, theta, horizon, floor)
    dt = controller_dt(t, last_control_s, cfg.control_period_s)
    c0 = time.perf_counter()
    out = ctrl.compute(ControlInput(x_e=err.x_e, y_e=err.y_e, theta_e=err.theta_e,
                                    omega=ang.omega, v=math.hypot(s[1], s[3]), dt=dt,
                                    path=preview))
    compute.append(time.perf_counter() - c0)
    if not (math.isfinite(out.v) and math.isfinite(out.omega)):
        return ZERO, 'non-finite command', True
    cap = curvature_speed(preview, abs(out.v), cfg.max_lateral_accel_mps2,
                          cfg.max_turn_rate_radps, cfg.curvature_preview_s)
    stop = _stop_at_target(tracker)
    if stop is not None:
        sx, sy, dx, dy, _ = stop
        remaining = -((x - sx) * dx + (y - sy) * dy)
        cap = min(cap, approach_speed(remaining, cfg.end_decel_mps2, cfg.end_speed_mps))
    return limit_speed(out.v, out.omega, cap), '', True
