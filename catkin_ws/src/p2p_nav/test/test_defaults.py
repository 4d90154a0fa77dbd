"""Each default in one place: every node's code defaults equal config/robot.yaml (and
fake_robot's equal config/sim.yaml), and sim.launch without arguments runs on robot.yaml.

A node respawned on a new master runs on its code defaults, so they must be the robot's
values. Each node reads its parameters in one ROS-free function (``<pkg>.config.
read_config``); here it reads them from a getter that returns the code default and records
it, and every key of the yaml section must be one the node reads, with that very default.
"""
import math
import pathlib

import pytest
import yaml

from p2p_nav_runtime.params import REQUIRED, Params

REPO = pathlib.Path(__file__).resolve().parents[4]
CONFIG = REPO / 'catkin_ws' / 'src' / 'p2p_nav' / 'config'


class Recorder:
    """A parameter getter that answers every name with its code default, and records it;
    ``required`` answers the parameters without a default."""

    def __init__(self, required=None):
        self.defaults = {}
        self.required = required or {}

    def __call__(self, name, default):
        self.defaults[name] = default
        if default is REQUIRED:
            return self.required[name]
        return default


def code_defaults(read_config, required=None, raw_getter=False):
    rec = Recorder(required)
    read_config(rec if raw_getter else Params(rec))
    return rec.defaults


def same(a, b):
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return math.isclose(a, b, rel_tol=0.0, abs_tol=1e-12)
    return a == b


def readers():
    from drive_controller.config import read_config as drive_controller
    from imu_driver.config import read_config as imu_driver
    from measure_gps_pos.config import read_config as measure_gps_pos
    from motor_driver.config import read_config as motor_driver
    from ntrip_client.config import read_config as ntrip_client
    from odometry_source.config import read_config as odometry_source
    from point_creator.config import read_config as point_creator
    from reach_rs_driver.config import read_config as reach_rs_driver
    return {
        'reach_rs_driver': (reach_rs_driver, None),
        'imu_driver': (imu_driver, None),
        'point_creator': (point_creator, {'waypoint_file': 'track.csv'}),
        'odometry_source': (odometry_source, None),
        'drive_controller': (drive_controller, None),
        'motor_driver': (motor_driver, None),
        'measure_gps_pos': (measure_gps_pos, {'log_file': '/tmp/log.csv'}),
        'ntrip_client': (ntrip_client, None),
    }


def robot_yaml():
    with open(CONFIG / 'robot.yaml') as f:
        return yaml.safe_load(f)


def test_every_node_of_robot_yaml_has_a_reader():
    assert set(robot_yaml()) == set(readers())


@pytest.mark.parametrize('node', sorted(readers()))
def test_code_defaults_equal_robot_yaml(node):
    read_config, required = readers()[node]
    defaults = code_defaults(read_config, required)
    section = robot_yaml()[node] or {}
    unknown = sorted(set(section) - set(defaults))
    assert not unknown, (f'config/robot.yaml {node}: {unknown} are not parameters of '
                         f'{node} (it reads {sorted(defaults)})')
    differ = {k: (v, defaults[k]) for k, v in section.items() if not same(v, defaults[k])}
    assert not differ, (f'config/robot.yaml {node} differs from the code defaults '
                        f'(yaml, code): {differ}')


def test_sim_yaml_names_only_parameters_of_fake_robot():
    # fake_robot's code defaults are the ideal plant (every disturbance 0) by design; the
    # disturbances of the sim live in config/sim.yaml alone. A misspelt key would be
    # silently ignored, so each must be one fake_robot reads.
    from fake_robot.config import read_config
    track = REPO / 'catkin_ws' / 'src' / 'p2p_nav' / 'test' / 'tracks' / 'line_6m.csv'
    defaults = code_defaults(read_config, {'track_file': str(track)}, raw_getter=True)
    with open(CONFIG / 'sim.yaml') as f:
        section = yaml.safe_load(f)
    unknown = sorted(set(section) - set(defaults))
    assert not unknown, f'config/sim.yaml: {unknown} are not parameters of fake_robot'


def test_a_difference_is_caught():
    read_config, _ = readers()['drive_controller']
    defaults = code_defaults(read_config)
    assert defaults['dac_max'] == 300 and not same(1023, defaults['dac_max'])
    assert not same(True, 1) and not same([1.0, 2.0], [1.0])


def test_loop_settings_defaults_equal_robot_yaml():
    # the closed loop's LoopSettings() are the graph's defaults: the same as
    # loop_setup.setup reads from robot.yaml and sim.yaml through the nodes' readers
    # (gains {}: the controller's class defaults, which robot.yaml's equal)
    import dataclasses
    from p2p_nav import loop_setup
    from p2p_nav_core.control import controller_class
    from p2p_nav_core.sim.closed_loop import LoopSettings
    track = REPO / 'catkin_ws' / 'src' / 'p2p_nav' / 'test' / 'tracks' / 'line_6m.csv'
    _, _, read, *_ = loop_setup.setup(str(track))
    default = LoopSettings()
    assert read.gains == controller_class(default.controller).PARAMS
    read = dataclasses.replace(read, gains={})
    # the datum is the track's (its first point), not a parameter of robot.yaml
    differ = {f.name: (getattr(default, f.name), getattr(read, f.name))
              for f in dataclasses.fields(LoopSettings)
              if f.name not in ('datum_lat', 'datum_lon')
              and not same(getattr(default, f.name), getattr(read, f.name))}
    assert not differ, f'LoopSettings defaults differ from robot.yaml (code, yaml): {differ}'


def test_the_loops_config_files_are_read_again_when_they_change(tmp_path):
    # loop_setup parses robot.yaml and sim.yaml once per text they have had, and again when
    # one changes, even to a text of the same size; what it hands out is a copy, so a
    # caller's change stays its own
    from p2p_nav import loop_setup
    track = REPO / 'catkin_ws' / 'src' / 'p2p_nav' / 'test' / 'tracks' / 'line_6m.csv'
    robot = tmp_path / 'robot.yaml'
    robot.write_text(pathlib.Path(loop_setup.ROBOT_YAML).read_text())
    _, _, first, *_ = loop_setup.setup(str(track), robot_yaml=str(robot))
    data = loop_setup._load(str(robot))
    data['odometry_source']['gate_chi2'] = -1.0              # the caller's own copy
    assert loop_setup._load(str(robot))['odometry_source'] != data['odometry_source']
    config = yaml.safe_load(robot.read_text())
    config['odometry_source']['gate_chi2'] = 2.0 * first.gate_chi2 + 1.0
    robot.write_text(yaml.safe_dump(config))
    _, _, second, *_ = loop_setup.setup(str(track), robot_yaml=str(robot))
    assert second.gate_chi2 == 2.0 * first.gate_chi2 + 1.0
    text = robot.read_text()
    old = repr(second.gate_chi2)                       # 37.84 -> 10.00, as long
    same_size = text.replace(f'gate_chi2: {old}', 'gate_chi2: 10.' + '0' * (len(old) - 3))
    assert len(same_size) == len(text) and same_size != text
    robot.write_text(same_size)
    assert loop_setup.setup(str(track), robot_yaml=str(robot))[2].gate_chi2 == 10.0
    robot.write_text('[not, a, mapping]\n')
    with pytest.raises(ValueError, match='robot.yaml: expected a mapping'):
        loop_setup.setup(str(track), robot_yaml=str(robot))


# sim.launch: what the real nodes get without any argument (roslaunch's own loader, no
# master). The sim may only change what a simulated robot really changes.
SIM_OVERRIDES = {
    'reach_rs_driver': {'host', 'port', 'serial_port', 'stamp_source'},
    'imu_driver': {'yaw_offset_rad', 'omega_axis'},
    'point_creator': {'waypoint_file'},
}


def sim_launch_params(argv=()):
    """The parameters sim.launch sets, by roslaunch's own loader (no master)."""
    xmlloader = pytest.importorskip('roslaunch.xmlloader')
    from roslaunch.config import ROSLaunchConfig
    cfg = ROSLaunchConfig()
    xmlloader.XmlLoader().load(str(CONFIG.parent / 'launch' / 'sim.launch'), cfg,
                               argv=['sim.launch'] + list(argv), verbose=False)
    return {k: p.value for k, p in cfg.params.items()}


def check_sim_runs_on(robot, params):
    for node, section in robot.items():
        prefix = f'/{node}/'
        got = {k[len(prefix):]: v for k, v in params.items() if k.startswith(prefix)}
        allowed = SIM_OVERRIDES.get(node, set())
        for key, value in (section or {}).items():
            if key in allowed:
                continue
            assert key in got, f'sim.launch does not load {node}/{key} from robot.yaml'
            assert same(got[key], value), (f'sim.launch gives {node}/{key} = {got[key]!r}, '
                                           f'robot.yaml {value!r}')
        extra = sorted(set(got) - set(section or {}) - allowed)
        assert not extra, f'sim.launch sets {node} parameters robot.yaml does not: {extra}'


def test_sim_launch_without_arguments_runs_on_robot_yaml(tmp_path):
    check_sim_runs_on(robot_yaml(), sim_launch_params())
    # and an edited robot.yaml reaches the sim: every number changed, passed as
    # robot_config (a launch default that repeats a yaml value would hide an edit)
    edited = robot_yaml()
    for section in edited.values():
        for key, value in (section or {}).items():
            if isinstance(value, bool):
                section[key] = not value
            elif isinstance(value, int):
                section[key] = value + 1
            elif isinstance(value, float):
                section[key] = value * 1.5 + 0.125
    path = tmp_path / 'robot.yaml'
    path.write_text(yaml.safe_dump(edited))
    check_sim_runs_on(edited, sim_launch_params([f'robot_config:={path}']))


def test_the_configured_pivot_leaves_the_dac_dead_band():
    # a turn in place runs the wheels at -/+ pivot_omega_radps * wheel_track_m / 2; each
    # must be faster than the fit's zero, -offset / gain (0.1695 m/s for the authors' fit),
    # or both get DAC 0 and the robot does not turn (the authors' 90 deg problem). The
    # margin: the sim's turn slip and pivot slip do not change the wheel speeds, only what
    # they achieve.
    cfg = robot_yaml()
    drive, odo = cfg['drive_controller'], cfg['odometry_source']
    wheel_mps = odo['pivot_omega_radps'] * drive['wheel_track_m'] / 2
    dead_band_mps = -drive['dac_offset'] / drive['dac_gain_per_mps']
    assert wheel_mps > 1.2 * dead_band_mps, (wheel_mps, dead_band_mps)
    assert drive['allow_pivot'] or drive['allow_reverse']
