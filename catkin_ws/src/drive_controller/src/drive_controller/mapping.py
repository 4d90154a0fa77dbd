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

# the twist -> DAC mapping itself lives in the core library, so that the ROS-free closed
# loop (p2p_nav_core.sim.closed_loop) drives the plant through the same function
from p2p_nav_core.control.kinematics import ZERO, dac_pair, is_pivot  # noqa: F401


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
    command, not ``timeout_s + period_s``). A negative age (ROS time went back) is not
    fresh either. ``topic`` names the source in the reasons.
    """
    if stopped:
        return None, 'stop_topic is true'
    if cmd is None:
        return None, f'no {topic} received yet'
    if not age_s + period_s <= timeout_s:       # also catches a NaN age
        return None, (f'{topic} would be older than {timeout_s:g} s before the next tick '
                      f'({period_s:g} s)')
    if age_s < 0.0:
        # received after now: ROS time went back (a sim restarted, a bag looped). Its
        # sender may have died since; only a command received after the jump counts
        # (the node ages this one out, or it would drive again once the clock passed it).
        return None, f'{topic} received after now: ROS time went back'
    if not all(math.isfinite(c) for c in cmd):
        return None, f'non-finite {topic}'
    return cmd, ''
