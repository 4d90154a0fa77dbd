"""measure_gps_pos's parameters, each with its one code default (ROS-free); they equal
config/robot.yaml's measure_gps_pos section (a unit test compares them)."""
from dataclasses import dataclass
import os

from p2p_nav_runtime.params import REQUIRED


@dataclass(frozen=True)
class MeasureGpsPosConfig:
    """What measure_gps_pos runs with."""

    log_file: str               # appended to, '~' expanded
    with_stamp: bool            # a third column with the fix's header stamp (s)


def read_config(params):
    """Read and check the parameters with ``params`` (p2p_nav_runtime.params.Params)."""
    return MeasureGpsPosConfig(os.path.expanduser(params.string('log_file', REQUIRED)),
                               params.boolean('with_stamp', False))
