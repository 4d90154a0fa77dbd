"""fake_robot's parameters: names, defaults and validation (ROS-free, unit-tested).

Every parameter is a private ``~name`` of the node; ``config/sim.yaml`` documents each one
with its unit. :func:`read_config` takes a ``get(name, default)`` function (``rospy.get_param``
with the ``~`` prefix in the node, a dict lookup in the tests) and returns a
:class:`SimConfig`, or raises :class:`ConfigError` naming the offending parameter.
"""
from dataclasses import dataclass, fields
import math

from p2p_nav_core.plant import GpsEvent, GpsParams, ImuParams, PlantParams

INPUTS = ('steering', 'cmd_vel')

# parameter name -> dataclass field, per model
PLANT_PARAMS = {f.name: f.name for f in fields(PlantParams)}
GPS_PARAMS = {
    'gps_fix_noise_m': 'fix_noise_m',
    'gps_float_noise_m': 'float_noise_m',
    'gps_noise_correlation_time_s': 'noise_correlation_time_s',
    'gps_velocity_noise_mps': 'velocity_noise_mps',
    'gps_latency_s': 'latency_s',
    'antenna_offset_m': 'antenna_offset_m',
    'antenna_offset_left_m': 'antenna_offset_left_m',
}
IMU_PARAMS = {
    'imu_heading_noise_rad': 'heading_noise_rad',
    'imu_heading_bias_rad': 'heading_bias_rad',
    'imu_heading_drift_rad_per_sqrt_s': 'heading_drift_rad_per_sqrt_s',
    'imu_gyro_noise_radps': 'gyro_noise_radps',
    'imu_gyro_bias_radps': 'gyro_bias_radps',
}

# The node's own parameters and their defaults.
NODE_DEFAULTS = {
    'track_file': None,          # required
    'datum_lat': None,           # unset: the first point of track_file (point_creator's rule)
    'datum_lon': None,
    'seed': 0,
    'speedup': 1.0,
    'input': 'steering',
    'start_offset_m': 0.0,
    'start_yaw_rad': 0.0,
    'start_time_unix_s': 1535018400.0,   # 2018-08-23 10:00:00 UTC
    'gps_host': '127.0.0.1',
    'gps_port': 9001,
    'gps_rate_hz': 10.0,
    'gps_num_sats': 18,
    'gps_hdop': 0.6,
    'gps_events': [],
    'imu_rate_hz': 50.0,
    'ground_truth_rate_hz': 50.0,
    'map_frame': 'map',
    'base_frame': 'base_link',
    'imu_frame': 'imu_link',
    'sync_topics': ['steering_topic', 'cmd_vel', 'fix'],
    'sync_max_lag_s': 0.12,
    'sync_max_wait_s': 1.0,
}


class ConfigError(ValueError):
    """An invalid parameter; ``str()`` names it (``~name``)."""


def _number(name, value, integer=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f'~{name} must be a number, got {value!r}')
    if integer:
        if isinstance(value, float) and not value.is_integer():
            raise ConfigError(f'~{name} must be an integer, got {value!r}')
        return int(value)
    v = float(value)
    if not math.isfinite(v):
        raise ConfigError(f'~{name} must be finite, got {value!r}')
    return v


def _build(cls, mapping, get, extra=None):
    """Construct a model dataclass from parameters, naming the parameter on error."""
    kwargs = dict(extra or {})
    defaults = cls()
    back = {}
    for pname, fname in mapping.items():
        default = getattr(defaults, fname)
        kwargs[fname] = _number(pname, get(pname, default), integer=(fname == 'dac_max'))
        back[fname] = pname
    try:
        return cls(**kwargs)
    except ValueError as e:
        msg = str(e)
        for fname, pname in back.items():
            if msg.startswith(fname + ' '):
                raise ConfigError(f'~{pname}{msg[len(fname):]}') from None
        raise ConfigError(msg) from None


@dataclass(frozen=True)
class SimConfig:
    plant: PlantParams
    gps: GpsParams
    imu: ImuParams
    track_file: str
    datum_lat: object
    datum_lon: object
    seed: int
    speedup: float
    input: str
    start_offset_m: float
    start_yaw_rad: float
    start_time_unix_s: float
    gps_host: str
    gps_port: int
    gps_rate_hz: float
    gps_num_sats: int
    gps_hdop: float
    imu_rate_hz: float
    ground_truth_rate_hz: float
    map_frame: str
    base_frame: str
    imu_frame: str
    sync_topics: tuple
    sync_max_lag_s: float
    sync_max_wait_s: float

    def period_steps(self, rate_hz):
        """Steps of the plant between two outputs at ``rate_hz``."""
        return max(1, int(round(1.0 / (rate_hz * self.plant.step_s))))


def parse_events(value):
    """``~gps_events``: a list of ``{type, start_s, duration_s|end_s}`` -> tuple of GpsEvent."""
    if value is None or value == '':
        return ()
    if not isinstance(value, (list, tuple)):
        raise ConfigError(f'~gps_events must be a list of {{type, start_s, duration_s}}, '
                          f'got {value!r}')
    try:
        return tuple(GpsEvent.from_dict(d) for d in value)
    except (ValueError, TypeError) as e:
        raise ConfigError(f'~gps_events: {e}') from None


def read_config(get):
    """:class:`SimConfig` from ``get(name, default)``; raises :class:`ConfigError`."""
    plant = _build(PlantParams, PLANT_PARAMS, get)
    gps = _build(GpsParams, GPS_PARAMS, get, {'events': parse_events(get('gps_events', []))})
    imu = _build(ImuParams, IMU_PARAMS, get)

    d = {k: get(k, v) for k, v in NODE_DEFAULTS.items() if k != 'gps_events'}
    if not d['track_file'] or not isinstance(d['track_file'], str):
        raise ConfigError('~track_file is required: the waypoint file whose first point is '
                          'the map datum and where the robot starts')
    if (d['datum_lat'] is None) != (d['datum_lon'] is None):
        raise ConfigError('~datum_lat and ~datum_lon must be given together (or neither)')
    if d['datum_lat'] is not None:
        d['datum_lat'] = _number('datum_lat', d['datum_lat'])
        d['datum_lon'] = _number('datum_lon', d['datum_lon'])
    seed = _number('seed', d['seed'], integer=True)
    if seed < 0:
        raise ConfigError(f'~seed must be an integer >= 0, got {seed}')
    d['seed'] = seed
    for k in ('speedup', 'start_offset_m', 'start_yaw_rad', 'start_time_unix_s',
              'gps_rate_hz', 'gps_hdop', 'imu_rate_hz', 'ground_truth_rate_hz'):
        d[k] = _number(k, d[k])
    if not 0.0 < d['speedup'] <= 100.0:
        raise ConfigError(f'~speedup must be in (0, 100], got {d["speedup"]}')
    if d['start_time_unix_s'] <= 0.0:
        raise ConfigError(f'~start_time_unix_s must be > 0 (sim time 0 means "no clock yet" '
                          f'to ROS), got {d["start_time_unix_s"]}')
    max_rate = 1.0 / plant.step_s
    for k in ('gps_rate_hz', 'imu_rate_hz', 'ground_truth_rate_hz'):
        if not 0.0 < d[k] <= max_rate:
            raise ConfigError(f'~{k} must be in (0, {max_rate:g}] (1 / ~step_s), got {d[k]}')
    if d['gps_hdop'] <= 0.0:
        raise ConfigError(f'~gps_hdop must be > 0, got {d["gps_hdop"]}')
    d['gps_port'] = _number('gps_port', d['gps_port'], integer=True)
    if not 0 <= d['gps_port'] <= 65535:
        raise ConfigError(f'~gps_port must be in 0..65535 (0 = any free port), got {d["gps_port"]}')
    d['gps_num_sats'] = _number('gps_num_sats', d['gps_num_sats'], integer=True)
    if not 0 <= d['gps_num_sats'] <= 99:
        raise ConfigError(f'~gps_num_sats must be in 0..99, got {d["gps_num_sats"]}')
    if d['input'] not in INPUTS:
        raise ConfigError(f'~input must be one of {INPUTS}, got {d["input"]!r}')
    d['sync_max_lag_s'] = _number('sync_max_lag_s', d['sync_max_lag_s'])
    if d['sync_max_lag_s'] < 0.0:
        raise ConfigError(f'~sync_max_lag_s must be >= 0 (0 = no pacing on the graph), '
                          f'got {d["sync_max_lag_s"]}')
    if 0.0 < d['sync_max_lag_s'] < 2 * plant.step_s:
        raise ConfigError(f'~sync_max_lag_s must be 0 or at least 2 steps (2 * ~step_s), '
                          f'got {d["sync_max_lag_s"]}')
    d['sync_max_wait_s'] = _number('sync_max_wait_s', d['sync_max_wait_s'])
    if d['sync_max_wait_s'] <= 0.0:
        raise ConfigError(f'~sync_max_wait_s must be > 0, got {d["sync_max_wait_s"]}')
    topics = d['sync_topics']
    if not isinstance(topics, (list, tuple)) or not all(isinstance(t, str) and t for t in topics):
        raise ConfigError(f'~sync_topics must be a list of topic names, got {topics!r}')
    d['sync_topics'] = tuple(topics)
    for k in ('gps_host', 'map_frame', 'base_frame', 'imu_frame'):
        if not isinstance(d[k], str) or not d[k]:
            raise ConfigError(f'~{k} must be a non-empty string, got {d[k]!r}')
    return SimConfig(plant=plant, gps=gps, imu=imu, **d)
