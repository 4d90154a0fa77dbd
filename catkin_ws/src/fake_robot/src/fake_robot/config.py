"""fake_robot's parameters: names, defaults and validation (ROS-free, unit-tested).

Every parameter is a private ``~name`` of the node; ``config/sim.yaml`` documents each one
with its unit. :func:`read_config` takes a ``get(name, default)`` function (``rospy.get_param``
with the ``~`` prefix in the node, a dict lookup in the tests) and returns a
:class:`SimConfig`, or raises :class:`ConfigError` naming the offending parameter. The
values are read and checked with :class:`p2p_nav_runtime.params.Params`, as in every node.
"""
from dataclasses import dataclass, fields

from p2p_nav_core.nmea.write import DEFAULT_HDOP
from p2p_nav_core.sim.plant import (GPS_EVENT_KINDS, IMU_FAULT_KINDS, GpsEvent, GpsParams, ImuFault,
                                    ImuParams, PlantParams)
from p2p_nav_runtime.params import REQUIRED, ParamError, Params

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
    'imu_heading_bias_sd_rad': 'heading_bias_sd_rad',
    'imu_heading_drift_rad_per_sqrt_s': 'heading_drift_rad_per_sqrt_s',
    'imu_gyro_noise_radps': 'gyro_noise_radps',
    'imu_gyro_bias_radps': 'gyro_bias_radps',
    'imu_heading_wander_rad': 'heading_wander_rad',
    'imu_heading_wander_time_s': 'heading_wander_time_s',
    'imu_heading_hard_iron_rad': 'heading_hard_iron_rad',
    'imu_heading_hard_iron_phase_rad': 'heading_hard_iron_phase_rad',
    'imu_heading_soft_iron_rad': 'heading_soft_iron_rad',
    'imu_heading_soft_iron_phase_rad': 'heading_soft_iron_phase_rad',
    'imu_heading_lag_s': 'heading_lag_s',
}

# The node's own parameters and their defaults.
NODE_DEFAULTS = {
    'track_file': REQUIRED,
    'datum_lat': None,           # unset: the first point of track_file (point_creator's rule)
    'datum_lon': None,
    'seed': 0,
    'speedup': 1.0,
    'input': 'steering',
    'start_station_m': 0.0,      # start this far along the track (m); offset, yaw from there
    'start_offset_m': 0.0,
    'start_yaw_rad': 0.0,
    'start_time_unix_s': 1535018400.0,   # 2018-08-23 10:00:00 UTC
    'gps_host': '127.0.0.1',
    'gps_port': 9001,
    'gps_rate_hz': 10.0,
    'gps_num_sats': 18,
    'gps_hdop': DEFAULT_HDOP,
    'gps_send_gst': False,
    'gps_events': [],
    'imu_events': [],
    'imu_rate_hz': 50.0,
    'ground_truth_rate_hz': 50.0,
    'clock_period_s': 0.05,      # /clock every this much sim time (s); a multiple of step_s
    'map_frame': 'map',
    'base_frame': 'base_link',
    'imu_frame': 'imu_link',
    'sync_topics': ['steering_topic', 'cmd_vel', 'fix'],
    'sync_max_lag_s': 0.12,
    'wait_for_subscribers': [],
    'wait_for_subscribers_s': 10.0,
    'wait_for_advertised': [],   # topics/services that must be up before the clock starts
    'wait_for_gps_client': False,  # true: ... and a live client on the NMEA port
    'sync_max_wait_s': 1.0,
    'publish_clock': True,       # false: follow /clock (a fleet's other robots; sim time only)
}


ConfigError = ParamError
"""An invalid parameter; ``str()`` names it (``~name``). The same class as every node's."""


def _names(p, name, dflt, what):
    """The list parameter ``~name``: non-empty names, stripped.

    Unset, None or '' is the empty list; ``what`` (node, topic or service) names the kind
    in the error."""
    names = p.raw(name, dflt[name])
    if names is None or names == '':
        names = []
    if not isinstance(names, (list, tuple)) or not all(isinstance(n, str) and n.strip()
                                                       for n in names):
        raise ConfigError(f'~{name} must be a list of {what} names, got {names!r}')
    return tuple(n.strip() for n in names)


def _build(cls, mapping, params, extra=None):
    """Construct a model dataclass from parameters, naming the parameter on error."""
    kwargs = dict(extra or {})
    defaults = cls()
    back = {}
    for pname, fname in mapping.items():
        default = getattr(defaults, fname)
        if fname == 'dac_max':
            kwargs[fname] = params.integer(pname, default)
        else:
            kwargs[fname] = params.number(pname, default)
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
    start_station_m: float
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
    imu_events: tuple = ()
    gps_send_gst: bool = False
    wait_for_subscribers: tuple = ()
    wait_for_subscribers_s: float = 10.0
    wait_for_advertised: tuple = ()
    wait_for_gps_client: bool = False
    clock_period_s: float = 0.05
    publish_clock: bool = True

    def period_steps(self, rate_hz):
        """Steps of the plant between two outputs at ``rate_hz``."""
        return max(1, int(round(1.0 / (rate_hz * self.plant.step_s))))


def _parse_windows(value, name, cls):
    """``~gps_events`` / ``~imu_events``: a list of ``{type, start_s, duration_s|end_s}``
    -> tuple of ``cls`` (GpsEvent / ImuFault); ConfigError naming the parameter."""
    if value is None or value == '':
        return ()
    if not isinstance(value, (list, tuple)):
        raise ConfigError(f'~{name} must be a list of {{type, start_s, duration_s}}, '
                          f'got {value!r}')
    try:
        return tuple(cls.from_dict(d) for d in value)
    except (ValueError, TypeError) as e:
        raise ConfigError(f'~{name}: {e}') from None


def parse_events(value):
    """``~gps_events`` -> tuple of GpsEvent."""
    return _parse_windows(value, 'gps_events', GpsEvent)


def parse_imu_events(value):
    """``~imu_events`` -> tuple of ImuFault."""
    return _parse_windows(value, 'imu_events', ImuFault)


def parse_fault(d, start_s):
    """A fault injected at run time (the ``sim_fault`` topic): a mapping ``{type,
    duration_s[, dx_m, dy_m, scale]}`` starting at ``start_s`` -> GpsEvent or ImuFault.
    Raises ValueError naming what is wrong."""
    if not isinstance(d, dict):
        raise ValueError(f'a fault must be a mapping {{type, duration_s, ...}}, got {d!r}')
    if 'start_s' in d or 'end_s' in d:
        raise ValueError(f'fault {d!r}: an injected fault starts now; give duration_s only')
    kind = d.get('type', d.get('kind'))
    d = dict(d, start_s=start_s)
    if kind in GPS_EVENT_KINDS:
        return GpsEvent.from_dict(d)
    if kind in IMU_FAULT_KINDS:
        return ImuFault.from_dict(d)
    raise ValueError(f'fault {d!r}: unknown type {kind!r}; GPS: {list(GPS_EVENT_KINDS)}, '
                     f'IMU: {list(IMU_FAULT_KINDS)}')


def unread_params(private_names, asked):
    """The node's private parameters that no reader asked for: typos, or another node's.

    ``private_names``: the names under the node's namespace, without it (``a/b`` for a
    nested one); ``asked``: the names :func:`read_config` asked its ``get`` for. Sorted,
    top-level names only (``gps_events/0`` is ``gps_events``)."""
    return sorted({n.strip('/').split('/')[0] for n in private_names} - set(asked) - {''})


def read_config(get):
    """:class:`SimConfig` from ``get(name, default)``; raises :class:`ConfigError`."""
    p = Params(get)
    dflt = NODE_DEFAULTS
    plant = _build(PlantParams, PLANT_PARAMS, p)
    gps = _build(GpsParams, GPS_PARAMS, p, {'events': parse_events(p.raw('gps_events', []))})
    imu = _build(ImuParams, IMU_PARAMS, p)

    d = {'track_file': p.string('track_file', dflt['track_file'])}
    lat, lon = p.raw('datum_lat', None), p.raw('datum_lon', None)
    if (lat is None) != (lon is None):
        raise ConfigError('~datum_lat and ~datum_lon must be given together (or neither)')
    d['datum_lat'] = None if lat is None else p.number('datum_lat', None)
    d['datum_lon'] = None if lon is None else p.number('datum_lon', None)
    d['seed'] = p.integer('seed', dflt['seed'], lo=0)
    d['speedup'] = p.number('speedup', dflt['speedup'], positive=True, hi=100.0)
    d['input'] = p.string('input', dflt['input'], choices=INPUTS)
    for k in ('start_offset_m', 'start_yaw_rad'):
        d[k] = p.number(k, dflt[k])
    # at most the track's length: checked by the node, which loads the track
    d['start_station_m'] = p.number('start_station_m', dflt['start_station_m'],
                                    nonnegative=True)
    # > 0: sim time 0 means "no clock yet" to ROS
    d['start_time_unix_s'] = p.number('start_time_unix_s', dflt['start_time_unix_s'],
                                      positive=True)
    d['gps_host'] = p.string('gps_host', dflt['gps_host'])
    d['gps_port'] = p.integer('gps_port', dflt['gps_port'], 0, 65535)    # 0 = any free port
    max_rate = 1.0 / plant.step_s       # at most one output per plant step
    for k in ('gps_rate_hz', 'imu_rate_hz', 'ground_truth_rate_hz'):
        d[k] = p.number(k, dflt[k], positive=True, hi=max_rate)
    d['clock_period_s'] = p.number('clock_period_s', dflt['clock_period_s'], positive=True)
    steps = d['clock_period_s'] / plant.step_s
    if steps < 1.0 - 1e-9 or abs(steps - round(steps)) > 1e-6:
        raise ConfigError(f'~clock_period_s must be a whole number of plant steps (~step_s '
                          f'{plant.step_s:g} s), got {d["clock_period_s"]!r}')
    d['gps_num_sats'] = p.integer('gps_num_sats', dflt['gps_num_sats'], 0, 99)
    d['gps_hdop'] = p.number('gps_hdop', dflt['gps_hdop'], positive=True)
    d['gps_send_gst'] = p.boolean('gps_send_gst', dflt['gps_send_gst'])
    for k in ('map_frame', 'base_frame', 'imu_frame'):
        d[k] = p.string(k, dflt[k])
    topics = p.raw('sync_topics', dflt['sync_topics'])
    if not isinstance(topics, (list, tuple)) or not all(isinstance(t, str) and t for t in topics):
        raise ConfigError(f'~sync_topics must be a list of topic names, got {topics!r}')
    d['sync_topics'] = tuple(topics)
    d['sync_max_lag_s'] = p.number('sync_max_lag_s', dflt['sync_max_lag_s'],
                                   nonnegative=True)             # 0 = no pacing on the graph
    if 0.0 < d['sync_max_lag_s'] < 2 * plant.step_s:
        raise ConfigError(f'~sync_max_lag_s must be 0 or at least 2 steps (2 * ~step_s), '
                          f'got {d["sync_max_lag_s"]}')
    if 0.0 < d['sync_max_lag_s'] < d['clock_period_s'] + 2 * plant.step_s:
        # the next output of a node needs the next /clock tick: a smaller lag holds sim
        # time before that tick, waiting for an output that cannot come
        raise ConfigError(f'~sync_max_lag_s must be 0 or at least ~clock_period_s + 2 steps '
                          f'({d["clock_period_s"] + 2 * plant.step_s:g} s), '
                          f'got {d["sync_max_lag_s"]}')
    d['sync_max_wait_s'] = p.number('sync_max_wait_s', dflt['sync_max_wait_s'], positive=True)
    d['imu_events'] = parse_imu_events(p.raw('imu_events', []))
    d['wait_for_subscribers'] = _names(p, 'wait_for_subscribers', dflt, 'node')
    d['wait_for_advertised'] = _names(p, 'wait_for_advertised', dflt, 'topic or service')
    d['wait_for_gps_client'] = p.boolean('wait_for_gps_client', dflt['wait_for_gps_client'])
    d['wait_for_subscribers_s'] = p.number('wait_for_subscribers_s',
                                           dflt['wait_for_subscribers_s'], positive=True)
    d['publish_clock'] = p.boolean('publish_clock', dflt['publish_clock'])
    return SimConfig(plant=plant, gps=gps, imu=imu, **d)
