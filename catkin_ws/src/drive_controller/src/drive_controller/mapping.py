"""ROS-free logic of drive_controller: body twist -> signed [left, right] DAC values, the
safety selection (stop latch, command timeout, non-finite commands), and which source
drives (teleop over the autopilot).

The source rule is twist_mux's model cut to what a field robot needs: stop_topic above
everything, then teleop while it holds the lock (``teleop_lock`` true), then the autopilot
(``cmd_vel``). Teleop takes the lock with its first key and gives it back only on an
explicit key; while it holds the lock the autopilot is not heard even when teleop goes
silent (a stale teleop command is zero, like any stale command), so a teleop that died
leaves the robot standing, not driving on its own again.
"""
import math

from p2p_nav_core.control.kinematics import wheel_speeds

ZERO = (0, 0)


def is_pivot(v_mps, omega_radps):
    """Whether (v, omega) asks to turn in place: v exactly 0 (odometry_source's pivot,
    keyboard_steering's turn from a stop), omega not."""
    return v_mps == 0.0 and omega_radps != 0.0


def dac_pair(v_mps, omega_radps, fit, wheel_track_m, allow_reverse=False, allow_pivot=False):
    """(v, omega) -> (left, right) DAC values; negative = reverse (only with allow_reverse,
    or for a pivot with allow_pivot).

    Wheel speeds by v -/+ a*omega (a = wheel_track_m / 2; p2p_nav_core.control.kinematics), each
    through the DAC fit (``fit``: a :class:`p2p_nav_core.control.kinematics.DacFit`): capped at
    dac_max, 0 for a speed <= 0 unless allow_reverse. A pivot (:func:`is_pivot`) may reverse
    one wheel with ``allow_pivot`` even without ``allow_reverse``: a robot that must never
    back up can still turn on the spot, which moves no wheel's contact point backwards
    along the track. Each wheel still needs a speed above the dead band.
    """
    if not (math.isfinite(v_mps) and math.isfinite(omega_radps)):
        return ZERO
    reverse = allow_reverse or (allow_pivot and is_pivot(v_mps, omega_radps))
    out = []
    for speed in wheel_speeds(v_mps, omega_radps, wheel_track_m):
        value, forward = fit.to_dac(speed, reverse)
        out.append(value if forward else -value)
    return tuple(out)


AUTOPILOT, TELEOP = 'autopilot', 'teleop'


def select_source(teleop_locked):
    """The source whose command drives: TELEOP while it holds the lock, else AUTOPILOT."""
    return TELEOP if teleop_locked else AUTOPILOT


def select_command(cmd, age_s, timeout_s, stopped, period_s, topic='cmd_vel'):
    """The (v, omega) to drive now, or (None, reason) when the output must be zero.

    ``cmd`` the latest (v, omega) or None if none arrived; ``age_s`` its age (ROS time);
    ``period_s`` the control period. What is published now is held by the receiver until
    the next tick, ``period_s`` later, so the command is stale when it WILL be older than
    ``timeout_s`` by then: ``age_s + period_s > timeout_s``. The output is thus zero at the
    last tick before the deadline, never after it (at most ``timeout_s`` after the last
    command, not ``timeout_s + period_s``). ``topic`` names the source in the reasons.
    """
    if stopped:
        return None, 'stop_topic is true'
    if cmd is None:
        return None, f'no {topic} received yet'
    if not age_s + period_s <= timeout_s:       # also catches a NaN age
        return None, (f'{topic} would be older than {timeout_s:g} s before the next tick '
                      f'({period_s:g} s)')
    if not all(math.isfinite(c) for c in cmd):
        return None, f'non-finite {topic}'
    return cmd, ''
