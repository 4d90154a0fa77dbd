"""ntrip_client's parameters, each with its one code default (ROS-free).

They equal config/robot.yaml's ntrip_client section (p2p_nav/test/test_defaults.py
compares them). The caster defaults are placeholders: host, mount point and credentials
come from the correction service (or the base station) the robot uses.
"""
from dataclasses import dataclass

from p2p_nav_runtime.params import ParamError

OUTPUTS = ('serial', 'tcp')


@dataclass(frozen=True)
class NtripConfig:
    """What ntrip_client runs with."""

    host: str                   # caster host
    port: int                   # caster TCP port
    mountpoint: str             # mount point (stream name) on the caster
    username: str               # Basic auth user ('' = no Authorization header)
    password: str
    ntrip_version: int          # 1 | 2
    send_gga: bool              # send the position to the caster (VRS mount points)
    gga_interval_s: float       # period of the GGA (s)
    output: str                 # serial | tcp: where the RTCM goes (the receiver)
    output_serial_port: str
    output_baud: int
    output_host: str
    output_port: int
    connect_timeout_s: float    # TCP connect (caster, receiver); serial write timeout (s)
    read_timeout_s: float       # a caster silent this long is reconnected (s)
    reconnect_max_backoff_s: float   # longest wait between attempts (s)
    max_correction_age_s: float  # diagnostics WARN when the last frame is older (s)


def read_config(params):
    """Read and check the parameters with ``params`` (p2p_nav_runtime.params.Params);
    raises its ParamError naming the parameter."""
    cfg = NtripConfig(
        host=params.string('host', 'caster.example.org'),
        port=params.integer('port', 2101, 1, 65535),
        mountpoint=params.string('mountpoint', 'MOUNTPOINT'),
        username=params.string('username', '', allow_empty=True),
        password=params.string('password', '', allow_empty=True),
        ntrip_version=params.integer('ntrip_version', 2, 1, 2),
        send_gga=params.boolean('send_gga', False),
        gga_interval_s=params.number('gga_interval_s', 10.0, positive=True),
        output=params.string('output', 'serial', choices=OUTPUTS),
        output_serial_port=params.string('output_serial_port', '/dev/ttyACM0',
                                         allow_empty=True),
        output_baud=params.integer('output_baud', 115200, 50, 10_000_000),
        output_host=params.string('output_host', '127.0.0.1', allow_empty=True),
        output_port=params.integer('output_port', 9002, 1, 65535),
        connect_timeout_s=params.number('connect_timeout_s', 5.0, positive=True),
        read_timeout_s=params.number('read_timeout_s', 10.0, positive=True),
        reconnect_max_backoff_s=params.number('reconnect_max_backoff_s', 30.0,
                                              positive=True),
        max_correction_age_s=params.number('max_correction_age_s', 5.0, positive=True))
    if any(c in cfg.mountpoint for c in ' /\r\n'):
        raise ParamError(f'~mountpoint must be a mount point name without spaces or "/", '
                         f'got {cfg.mountpoint!r}')
    if cfg.output == 'serial' and not cfg.output_serial_port:
        raise ParamError("~output_serial_port must be a device with ~output serial, got ''")
    if cfg.output == 'tcp' and not cfg.output_host:
        raise ParamError("~output_host must be a host with ~output tcp, got ''")
    return cfg
