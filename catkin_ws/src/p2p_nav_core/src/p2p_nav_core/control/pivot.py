"""Turning in place: when the heading error is large, rotate on the spot, then track again.

The authors' robot could not take a 90 deg turn: the SMC asks for v ~ 0 and a small omega,
both wheels' speeds fall in the DAC dead band (about 0.17 m/s) and the robot stands still.
A skid-steer robot can turn on the spot, its wheels in opposite directions, if the wheels
are driven fast enough to leave the dead band. :class:`PivotTurn` decides that:

* it starts a pivot when |theta_e| exceeds ``enter_rad`` (a start 90 deg off the line, a
  corner of the track: point_creator's stops), and ends it when |theta_e| falls below
  ``exit_rad``: the hysteresis keeps it from toggling, and the gap covers the overshoot
  of the motors' lag, so the controller takes over with a small heading error;
* while pivoting the command is v = 0 and omega = ``omega_radps`` towards the target: the
  wheels run at -/+ omega * track / 2 (0.23 m/s at 1 rad/s on the 0.46 m track, above the
  dead band; p2p_nav/test/test_defaults.py checks the configured value against the fit);
* a pivot that stalls (the gyro shows less than ``STALL_FRACTION`` of the rate for
  ``STALL_S``: the wheels are still in a dead band the fit does not know, static friction
  on grass) raises its rate by ``RAMP_RADPS2`` per second until it turns, up to
  ``max_omega_radps``; the rate that turned it is kept through a stop and is where later
  pivots start (the ground's friction does not change from one corner to the next; the
  calibrated twin's dead band of 0.24 m/s held a 1 rad/s pivot, wheels 0.23 m/s, standing
  to the run's 600 s timeout). A pivot stalled at the ceiling keeps trying (the stop rules
  still hold) and the autopilot warns;
* the turn direction is chosen when the pivot starts and kept, so a heading error near
  180 deg, whose sign flips with noise, does not reverse the turn half way; a pivot that
  overshoots (the error changed sign, within 90 deg) ends too.

The controller is reset at the start and at the end of a pivot (its integrators must not
wind up while it is not in charge). A stop in the middle of a pivot (a lost fix,
stop_topic, teleop) :meth:`interrupt` s it: when the robot may move again, the pivot
resumes while |theta_e| is above ``exit_rad``, not only above ``enter_rad``: stopped 60 deg
into a 90 deg turn, the 30 deg left would otherwise go to the controller, which drives off
the corner with it (0.43 m off the line in the mid-pivot fault campaign, docs/safety.md).
The same lower threshold holds once after the target leaves a corner (:meth:`arm`).
``enter_rad`` = 0 turns the behaviour off.
"""
import math

DEFAULT_ENTER_RAD = 1.0         # 57 deg
DEFAULT_EXIT_RAD = 0.15         # 8.6 deg
DEFAULT_OMEGA_RADPS = 1.0
DEFAULT_MAX_OMEGA_RADPS = 2.0   # the stall ramp's ceiling (rad/s): wheels -/+ 0.46 m/s

# The stall ramp's fixed constants: a pivot whose gyro shows less than STALL_FRACTION of
# its rate for STALL_S (s; the twin's motor lag is 0.29 s, sim.yaml's 0.2 s) has stalled;
# its rate then rises by RAMP_RADPS2 (rad/s per s), by at most RAMP_RADPS2 *
# MAX_RAMP_STEP_S (s) per update (a cycle late by seconds does not jump the rate to the
# ceiling).
STALL_S = 1.0
STALL_FRACTION = 0.25
RAMP_RADPS2 = 0.5
MAX_RAMP_STEP_S = 0.2


def default_max_omega_radps(omega_radps):
    """The stall ramp's ceiling when none is given: the larger of the default and the rate."""
    return max(DEFAULT_MAX_OMEGA_RADPS, omega_radps)


class PivotTurn:
    """The turn-in-place decision of one robot (see the module doc).

    ``enter_rad``: start a pivot above this |heading error| (rad, 0 = never pivot);
    ``exit_rad``: end it below this (rad, < enter_rad); ``omega_radps``: the pivot's turn
    rate (rad/s, > 0); ``max_omega_radps``: the stall ramp's ceiling (rad/s, at least
    ``omega_radps``; equal: no ramp; None: the larger of DEFAULT_MAX_OMEGA_RADPS and
    ``omega_radps``).
    """

    def __init__(self, enter_rad=DEFAULT_ENTER_RAD, exit_rad=DEFAULT_EXIT_RAD,
                 omega_radps=DEFAULT_OMEGA_RADPS, max_omega_radps=None):
        self._learned_radps = 0.0   # the rate that turned a stalled pivot (rad/s; 0: none)
        self.set_params(enter_rad, exit_rad, omega_radps, max_omega_radps)
        self.reset()

    def set_params(self, enter_rad, exit_rad, omega_radps, max_omega_radps=None):
        """Change the thresholds and the rates; the state stays.

        ``max_omega_radps`` None: the larger of DEFAULT_MAX_OMEGA_RADPS and
        ``omega_radps``. ValueError naming a bad one."""
        if max_omega_radps is None and isinstance(omega_radps, (int, float)):
            max_omega_radps = default_max_omega_radps(omega_radps)
        for name, v in (('pivot_enter_rad', enter_rad), ('pivot_exit_rad', exit_rad),
                        ('pivot_omega_radps', omega_radps),
                        ('pivot_max_omega_radps', max_omega_radps)):
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise ValueError(f'{name} must be a finite number, got {v!r}')
        if not 0.0 <= enter_rad <= math.pi:
            raise ValueError(f'pivot_enter_rad must be in [0, pi] (0 = off), got {enter_rad}')
        if enter_rad > 0.0 and not 0.0 < exit_rad < enter_rad:
            raise ValueError(f'pivot_exit_rad must be in (0, pivot_enter_rad {enter_rad:g}), '
                             f'got {exit_rad}')
        if not omega_radps > 0.0:
            raise ValueError(f'pivot_omega_radps must be > 0, got {omega_radps}')
        if not max_omega_radps >= omega_radps:
            raise ValueError(f'pivot_max_omega_radps must be >= pivot_omega_radps '
                             f'{omega_radps:g}, got {max_omega_radps}')
        self.enter_rad, self.exit_rad = float(enter_rad), float(exit_rad)
        self.omega_radps = float(omega_radps)
        self.max_omega_radps = float(max_omega_radps)

    def reset(self):
        """No pivot in progress, none to resume (a new start)."""
        self._direction = 0.0
        self._resume = False
        self.resumed = False        # the last update resumed an interrupted pivot
        self._start_pivot()

    def _start_pivot(self):
        """The stall ramp's state at the start of a pivot: the rate that turned the last."""
        self.rate_radps = min(self.max_omega_radps,      # this pivot's rate (rad/s)
                              max(self.omega_radps, self._learned_radps))
        self.ramping = False        # the stall ramp is raising it in this pivot
        self._restart_stall()

    def _restart_stall(self):
        """Count the stall afresh (a stop: the robot stood for another reason)."""
        self.stalled = False        # turning slower than STALL_FRACTION for STALL_S
        self._slow_since_s = None   # since when it turns slower than that (s)
        self._last_s = None         # the time of the last update with a gyro reading (s)

    def interrupt(self):
        """A stop: no pivot now, but one in progress resumes after it, at its rate."""
        self._resume = self._resume or self.active
        self._direction = 0.0
        self._restart_stall()

    def arm(self):
        """The target just left a corner: the next update pivots above ``exit_rad``.

        A corner of 45-57 deg (point_creator's corner_angle_rad to pivot_enter_rad) stops
        the robot like any other; from standing, the controller would take that heading
        error with wheel speeds in the dead band, so the turn is made in place too."""
        self._resume = True

    @property
    def active(self):
        """True while a pivot is in progress."""
        return self._direction != 0.0

    def update(self, theta_e_rad, now_s=None, measured_omega_radps=None):
        """The pivot's turn rate (rad/s, CCW positive) for this heading error, or None.

        None when the controller drives; also for a non-finite error (no pivot then).
        ``now_s`` (s) and ``measured_omega_radps`` (the gyro, rad/s CCW) feed the stall
        ramp (module doc); without them the rate does not ramp (it starts at ``omega_radps``
        or at the rate a stalled pivot learned)."""
        if self.enter_rad == 0.0 or not math.isfinite(theta_e_rad):
            self.reset()
            return None
        resume, self._resume = self._resume, False
        self.resumed = False
        if self.active:
            overshot = theta_e_rad * self._direction < 0.0 and abs(theta_e_rad) < math.pi / 2
            if abs(theta_e_rad) < self.exit_rad or overshot:
                self._direction = 0.0
                return None
        elif abs(theta_e_rad) > (self.exit_rad if resume else self.enter_rad):
            self._direction = 1.0 if theta_e_rad > 0.0 else -1.0
            self.resumed = resume
            if not resume:
                self._start_pivot()
        else:
            return None
        self._ramp(now_s, measured_omega_radps)
        return self._direction * self.rate_radps

    def _ramp(self, now_s, measured_omega_radps):
        """The stall ramp (module doc): raise :attr:`rate_radps` while the robot stands."""
        if now_s is None or measured_omega_radps is None or \
                not (math.isfinite(now_s) and math.isfinite(measured_omega_radps)):
            self._last_s = None
            return
        step_s = 0.0 if self._last_s is None else min(max(now_s - self._last_s, 0.0),
                                                      MAX_RAMP_STEP_S)
        self._last_s = now_s
        if measured_omega_radps * self._direction >= STALL_FRACTION * self.rate_radps:
            self._slow_since_s = None           # it turns: keep the rate that turned it
            self.stalled = False
            if self.ramping:
                self._learned_radps = self.rate_radps
            return
        if self._slow_since_s is None:
            self._slow_since_s = now_s
        over_s = now_s - self._slow_since_s - STALL_S      # stalled for this long (s)
        self.stalled = over_s >= 0.0
        if over_s > 0.0 and self.rate_radps < self.max_omega_radps:
            self.rate_radps = min(self.max_omega_radps,
                                  self.rate_radps + RAMP_RADPS2 * min(step_s, over_s))
            self.ramping = True
