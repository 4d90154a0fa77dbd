"""drive_controller's parameters, each with its one code default (ROS-free).

The defaults are the authors' robot (p2p_nav_core.control.kinematics) and equal
config/robot.yaml's drive_controller section (a unit test compares them).
"""
from dataclasses import dataclass

from p2p_nav_core.control.kinematics import (DAC_FULL_SCALE, DAC_GAIN_PER_MPS, DAC_MAX,
                                             DAC_OFFSET, WHEEL_TRACK_M, DacFit)


#: The parameters that can be changed while running (dynamic_reconfigure,
#: cfg/DriveController.cfg): name -> (type, default, lowest, highest, meaning [unit]). The
#: same bounds hold at start-up. dac_max is the speed limit: DAC 300 = 0.88 m/s a wheel.
LIVE = {
    'dac_max': (int, DAC_MAX, 1, DAC_FULL_SCALE,
                'speed limit: the largest DAC value written [counts]'),
    'allow_reverse': (bool, False, False, True, 'a negative wheel speed reverses [-]'),
    'allow_pivot': (bool, True, False, True,
                    'v = 0 turns in place, the wheels in opposite directions [-]'),
    'cmd_timeout_s': (float, 0.5, 0.1, 5.0, 'cmd_vel silent this long: zero output [s]'),
}


def read_live(params):
    """The live parameters ({name: value}) read with ``params``, within their bounds."""
    out = {}
    for name, (kind, default, lo, hi, _doc) in LIVE.items():
        if kind is bool:
            out[name] = params.boolean(name, default)
        elif kind is int:
            out[name] = params.integer(name, default, lo, hi)
        else:
            out[name] = params.number(name, default, lo=lo, hi=hi)
    return out


@dataclass(frozen=True)
class DriveControllerConfig:
    """What drive_controller runs with."""

    wheel_track_m: float        # distance between the left and right wheels (m)
    fit: DacFit                 # wheel speed -> DAC value, with its cap
    allow_reverse: bool         # a negative wheel speed reverses (else it gives 0)
    cmd_timeout_s: float        # cmd_vel silent this long -> zero output (s)
    rate_hz: float              # steering_topic rate (Hz)
    allow_pivot: bool = True    # v = 0: the wheels in opposite directions, even without reverse

    @property
    def period_s(self):
        return 1.0 / self.rate_hz


def read_config(params):
    """Read and check the parameters with ``params`` (p2p_nav_runtime.params.Params);
    raises its ParamError naming the parameter."""
    wheel_track_m = params.number('wheel_track_m', WHEEL_TRACK_M, positive=True)
    gain = params.number('dac_gain_per_mps', DAC_GAIN_PER_MPS, positive=True)
    offset = params.number('dac_offset', DAC_OFFSET)
    live = read_live(params)
    dac_max, allow_reverse = live['dac_max'], live['allow_reverse']
    cmd_timeout_s = live['cmd_timeout_s']
    rate_hz = params.number('rate_hz', 20.0, positive=True)
    params.timeout_longer_than_period('cmd_timeout_s', cmd_timeout_s, 'rate_hz', 1.0 / rate_hz)
    return DriveControllerConfig(wheel_track_m, DacFit(gain, offset, dac_max), allow_reverse,
                                 cmd_timeout_s, rate_hz, live['allow_pivot'])
