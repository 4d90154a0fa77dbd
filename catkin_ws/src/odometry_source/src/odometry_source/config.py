"""odometry_source's parameters, each with its one code default (ROS-free).

The filter's defaults are p2p_nav_core.estimation's, the gains those of the controller's
class (``PARAMS``: the SMC's are the authors' final field gains); all equal
config/robot.yaml's odometry_source section (a unit test compares them).

The controller and its gains are read the same way at start-up and live
(:func:`read_controller`): a gain must be a finite number (not a boolean, not a string)
that the controller accepts, or the change is refused naming it.
"""
from dataclasses import dataclass

from p2p_nav_core.control import make_controller
from p2p_nav_core.control.pivot import (DEFAULT_ENTER_RAD, DEFAULT_EXIT_RAD,
                                        DEFAULT_MAX_OMEGA_RADPS, DEFAULT_OMEGA_RADPS,
                                        PivotTurn, default_max_omega_radps)
from p2p_nav_core.control.speed import (DEFAULT_CURVATURE_PREVIEW_S, DEFAULT_END_DECEL_MPS2,
                                        DEFAULT_END_SPEED_MPS, DEFAULT_MAX_LATERAL_ACCEL_MPS2,
                                        DEFAULT_MAX_TURN_RATE_RADPS)
from p2p_nav_core.estimation.heading_bias import DEFAULT_MAX_BIAS_RAD, DEFAULT_TIME_CONSTANT_S
from p2p_nav_core.control.base import controller_class
from p2p_nav_core.estimation.estimator import DEFAULT_FIX_TIMEOUT_S
from p2p_nav_core.estimation.fix_gate import (DEFAULT_CONSISTENT_FIXES, DEFAULT_GATE_CHI2,
                                              DEFAULT_MAX_REJECTED_S)
from p2p_nav_core.estimation.fix_policy import (ACTIONS, DEFAULT_FIX_TYPE_HOLD_S,
                                                DEFAULT_FLOAT_SPEED_MPS, DEFAULT_ON_DGPS,
                                                DEFAULT_ON_FLOAT, DEFAULT_ON_SINGLE)
from p2p_nav_core.estimation.kalman import DEFAULT_MODEL, MODELS
from p2p_nav_core.estimation.measurements import DEFAULT_PROCESS_NOISE, process_noise
from p2p_nav_runtime.params import ParamError

DEFAULT_CONTROLLER = 'smc'


@dataclass(frozen=True)
class OdometryConfig:
    """What odometry_source runs with."""

    rate_hz: float              # Kalman prediction and control rate (Hz)
    fix_timeout_s: float        # no fix consistent with the estimate this long -> zero (s)
    service_timeout_s: float    # wait for the point / Angle services per call (s)
    map_frame: str
    base_frame: str
    publish_tf: bool
    kalman_model: str           # cv | paper
    process_noise: tuple        # per-cycle variances [X, vX, Y, vY, theta, omega]
    gate_chi2: float            # fix gate (0 = off)
    max_rejected_s: float       # rejections this long -> filter re-initialised (s)
    consistent_fixes: int       # accepted fixes in a row before motion after a (re)start
    controller: str             # registered controller name
    gains: dict                 # its parameters
    fault_injection: bool       # test hook: ~inject_fault raises in the next cycle
    # what to do per fix type (p2p_nav_core.estimation.fix_policy): stop | slow | continue
    on_float: str = DEFAULT_ON_FLOAT
    on_dgps: str = DEFAULT_ON_DGPS
    on_single: str = DEFAULT_ON_SINGLE
    float_speed_mps: float = DEFAULT_FLOAT_SPEED_MPS     # the 'slow' speed cap (m/s)
    fix_type_hold_s: float = DEFAULT_FIX_TYPE_HOLD_S     # a better fix type must hold (s)
    # the approach to the track's last point (p2p_nav_core.control.speed.approach_speed)
    end_decel_mps2: float = DEFAULT_END_DECEL_MPS2
    end_speed_mps: float = DEFAULT_END_SPEED_MPS
    # the speed the curvature ahead allows (p2p_nav_core.control.speed.curvature_speed)
    max_lateral_accel_mps2: float = DEFAULT_MAX_LATERAL_ACCEL_MPS2
    max_turn_rate_radps: float = DEFAULT_MAX_TURN_RATE_RADPS
    curvature_preview_s: float = DEFAULT_CURVATURE_PREVIEW_S
    # the GNSS antenna in base_link: forward, left of the turning centre (m)
    antenna_x_m: float = 0.0
    antenna_y_m: float = 0.0
    # point's x_e, y_e in the authors' axes (point_creator's ~authors_axes: the same)
    authors_axes: bool = False
    # point asked with the authors' pose: the last fix on their single-precision UTM grid
    # (p2p_nav_core.geo.geodesy.Float32Utm: 0.5 m of northing on their field), the IMU yaw
    authors_pose: bool = False
    # the controller's measured turn rate (ControlInput.omega) as the authors' imu_driver
    # gave it: the gyro's y axis, a level robot's pitch rate, about 0, taken as 0 (the
    # filter and the turn in place keep the yaw rate)
    authors_omega: bool = False
    # turning in place (p2p_nav_core.control.pivot): above this |theta_e| (rad, 0 = never),
    # down to this one, at this rate (rad/s), raised up to the last one when it stalls
    pivot_enter_rad: float = DEFAULT_ENTER_RAD
    pivot_exit_rad: float = DEFAULT_EXIT_RAD
    pivot_omega_radps: float = DEFAULT_OMEGA_RADPS
    pivot_max_omega_radps: float = DEFAULT_MAX_OMEGA_RADPS
    # the IMU heading bias from the GPS course (p2p_nav_core.estimation.heading_bias):
    # its time constant (s, 0 = not estimated) and its cap (rad)
    heading_bias_time_constant_s: float = DEFAULT_TIME_CONSTANT_S
    heading_bias_max_rad: float = DEFAULT_MAX_BIAS_RAD

    @property
    def period_s(self):
        return 1.0 / self.rate_hz


def read_controller(params):
    """(name, gains) of ``~controller`` and its gains, checked as the controller checks them.

    A gain ``k`` of the controller is the parameter ``~<ROS_PREFIX>k`` (smc: ``~k1``; pid:
    ``~pid_kp``...) with the class's ``PARAMS`` as defaults and ``RANGES`` as bounds;
    raises ParamError naming what is wrong. The same reading serves the start-up and every
    live change (dynamic_reconfigure)."""
    name = params.string('controller', DEFAULT_CONTROLLER)
    try:
        cls = controller_class(name)
    except ValueError as e:
        raise ParamError(f'~controller {name!r}: {e}') from None
    gains = {k: params.number(cls.ROS_PREFIX + k, default) for k, default in cls.PARAMS.items()}
    try:
        make_controller(name, **gains)
    except ValueError as e:
        raise ParamError(f'~controller {name!r}: {e}') from None
    return name, gains


def read_config(params):
    """Read and check every parameter with ``params`` (p2p_nav_runtime.params.Params);
    raises its ParamError naming the parameter."""
    rate_hz = params.number('rate_hz', 20.0, positive=True)
    fix_timeout_s = params.timeout_longer_than_period(
        'fix_timeout_s', params.number('fix_timeout_s', DEFAULT_FIX_TIMEOUT_S, positive=True),
        'rate_hz', 1.0 / rate_hz)
    service_timeout_s = params.number('service_timeout_s', 0.2, positive=True)
    map_frame = params.string('map_frame', 'map')
    base_frame = params.string('base_frame', 'base_link')
    publish_tf = params.boolean('publish_tf', True)
    model = params.string('kalman_model', DEFAULT_MODEL, choices=MODELS)
    try:
        q = process_noise(params.raw('process_noise', list(DEFAULT_PROCESS_NOISE)))
    except ValueError as e:
        raise ParamError(f'~{e}') from None
    gate_chi2 = params.number('gate_chi2', DEFAULT_GATE_CHI2, nonnegative=True)
    max_rejected_s = params.number('max_rejected_s', DEFAULT_MAX_REJECTED_S, positive=True)
    consistent_fixes = params.integer('consistent_fixes', DEFAULT_CONSISTENT_FIXES, 1, 1000)
    name, gains = read_controller(params)
    fault_injection = params.boolean('fault_injection', False)
    pivot = {k: params.number(k, d) for k, d in (
        ('pivot_enter_rad', DEFAULT_ENTER_RAD), ('pivot_exit_rad', DEFAULT_EXIT_RAD),
        ('pivot_omega_radps', DEFAULT_OMEGA_RADPS))}
    pivot['pivot_max_omega_radps'] = params.number(
        'pivot_max_omega_radps', default_max_omega_radps(pivot['pivot_omega_radps']))
    try:
        PivotTurn(pivot['pivot_enter_rad'], pivot['pivot_exit_rad'], pivot['pivot_omega_radps'],
                  pivot['pivot_max_omega_radps'])
    except ValueError as e:
        raise ParamError(f'~{e}') from None
    policy = {k: params.string(k, d, choices=ACTIONS) for k, d in (
        ('on_float', DEFAULT_ON_FLOAT), ('on_dgps', DEFAULT_ON_DGPS),
        ('on_single', DEFAULT_ON_SINGLE))}
    return OdometryConfig(
        rate_hz, fix_timeout_s, service_timeout_s, map_frame, base_frame, publish_tf, model, q,
        gate_chi2, max_rejected_s, consistent_fixes, name, gains, fault_injection,
        float_speed_mps=params.number('float_speed_mps', DEFAULT_FLOAT_SPEED_MPS,
                                      positive=True),
        fix_type_hold_s=params.number('fix_type_hold_s', DEFAULT_FIX_TYPE_HOLD_S,
                                      nonnegative=True),
        end_decel_mps2=params.number('end_decel_mps2', DEFAULT_END_DECEL_MPS2, positive=True),
        end_speed_mps=params.number('end_speed_mps', DEFAULT_END_SPEED_MPS, positive=True),
        max_lateral_accel_mps2=params.number('max_lateral_accel_mps2',
                                             DEFAULT_MAX_LATERAL_ACCEL_MPS2, positive=True),
        max_turn_rate_radps=params.number('max_turn_rate_radps', DEFAULT_MAX_TURN_RATE_RADPS,
                                          positive=True),
        curvature_preview_s=params.number('curvature_preview_s', DEFAULT_CURVATURE_PREVIEW_S,
                                          nonnegative=True),
        antenna_x_m=params.number('antenna_x_m', 0.0, lo=-5.0, hi=5.0),
        antenna_y_m=params.number('antenna_y_m', 0.0, lo=-5.0, hi=5.0),
        authors_axes=params.boolean('authors_axes', False),
        authors_pose=params.boolean('authors_pose', False),
        authors_omega=params.boolean('authors_omega', False),
        heading_bias_time_constant_s=params.number(
            'heading_bias_time_constant_s', DEFAULT_TIME_CONSTANT_S, nonnegative=True),
        heading_bias_max_rad=params.number('heading_bias_max_rad', DEFAULT_MAX_BIAS_RAD,
                                           lo=0.001, hi=1.0),
        **pivot, **policy)
