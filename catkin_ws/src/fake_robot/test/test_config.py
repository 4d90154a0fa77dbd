"""fake_robot parameter reading and validation (ROS-free), and that config/sim.yaml holds
exactly the node's parameters, each documented."""
import os
import re

import pytest
import yaml

from fake_robot.config import (GPS_PARAMS, IMU_PARAMS, NODE_DEFAULTS, PLANT_PARAMS,
                               ConfigError, parse_fault, read_config, unread_params)
from p2p_nav_core.sim.plant import GpsEvent, ImuFault

HERE = os.path.dirname(os.path.abspath(__file__))
SIM_YAML = os.path.normpath(os.path.join(HERE, '..', '..', '..', '..', 'config', 'sim.yaml'))


def cfg(**params):
    params.setdefault('track_file', '/some/track.csv')
    return read_config(lambda name, default: params.get(name, default))


def test_defaults():
    c = cfg()
    assert c.plant.wheel_track_m == 0.46
    assert c.plant.dac_max == 300
    assert c.gps_rate_hz == 10.0 and c.imu_rate_hz == 50.0
    assert c.period_steps(c.gps_rate_hz) == 10       # 0.1 s / 0.01 s
    assert c.period_steps(c.imu_rate_hz) == 2
    assert c.input == 'steering' and c.gps.events == ()
    assert c.sync_topics == ('steering_topic', 'cmd_vel', 'fix') and c.sync_max_lag_s == 0.12
    assert cfg(sync_max_lag_s=0).sync_max_lag_s == 0.0          # 0 = no pacing
    assert c.wait_for_subscribers == () and c.wait_for_subscribers_s == 10.0
    w = cfg(wait_for_subscribers=[' sim_monitor', 'record_run'], wait_for_subscribers_s=2)
    assert w.wait_for_subscribers == ('sim_monitor', 'record_run')
    assert w.wait_for_subscribers_s == 2.0
    assert c.wait_for_advertised == () and c.wait_for_gps_client is False
    g = cfg(wait_for_advertised=['fix ', 'odometry_source/parameter_updates'],
            wait_for_gps_client=True)
    assert g.wait_for_advertised == ('fix', 'odometry_source/parameter_updates')
    assert g.wait_for_gps_client is True and cfg(wait_for_advertised='').wait_for_advertised == ()
    assert c.start_station_m == 0.0 and cfg(start_station_m=8).start_station_m == 8.0
    assert c.clock_period_s == 0.05                  # the clock ticks every 5th step
    assert cfg(clock_period_s=0.01).clock_period_s == 0.01
    # the clock: owned unless told to follow it (a fleet's other robots)
    assert c.publish_clock is True and cfg(publish_clock=False).publish_clock is False


def test_params_reach_the_models():
    c = cfg(motor_gain_mismatch_frac=0.05, gps_fix_noise_m=0.02, gps_latency_s=0.1,
            antenna_offset_left_m=0.2, imu_heading_bias_rad=0.03,
            gps_events=[{'type': 'no_fix', 'start_s': 10, 'duration_s': 3}])
    assert c.plant.motor_gain_mismatch_frac == 0.05
    assert c.gps.fix_noise_m == 0.02 and c.gps.latency_s == 0.1
    assert c.gps.antenna_offset_left_m == 0.2
    assert c.imu.heading_bias_rad == 0.03
    assert [(e.kind, e.start_s, e.duration_s) for e in c.gps.events] == [('no_fix', 10.0, 3.0)]


@pytest.mark.parametrize('params, name', [
    ({'track_file': ''}, '~track_file'),
    ({'slip_frac': 1.5}, '~slip_frac'),
    ({'motor_time_constant_s': -0.1}, '~motor_time_constant_s'),
    ({'gps_fix_noise_m': -1.0}, '~gps_fix_noise_m'),
    ({'gps_latency_s': 'soon'}, '~gps_latency_s'),
    ({'imu_heading_drift_rad_per_sqrt_s': -1e-3}, '~imu_heading_drift_rad_per_sqrt_s'),
    ({'imu_heading_wander_rad': -0.1}, '~imu_heading_wander_rad'),
    ({'imu_heading_wander_time_s': 0.0}, '~imu_heading_wander_time_s'),
    ({'imu_heading_hard_iron_rad': -0.1}, '~imu_heading_hard_iron_rad'),
    ({'imu_heading_lag_s': -0.5}, '~imu_heading_lag_s'),
    ({'dac_max': 2000}, 'dac_max'),
    ({'dac_max': 10.5}, '~dac_max'),
    ({'speedup': 0.0}, '~speedup'),
    ({'start_station_m': -1.0}, '~start_station_m'),
    ({'seed': -3}, '~seed'),
    ({'seed': True}, '~seed'),
    ({'gps_port': 70000}, '~gps_port'),
    ({'gps_rate_hz': 500.0}, '~gps_rate_hz'),
    ({'input': 'joystick'}, '~input'),
    ({'datum_lat': 50.9}, '~datum_lat'),
    ({'gps_events': [{'type': 'lost', 'start_s': 1, 'duration_s': 1}]}, '~gps_events'),
    ({'gps_events': 'no_fix at 10'}, '~gps_events'),
    ({'imu_events': [{'type': 'frozen', 'start_s': 1, 'duration_s': 1}]}, '~imu_events'),
    ({'imu_events': [{'type': 'silence', 'start_s': 1}]}, '~imu_events'),
    ({'imu_events': 5}, '~imu_events'),
    ({'sync_max_lag_s': -0.1}, '~sync_max_lag_s'),
    ({'sync_max_lag_s': 0.015}, '~sync_max_lag_s'),      # less than 2 steps of 0.01 s
    ({'sync_max_wait_s': 0.0}, '~sync_max_wait_s'),
    ({'sync_topics': 'cmd_vel'}, '~sync_topics'),
    ({'wait_for_subscribers': 'record_run'}, '~wait_for_subscribers'),
    ({'wait_for_subscribers': ['sim_monitor', '']}, '~wait_for_subscribers'),
    ({'wait_for_subscribers_s': 0}, '~wait_for_subscribers_s'),
    ({'wait_for_advertised': 'fix'}, '~wait_for_advertised must be a list of topic or service'),
    ({'wait_for_advertised': ['fix', ' ']}, '~wait_for_advertised'),
    ({'wait_for_gps_client': 'yes'}, '~wait_for_gps_client'),
    ({'gps_send_gst': 'yes'}, '~gps_send_gst'),
    ({'clock_period_s': 0.0}, '~clock_period_s'),
    ({'clock_period_s': 0.025}, '~clock_period_s'),     # 2.5 steps of 0.01 s
    ({'clock_period_s': 0.005}, '~clock_period_s'),     # less than one step
])
def test_invalid_params_are_refused_by_name(params, name):
    with pytest.raises(ConfigError, match=re.escape(name)):
        cfg(**params)


def test_sim_yaml_lists_every_parameter_with_a_comment():
    with open(SIM_YAML) as f:
        text = f.read()
    data = yaml.safe_load(text)
    known = set(PLANT_PARAMS) | set(GPS_PARAMS) | set(IMU_PARAMS) | set(NODE_DEFAULTS)
    # track_file, seed, speedup, start pose and datum come from sim.launch's arguments.
    from_launch = {'track_file', 'seed', 'speedup', 'start_offset_m', 'start_yaw_rad',
                   'start_station_m',
                   'datum_lat', 'datum_lon', 'gps_port', 'input', 'gps_events',
                   'imu_events'}
    assert set(data) <= known, f'unknown keys in sim.yaml: {sorted(set(data) - known)}'
    assert known - from_launch <= set(data), \
        f'missing from sim.yaml: {sorted(known - from_launch - set(data))}'
    for key in data:
        # each key carries a comment, or heads / belongs to a group of keys under one
        m = re.search(rf'(?m)((^#.*\n)+(^\w+:.*\n)*{key}:|^{key}:.*#)', text)
        assert m, f'{key} in sim.yaml has no comment'
    # and the file is a valid configuration
    c = cfg(**data)
    assert c.gps.fix_noise_m > 0
    # GST stays off unless asked for: today's runs (HDOP covariance) do not change
    assert c.gps_send_gst is False and cfg().gps_send_gst is False
    assert cfg(gps_send_gst=True).gps_send_gst is True


def test_imu_events_and_injected_faults():
    c = cfg(imu_events=[{'type': 'silence', 'start_s': 5.0, 'duration_s': 0.5},
                        {'type': 'non_unit_quaternion', 'start_s': 7.0, 'end_s': 8.0,
                         'scale': 2.0}])
    assert c.imu_events == (ImuFault('silence', 5.0, 0.5), ImuFault('non_unit_quaternion',
                                                                     7.0, 1.0, 2.0))
    assert cfg().imu_events == ()
    # an injected fault starts at the given event-clock time; GPS or IMU by its type
    j = parse_fault({'type': 'jump', 'duration_s': 2.5, 'dx_m': 1.0, 'dy_m': -0.5}, 12.0)
    assert j == GpsEvent('jump', 12.0, 2.5, 1.0, -0.5)
    assert parse_fault({'type': 'stale_stamp', 'duration_s': 0.5}, 3.0) == \
        ImuFault('stale_stamp', 3.0, 0.5)
    for bad, what in (({'type': 'jump', 'duration_s': 1, 'start_s': 2}, 'starts now'),
                      ({'type': 'melt', 'duration_s': 1}, 'unknown type'),
                      ({'type': 'outage'}, 'duration_s'),
                      ({'type': 'outage', 'duration_s': -1}, 'duration_s'),
                      ({'type': 'jump', 'duration_s': 1, 'dx_m': 'far'}, 'far'),
                      ('outage', 'mapping')):
        with pytest.raises(ValueError, match=what):
            parse_fault(bad, 0.0)


def test_unread_params_are_named():
    # every name read_config asks for is known; a typo (or a nested unknown) is named once
    asked = set()

    def get(name, default):
        asked.add(name)
        return {'track_file': 'x.csv'}.get(name, default)

    read_config(get)
    assert {'imu_heading_bias_sd_rad', 'imu_heading_wander_rad', 'gps_latency_s',
            'seed'} <= asked
    given = ['track_file', 'imu_heading_wander_rad', 'imu_heading_wandr_rad',
             'gps_events/0/kind', 'foo/bar']
    assert unread_params(given, asked) == ['foo', 'imu_heading_wandr_rad']
    assert unread_params([], asked) == []
