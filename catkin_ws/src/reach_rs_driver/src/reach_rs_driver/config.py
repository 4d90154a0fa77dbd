"""reach_rs_driver's parameters, each with its one code default (ROS-free).

The EPE defaults are nmea_navsat_driver's and gst_max_age_s's is p2p_nav_core.nmea.parse's
(DEFAULT_GST_MAX_AGE_S, with its reasoning), the link's are
reach_rs_driver.link's; all equal config/robot.yaml's reach_rs_driver section (a unit test
compares them).
"""
from dataclasses import dataclass

from p2p_nav_core.nmea.parse import DEFAULT_EPE_BY_QUALITY, DEFAULT_GST_MAX_AGE_S
from reach_rs_driver.link import DEFAULT_READ_TIMEOUT_S, DEFAULT_RECONNECT_MAX_BACKOFF_S

# receipt: the ROS time the bytes arrived (later than the measurement by the receiver's
# output latency); gnss: the sentence's own UTC time, the instant of the measurement, which
# needs a system clock synchronised to GNSS time (the sim's clock is, by construction).
STAMP_SOURCES = ('receipt', 'gnss')


@dataclass(frozen=True)
class ReachConfig:
    """What reach_rs_driver runs with."""

    host: str                   # Reach host for NMEA over TCP
    port: int                   # its NMEA TCP port
    serial_port: str            # a serial device instead of TCP ('' = TCP)
    baud: int                   # serial rate (bit/s)
    frame_id: str               # frame_id of fix, vel, time_reference
    read_timeout_s: float       # a link silent this long is re-opened (s)
    reconnect_max_backoff_s: float   # longest wait between reconnection attempts (s)
    time_ref_source: str        # source field of time_reference
    stamp_source: str           # header.stamp of fix and vel: receipt | gnss
    epe_by_quality: dict        # GGA quality -> position error estimate (m)
    gst_max_age_s: float = DEFAULT_GST_MAX_AGE_S   # oldest GST a GGA takes its sigmas from (s)


def read_config(params):
    """Read and check the parameters with ``params`` (p2p_nav_runtime.params.Params);
    raises its ParamError naming the parameter."""
    return ReachConfig(
        host=params.string('host', 'reach.local'),
        port=params.integer('port', 9001, 1, 65535),
        serial_port=params.string('serial_port', '', allow_empty=True),
        baud=params.integer('baud', 115200, 50, 10_000_000),
        frame_id=params.string('frame_id', 'gps'),
        read_timeout_s=params.number('read_timeout_s', DEFAULT_READ_TIMEOUT_S, positive=True),
        reconnect_max_backoff_s=params.number(
            'reconnect_max_backoff_s', DEFAULT_RECONNECT_MAX_BACKOFF_S, positive=True),
        time_ref_source=params.string('time_ref_source', 'gps'),
        stamp_source=params.string('stamp_source', 'receipt', choices=STAMP_SOURCES),
        epe_by_quality={q: params.number(f'epe_quality{q}', d, positive=True)
                        for q, d in DEFAULT_EPE_BY_QUALITY.items()},
        gst_max_age_s=params.number('gst_max_age_s', DEFAULT_GST_MAX_AGE_S, nonnegative=True))
