"""ROS-free logic of drive_controller: body twist -> signed [left, right] DAC values, and the
safety selection (stop latch, command timeout, non-finite commands)."""
import math

from p2p_nav_core.control.kinematics import wheel_speeds

ZERO = (0, 0)


def dac_pair(v_mps, omega_radps, fit, wheel_track_m, allow_reverse=False):
    """(v, omega) -> (left, right) DAC values; negative = reverse (only with allow_reverse).

    Wheel speeds by v -/+ a*omega (a = wheel_track_m / 2; p2p_nav_core.control.kinematics), each
    through the DAC fit (``fit``: a :class:`p2p_nav_core.control.kinematics.DacFit`): capped at
    dac_max, 0 for a speed <= 0 unless allow_reverse.
    """
    if not (math.isfinite(v_mps) and math.isfinite(omega_radps)):
        return ZERO
    out = []
    for speed in wheel_speeds(v_mps, omega_radps, wheel_track_m):
        value, forward = fit.to_dac(speed, allow_reverse)
        out.append(value if forward else -value)
    return tuple(out)


def select_command(cmd, age_s, timeout_s, stopped, period_s):
    """The (v, omega) to drive now, or (None, reason) when the output must be zero.

    ``cmd`` the latest (v, omega) or None if none arrived; ``age_s`` its age (ROS time);
    ``period_s`` the control period. What is published now is held by the receiver until
    the next tick, ``period_s`` later, so the command is stale when it WILL be older than
    ``timeout_s`` by then: ``age_s + period_s > timeout_s``. The output is thus zero at the
    last tick before the deadline, never after it (at most ``timeout_s`` after the last
    command, not ``timeout_s + period_s``).
    """
    if stopped:
        return None, 'stop_topic is true'
    if cmd is None:
        return None, 'no cmd_vel received yet'
    if not age_s + period_s <= timeout_s:       # also catches a NaN age
        return None, (f'cmd_vel would be older than {timeout_s:g} s before the next tick '
                      f'({period_s:g} s)')
    if not all(math.isfinite(c) for c in cmd):
        return None, 'non-finite cmd_vel'
    return cmd, ''
