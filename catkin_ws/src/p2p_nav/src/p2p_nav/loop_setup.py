"""The ROS-free closed loop (p2p_nav_core.sim.closed_loop) set up as sim.launch sets up the
graph: config/robot.yaml and config/sim.yaml read through the nodes' own config readers
(fake_robot, point_creator, odometry_source, reach_rs_driver, imu_driver, drive_controller),
the track loaded as point_creator loads it.

So the loop runs on the very parameters the graph runs on, and an edit of robot.yaml moves
both. Overrides are per node, by parameter name, as ``<param>`` tags in a launch file give
them (``{'odometry_source': {'controller': 'pid'}}``).
"""
import copy
import functools
import os

import yaml

from drive_controller.config import read_config as read_drive_config
from fake_robot.config import read_config as read_sim_config
from fake_robot.run_judge import RunJudge
from imu_driver.config import read_config as read_imu_config
from odometry_source.config import read_config as read_odometry_config
from p2p_nav_core.sim.closed_loop import LoopSettings, run_loop
from p2p_nav_core.sim.plant import start_pose
from p2p_nav_runtime.params import ParamError, Params
from point_creator.config import read_config as read_point_config
from point_creator.track import load_map_track
from reach_rs_driver.config import read_config as read_reach_config

PACKAGE = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..'))
ROBOT_YAML = os.path.join(PACKAGE, 'config', 'robot.yaml')
SIM_YAML = os.path.join(PACKAGE, 'config', 'sim.yaml')


def _getter(section):
    def get(name, default):
        return section.get(name, default)
    return get


def _load(path):
    """The mapping a YAML file holds, as a fresh copy the caller may change.

    robot.yaml holds {node: {param: value}}, sim.yaml fake_robot's parameters. Parsed once
    per process for each text the file has had: the fit and a prediction set up hundreds
    of runs from the same two files, and parsing them took half of a run's setup. Keyed by
    the text itself, read every time (a few kB), so an edit is never missed."""
    with open(path) as f:
        text = f.read()
    return copy.deepcopy(_parsed(path, text))


@functools.lru_cache(maxsize=16)
def _parsed(path, text):
    """The YAML ``text`` of the file ``path`` (named in the error), parsed."""
    data = yaml.safe_load(text) or {}
    if not isinstance(data, dict):
        raise ValueError(f'{path}: expected a mapping of node names')
    return data


def setup(track_file, seed=1, overrides=None, robot_yaml=ROBOT_YAML, sim_yaml=SIM_YAML):
    """(track_xy, start, LoopSettings, plant, gps, imu params) for a run of ``track_file``
    with fake_robot's ``seed``; ``overrides``: {node: {param: value}} over the YAML files.
    A bad parameter raises the nodes' ParamError naming it."""
    over = overrides or {}
    robot = _load(robot_yaml)
    sim = _load(sim_yaml)
    sim.update({'track_file': track_file, 'seed': seed}, **over.get('fake_robot', {}))
    sim_cfg = read_sim_config(_getter(sim))
    pc = {**robot.get('point_creator', {}), 'waypoint_file': track_file,
          **over.get('point_creator', {})}
    pc_cfg = read_point_config(Params(_getter(pc)))
    od = dict(robot.get('odometry_source', {}), **over.get('odometry_source', {}))
    od_cfg = read_odometry_config(Params(_getter(od)))
    if od_cfg.authors_axes != pc_cfg.authors_axes:
        # the graph would rebuild the target in other axes than point_creator answers in
        raise ParamError(f'~authors_axes: point_creator has {pc_cfg.authors_axes}, '
                         f'odometry_source {od_cfg.authors_axes}; they must be the same')
    dc = dict(robot.get('drive_controller', {}), **over.get('drive_controller', {}))
    dc_cfg = read_drive_config(Params(_getter(dc)))
    imu = dict(robot.get('imu_driver', {}), **over.get('imu_driver', {}))
    imu_cfg = read_imu_config(Params(_getter(imu)))
    # sim.launch sets reach_rs_driver's stamp_source to gnss (fake_robot's clock is GNSS's)
    reach = {**robot.get('reach_rs_driver', {}), 'stamp_source': 'gnss',
             **over.get('reach_rs_driver', {})}
    reach_cfg = read_reach_config(Params(_getter(reach)))
    track = load_map_track(track_file, pc_cfg.datum_lat, pc_cfg.datum_lon, pc_cfg.d_traject,
                           pc_cfg.max_gap_m, pc_cfg.corner_angle_rad, pc_cfg.corner_simplify_m)
    xy = track.points_xy
    start = start_pose(xy, sim_cfg.start_offset_m, sim_cfg.start_yaw_rad,
                       start_station_m=sim_cfg.start_station_m)
    settings = LoopSettings(
        control_period_s=od_cfg.period_s, gps_rate_hz=sim_cfg.gps_rate_hz,
        imu_rate_hz=sim_cfg.imu_rate_hz,
        gps_hdop=sim_cfg.gps_hdop, gps_num_sats=sim_cfg.gps_num_sats,
        start_time_unix_s=sim_cfg.start_time_unix_s, datum_lat=track.frame.datum_lat,
        datum_lon=track.frame.datum_lon, epe_by_quality=dict(reach_cfg.epe_by_quality),
        stamp_source=reach_cfg.stamp_source,
        controller=od_cfg.controller, gains=dict(od_cfg.gains),
        arrlength=pc_cfg.arrlength, d_switch=pc_cfg.d_switch, d_e_switch=pc_cfg.d_e_switch,
        end_tolerance_m=pc_cfg.end_tolerance_m, corner_angle_rad=pc_cfg.corner_angle_rad,
        corner_simplify_m=pc_cfg.corner_simplify_m,
        max_advance_per_call=pc_cfg.max_advance_per_call, start_at=pc_cfg.start_at,
        authors_axes=pc_cfg.authors_axes, authors_pose=od_cfg.authors_pose,
        authors_omega=od_cfg.authors_omega,
        kalman_model=od_cfg.kalman_model,
        process_noise=tuple(od_cfg.process_noise), gate_chi2=od_cfg.gate_chi2,
        max_rejected_s=od_cfg.max_rejected_s, consistent_fixes=od_cfg.consistent_fixes,
        fix_timeout_s=od_cfg.fix_timeout_s, on_float=od_cfg.on_float, on_dgps=od_cfg.on_dgps,
        on_single=od_cfg.on_single, float_speed_mps=od_cfg.float_speed_mps,
        fix_type_hold_s=od_cfg.fix_type_hold_s, imu_timeout_s=imu_cfg.timeout_s,
        end_decel_mps2=od_cfg.end_decel_mps2, end_speed_mps=od_cfg.end_speed_mps,
        max_lateral_accel_mps2=od_cfg.max_lateral_accel_mps2,
        max_turn_rate_radps=od_cfg.max_turn_rate_radps,
        curvature_preview_s=od_cfg.curvature_preview_s,
        pivot_enter_rad=od_cfg.pivot_enter_rad, pivot_exit_rad=od_cfg.pivot_exit_rad,
        pivot_omega_radps=od_cfg.pivot_omega_radps,
        pivot_max_omega_radps=od_cfg.pivot_max_omega_radps,
        heading_bias_time_constant_s=od_cfg.heading_bias_time_constant_s,
        heading_bias_max_rad=od_cfg.heading_bias_max_rad,
        antenna_x_m=od_cfg.antenna_x_m, antenna_y_m=od_cfg.antenna_y_m,
        allow_pivot=dc_cfg.allow_pivot, allow_reverse=dc_cfg.allow_reverse,
        drive_fit=dc_cfg.fit, drive_wheel_track_m=dc_cfg.wheel_track_m)
    return xy, start, settings, sim_cfg.plant, sim_cfg.gps, sim_cfg.imu


def judge(result, track_xy, settle_distance_m=2.0):
    """sim_monitor's summary of a :class:`LoopResult`: RunJudge fed the same ground truth,
    commands and completion; plus ``cross_track_after_settle`` beyond ``settle_distance_m``.
    """
    j = RunJudge(timeout_s=1e9, settle_distance_m=settle_distance_m)
    j.set_track(track_xy)
    t0 = result.truth[0, 0] if len(result.truth) else 0.0
    j.start(t0)
    for t, v, w in result.commands:
        j.add_cmd(t, v, w)
    for t, x, y, v in result.truth:
        j.add_truth(t, x, y, v)
    if result.finished:
        j.set_complete(result.t_complete_s)
    return j.summary()


def run(track_file, seed=1, overrides=None, settle_distance_m=2.0, **kw):
    """Set up, run and judge one closed-loop run: (summary dict, LoopResult)."""
    xy, start, settings, plant, gps, imu = setup(track_file, seed, overrides, **kw)
    result = run_loop(xy, start, settings, plant, gps, imu, seed=seed)
    return judge(result, xy, settle_distance_m), result
