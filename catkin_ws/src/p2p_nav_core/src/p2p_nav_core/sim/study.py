"""The paper's simulation study (Sections II-III, Figs. 2 and 4), ROS-free.

A kinematic unicycle (x' = v cos theta, y' = v sin theta, theta' = omega) follows a list
of reference points the way the authors' Simulink model did: the target is the current
point; the next point is taken when the robot is within ``d_switch``; the heading error
is the bearing to the target minus the heading, wrapped to (-pi, pi]; x_e, y_e are the
world offset to the target rotated by the heading (eq. 1). Every controller implementing
:class:`p2p_nav_core.control.Controller` runs in it unchanged.

The error reported is the signed distance of the robot to the reference polyline
(positive left of the direction of travel), as in the paper's Figs. 2b and 4b.
"""
from dataclasses import dataclass, field
import math

import numpy as np

from p2p_nav_core.control import ControlInput, make_controller
from p2p_nav_core.control.kinematics import unicycle_arc
from p2p_nav_core.control.trajectory import PointTracker, TrackComplete
from p2p_nav_core.geo.angles import wrap_angle
from p2p_nav_core.geo.polyline import Polyline, resample


@dataclass(frozen=True)
class Scenario:
    """One of the authors' Simulink runs (facts in data/field-data/README.upstream.md)."""

    name: str
    controller: str
    params: dict
    points: np.ndarray
    start: tuple = (0.0, 0.0, -math.pi / 4)
    duration_s: float = 50.0
    d_switch_m: float = 0.25
    dt_s: float = 0.002
    # The authors' ROS point_creator also advances when the distance to the target has not
    # changed (within 1 mm) for d_e_switch calls at 20 Hz; the Simulink model had no such
    # rule (None). Given in seconds here: 100 calls at 20 Hz = 5 s.
    stagnation_switch_s: float = None
    # 'simulink': the current point is the target and sets theta_e (the Simulink model).
    # 'ros': the authors' ROS point_creator (p2p_nav_core.control.trajectory.PointTracker) on the
    # points resampled to ros_spacing_m, called at ros_rate_hz with the command held between
    # calls, as odometry_source does on the robot.
    targeting: str = 'simulink'
    ros_spacing_m: float = 0.02
    ros_arrlength: int = 30
    ros_d_switch_m: float = 0.5
    ros_d_e_switch: int = 100
    ros_rate_hz: float = 20.0


def diagonal(end, n):
    """x = y = linspace(0, end, n): the authors' diagonal reference line.

    ``end``: the last x and y (m); ``n``: the number of points.
    """
    s = np.linspace(0.0, end, n)
    return np.column_stack([s, s])


def paper_scenarios():
    """SMC (Fig. 2), Fuzzy PID (Fig. 4) and the plain PID baseline, as the authors ran them.

    The PID baseline runs at constant speed v = 1 m/s, the SMC's reference speed; the
    authors' text says "constant speed" without a value.
    """
    return [
        Scenario('smc', 'smc', dict(k1=1.0, k2=1.0, k3=1.0, vr=1.0), diagonal(30, 101),
                 duration_s=80.0),
        Scenario('fuzzy_pid', 'fuzzy_pid', dict(kp=1.0, ki=1.0, kd=0.0, n=100.0),
                 diagonal(50, 51), duration_s=50.0),
        Scenario('pid', 'pid', dict(kp=3.0, ki=0.9, kd=3.0, n=100.0, v=1.0),
                 diagonal(100, 101), duration_s=50.0),
    ]


@dataclass
class Result:
    """Time series of one run plus its summary."""

    name: str
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    error_m: np.ndarray          # signed cross-track, positive left
    finished: bool
    summary: dict = field(default_factory=dict)


def simulate(scenario, controller=None, position_noise_m=0.0, heading_noise_rad=0.0,
             seed=0, converge_band_m=0.05):
    """Run a scenario; returns a :class:`Result`.

    ``controller``: a :class:`p2p_nav_core.control.Controller` to use instead of the
    scenario's (it is reset first). ``position_noise_m`` / ``heading_noise_rad``: standard
    deviations of Gaussian noise on the pose the controller sees (the "artificial noise" of
    the paper); the plant and the reported error stay true. ``seed``: the seed of that
    noise; ``converge_band_m``: as in :func:`summarize`.
    """
    ctrl = controller or make_controller(scenario.controller, **scenario.params)
    ctrl.reset()
    rng = np.random.default_rng(seed)
    pts = np.asarray(scenario.points, dtype=float)
    line = Polyline(pts)
    dt = scenario.dt_s
    n = int(round(scenario.duration_s / dt))
    ros = scenario.targeting == 'ros'
    if scenario.targeting not in ('simulink', 'ros'):
        raise ValueError(f'unknown targeting {scenario.targeting!r}')
    if ros:
        tracker = PointTracker(resample(pts, scenario.ros_spacing_m), scenario.ros_arrlength,
                               scenario.ros_d_switch_m, scenario.ros_d_e_switch)
        every = max(1, int(round(1.0 / (scenario.ros_rate_hz * dt))))
    else:
        every = 1
    ctrl_dt = every * dt
    x, y, th = scenario.start
    idx = 0
    omega_meas = 0.0
    v_meas = 0.0
    rec = np.zeros((n + 1, 6))
    finished = False
    k = 0
    stagnant_s = 0.0
    last_d = None
    cmd = (0.0, 0.0)
    for k in range(n + 1):
        if k % every == 0:
            mx = x + rng.normal(0.0, position_noise_m) if position_noise_m else x
            my = y + rng.normal(0.0, position_noise_m) if position_noise_m else y
            mth = th + rng.normal(0.0, heading_noise_rad) if heading_noise_rad else th
            if ros:
                try:
                    x_e, y_e, theta_e = tracker.update(mx, my, mth)
                except TrackComplete:
                    finished = True
            else:
                x_e, y_e, theta_e, idx, stagnant_s, last_d, finished = _simulink_target(
                    scenario, pts, idx, mx, my, mth, dt, stagnant_s, last_d)
            if finished:
                cmd = (0.0, 0.0)
            else:
                c = ctrl.compute(ControlInput(x_e, y_e, theta_e, omega=omega_meas, v=v_meas,
                                              dt=ctrl_dt, cross_track_m=line.cross_track(mx, my)))
                cmd = (c.v, c.omega)
        rec[k] = (k * dt, x, y, th, cmd[0], cmd[1])
        if finished:
            break
        # Exact integration of a constant twist over dt (arc), no drift for straight lines.
        v, w = cmd
        x, y, th = unicycle_arc(x, y, th, v, w, dt)
        th = wrap_angle(th)
        omega_meas, v_meas = w, v
    rec = rec[:k + 1]
    r = line.project_many(rec[:, 1:3])
    err = r['cross_track_m']
    res = Result(scenario.name, rec[:, 0], rec[:, 1], rec[:, 2], rec[:, 3], rec[:, 4], rec[:, 5],
                 err, finished)
    res.summary = summarize(res, converge_band_m)
    return res


def _simulink_target(scenario, pts, idx, mx, my, mth, dt, stagnant_s, last_d):
    """The Simulink model's point switching; returns errors and the updated switch state."""
    last = len(pts) - 1
    while idx < last and math.hypot(pts[idx, 0] - mx, pts[idx, 1] - my) < scenario.d_switch_m:
        idx += 1
    if scenario.stagnation_switch_s is not None and idx < last:
        d = math.hypot(pts[idx, 0] - mx, pts[idx, 1] - my)
        if last_d is not None and abs(d - last_d) < 1e-3 * dt / 0.05:
            stagnant_s += dt
        else:
            stagnant_s = 0.0
        last_d = d
        if stagnant_s >= scenario.stagnation_switch_s:
            idx += 1
            stagnant_s, last_d = 0.0, None
    finished = idx == last and math.hypot(pts[idx, 0] - mx, pts[idx, 1] - my) < scenario.d_switch_m
    dx, dy = pts[idx, 0] - mx, pts[idx, 1] - my
    x_e = math.cos(mth) * dx + math.sin(mth) * dy
    y_e = -math.sin(mth) * dx + math.cos(mth) * dy
    theta_e = wrap_angle(math.atan2(dy, dx) - mth)
    return x_e, y_e, theta_e, idx, stagnant_s, last_d, finished


def summarize(res, converge_band_m=0.05):
    """Peak and RMS error, time to converge into +-band (and stay), error after that.

    ``res``: a :class:`Result`; ``converge_band_m``: the band (m). Returns a dict.
    """
    a = np.abs(res.error_m)
    outside = np.nonzero(a > converge_band_m)[0]
    if len(outside) == 0:
        i_conv = 0
    elif outside[-1] == len(a) - 1:
        i_conv = None
    else:
        i_conv = outside[-1] + 1
    after = a[i_conv:] if i_conv is not None else a[-1:]
    dist = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(res.x), np.diff(res.y)))])
    return {
        'controller': res.name,
        'max_abs_error_m': float(a.max()),
        'rms_error_m': float(np.sqrt(np.mean(res.error_m ** 2))),
        'converge_time_s': float(res.t[i_conv]) if i_conv is not None else float('nan'),
        'max_abs_error_after_converge_m': float(after.max()),
        'distance_m': float(dist[-1]),
        'duration_s': float(res.t[-1]),
        'finished': bool(res.finished),
    }
