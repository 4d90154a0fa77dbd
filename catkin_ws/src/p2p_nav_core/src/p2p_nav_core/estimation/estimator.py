"""The pose estimate of odometry_source: the Kalman filter, the fix gate and their sequencing,
with every stamped measurement fused at its stamp.

ROS-free. Each control cycle the node calls :meth:`PoseEstimator.step` with the cycle time,
the latest GPS fix (new or not), the GPS velocity if a new one came, and the IMU heading
read now; after the controller it records the command it published with
:meth:`PoseEstimator.set_command`. The estimator

* initialises the filter from a fix and the heading, and counts that fix as the first
  consistent one of the gate (:class:`~p2p_nav_core.estimation.fix_gate.FixGate`);
* judges each new fix by its Mahalanobis distance from the prediction *at the fix's stamp*;
  an accepted fix updates the filter there, a rejected one is dropped, and after
  ``gate.max_rejected_s`` of rejections the filter is reset (the caller stops and waits for
  ``gate.consistent_fixes`` consistent fixes again);
* fuses fixes and velocities at their stamps, as robot_localization does: it goes back to
  the last cycle before the stamp, predicts to the stamp with the command that was in
  effect, updates, and predicts forward again through the later cycles, re-applying the
  measurements fused there.

Why a history that is replayed, not a lag-aware update: a lag-aware update moves the fix
forward with the current velocity estimate, which assumes the velocity and the heading were
constant over the lag. They are not exactly when it matters: the command sets the velocity
of the ``cv`` model each cycle (a start from standstill changes it from 0 to v_r within a
cycle), and the IMU heading is fused every cycle. The replay re-runs exactly the filter's
own model with the commands and headings that were really applied, at the cost of a few
extra predict/update steps per fix (at 20 Hz with a 0.1 s lag, two cycles). Nothing is
replayed at all when measurements are stamped within the current cycle.

Process noise: Q is a variance per control cycle (``period_s``). Over a step of ``dt`` the
integrated components (X, Y, theta) get Q * dt / period_s, so a cycle that came late adds
more random walk; in the ``cv`` model the command sets the velocities and the turn rate at
every step, so their Q (how wrong the command may be) is added whole. Splitting a cycle at
a stamp refines the Euler step of the ``cv`` model (the position integrates the velocity
the command set at the last split, so the motion of a new command starts at the split,
not one cycle later), which is a closer discretisation, not the same numbers: a replay
equals the filter run in time order with the same splits.

Time never goes back: a cycle earlier than the estimate raises ValueError (a ROS clock that
stepped back: the caller resets the filter and stops), and a cycle at the very time of the
estimate (a clock that did not advance) fuses no second heading.

The ``paper`` model (eq. 7 as printed) adds the command to the velocity once per step, so
it is only defined per whole cycle: with it, measurements are fused at the cycle time (the
paper's own scheme), not at their stamps.
"""
from dataclasses import dataclass
import bisect
import math

from p2p_nav_core.estimation.fix_gate import FixGate
from p2p_nav_core.estimation.kalman import DEFAULT_MODEL, PoseKalman
from p2p_nav_core.estimation.measurements import (DEFAULT_PROCESS_NOISE,
                                                  DEFAULT_VEL_VARIANCE_M2PS2)

#: odometry_source's ``~fix_timeout_s``: no fix consistent with the estimate this long
#: stops the robot (s).
DEFAULT_FIX_TIMEOUT_S = 0.5
#: How far back a measurement's stamp may reach (s); older stamps are fused at the oldest
#: cycle kept. odometry_source refuses fixes older than ~fix_timeout_s
#: (DEFAULT_FIX_TIMEOUT_S) anyway.
DEFAULT_HISTORY_S = 1.0
#: A longer gap between two cycles (a stalled timer) is predicted as this (s).
DEFAULT_MAX_PREDICT_DT_S = 1.0
#: Initial covariance of a (re)started filter: the paper's P0 = I.
INITIAL_COVARIANCE = 1.0


@dataclass(frozen=True)
class Fix:
    """A GPS fix in the map frame: when it was taken (s), where (m), its 2x2 covariance."""

    stamp_s: float
    x_m: float
    y_m: float
    cov: object


@dataclass(frozen=True)
class Velocity:
    """A GPS velocity in the map frame (m/s east, north) at ``stamp_s`` (s)."""

    stamp_s: float
    vx_mps: float
    vy_mps: float
    var_m2ps2: float = DEFAULT_VEL_VARIANCE_M2PS2


@dataclass(frozen=True)
class Heading:
    """The IMU heading (rad, ENU) and turn rate (rad/s) read now, with their variances."""

    theta_rad: float
    var_theta: float
    omega_radps: float
    var_omega: float


@dataclass(frozen=True)
class StepResult:
    """What one :meth:`PoseEstimator.step` did.

    ``verdict``: the new fix's gate verdict ('accept', 'reject', 'reinit'), 'init' when it
    initialised the filter, or None without a new fix; ``nis``: its squared Mahalanobis
    distance (NaN if not judged); ``reset``: the filter was reset (persistent rejection)."""

    verdict: object = None
    nis: float = float('nan')
    reset: bool = False


class PoseEstimator:
    """Kalman filter + fix gate, measurements fused at their stamps (module docstring).

    Times are seconds on one clock (ROS time in the node). ``period_s`` is the control
    period Q is given for."""

    def __init__(self, model=DEFAULT_MODEL, q=DEFAULT_PROCESS_NOISE, gate=None,
                 period_s=0.05, history_s=DEFAULT_HISTORY_S,
                 max_predict_dt_s=DEFAULT_MAX_PREDICT_DT_S, antenna=(0.0, 0.0)):
        if not period_s > 0.0:
            raise ValueError(f'period_s must be > 0, got {period_s}')
        if not history_s >= period_s:
            raise ValueError(f'history_s must be >= period_s ({period_s}), got {history_s}')
        self.kalman = PoseKalman(model, q=q)
        self.gate = gate if gate is not None else FixGate()
        self.period_s = float(period_s)
        self.history_s = float(history_s)
        self.max_predict_dt_s = float(max_predict_dt_s)
        self.fuse_at_stamps = model != 'paper'
        # the GNSS antenna's (forward, left) offset from the turning centre (m): fixes are
        # where the antenna is (PoseKalman.update_position); the state is the centre's
        self.antenna = (float(antenna[0]), float(antenna[1]))
        if not all(math.isfinite(a) for a in self.antenna):
            raise ValueError(f'antenna offset must be finite, got {antenna}')
        self.last_accepted_s = None     # stamp of the last fix the gate accepted
        self._reset_history()

    # -- state -----------------------------------------------------------------------------
    @property
    def initialized(self):
        """Whether the filter holds an estimate (initialised from a fix, not reset since)."""
        return self.kalman.initialized

    @property
    def trusted(self):
        """The gate has seen enough consistent fixes since the (re)start to drive."""
        return self.kalman.initialized and self.gate.trusted

    @property
    def time_s(self):
        """The time of the estimate (the last cycle), or None."""
        return self._snaps[-1][0] if self._snaps else None

    @property
    def pose(self):
        """(X m, Y m, theta rad) of the estimate."""
        return self.kalman.pose

    @property
    def x(self):
        """A copy of the state [X, vX, Y, vY, theta, omega]."""
        return self.kalman.x

    @property
    def P(self):  # noqa: N802 -- the filter's name
        """A copy of the 6x6 state covariance P."""
        return self.kalman.P

    def reset(self):
        """Forget the estimate: the next step with a fix initialises it again."""
        self.kalman.reset()
        self.gate.restart()
        self.last_accepted_s = None
        self._reset_history()

    def _reset_history(self):
        self._snaps = []        # (t, (x, P)) after everything fused up to t, ascending
        self._meas = []         # (t, seq, kind, z, r): fused measurements, ascending
        self._cmds = []         # (t, (v, omega)): the command in effect from t on
        self._seq = 0
        self._clean = False     # whether the filter holds the last snapshot's state

    def set_command(self, t_s, command):
        """The command published at cycle time ``t_s``; it drives the robot from then on.

        ``command``: (v m/s, omega rad/s).
        """
        u = (float(command[0]), float(command[1]))
        if not self._snaps:                     # no estimate yet: only the latest counts
            self._cmds = [(t_s, u)]
        elif self._cmds and self._cmds[-1][0] >= t_s:
            self._cmds[-1] = (self._cmds[-1][0], u)     # same cycle: the last word counts
        else:
            self._cmds.append((t_s, u))

    # -- the cycle -------------------------------------------------------------------------
    def step(self, now_s, fix, fix_is_new, vel, heading):
        """One control cycle at ``now_s`` (s); returns a :class:`StepResult`.

        Predicts, fuses ``fix`` (a :class:`Fix`, if ``fix_is_new``) and ``vel`` (a
        :class:`Velocity` or None) at their stamps, and ``heading`` (a :class:`Heading`, or
        None once initialised: a cycle without the IMU still fuses the fix and
        the velocity) now. Not initialised, ``fix`` (new or not) and ``heading``
        initialise the filter at ``now_s`` (with ``vel``'s velocity when given, else
        standstill)."""
        if not self.kalman.initialized:
            vx, vy = (vel.vx_mps, vel.vy_mps) if vel is not None else (0.0, 0.0)
            c, s = math.cos(heading.theta_rad), math.sin(heading.theta_rad)
            fx, ly = self.antenna
            self.kalman.initialize([fix.x_m - fx * c + ly * s, vx, fix.y_m - fx * s - ly * c,
                                    vy, heading.theta_rad, heading.omega_radps],
                                   INITIAL_COVARIANCE)
            self.gate.initialized_from_fix()
            self.last_accepted_s = fix.stamp_s
            self._snaps = [(now_s, self.kalman.state())]
            self._clean = True
            return StepResult('init')
        new = []
        if fix_is_new:
            new.append((self._stamp(fix.stamp_s, now_s), 'fix', fix))
        if vel is not None:
            new.append((self._stamp(vel.stamp_s, now_s), 'vel', vel))
        result = self._advance(now_s, new, heading)
        if result.verdict == 'accept':
            self.last_accepted_s = fix.stamp_s
        elif result.verdict == 'reinit':
            self.reset()
            return StepResult('reinit', result.nis, reset=True)
        return result

    def predict_to(self, now_s):
        """Predict to ``now_s`` with no measurement (a cycle without a usable heading)."""
        if self.kalman.initialized:
            self._advance(now_s, [], None)

    def _stamp(self, stamp_s, now_s):
        """Where a measurement is fused: its stamp, within [oldest kept cycle, now]."""
        if not self.fuse_at_stamps:
            return now_s
        oldest = self._snaps[0][0] if self._snaps else now_s
        return min(max(stamp_s, oldest), max(now_s, oldest))

    def _advance(self, now_s, new, heading):
        """Bring the estimate to ``now_s``, fusing ``new`` [(t, kind, msg)] at their times
        and ``heading`` at now; replays the history when a time lies before the estimate."""
        last_t = self._snaps[-1][0]
        if now_s < last_t:
            raise ValueError(f'time went back: cycle at {now_s:.3f} s, the estimate is at '
                             f'{last_t:.3f} s')
        if now_s == last_t:                     # the clock did not advance: that cycle's
            heading = None                      # heading is in already
        t0 = min([t for t, _, _ in new] + [now_s])
        clean, self._clean = self._clean, False     # True again once this one finished
        # events in time order; at one instant: the measurements fused there before
        # (re-applied), then the new ones (judged by the gate), then the cycle's snapshot,
        # which holds everything fused up to its time
        events = [(t, 1, kind, msg) for t, kind, msg in new]
        kept = None
        if t0 >= last_t and clean:
            # nothing to fuse before the estimate (the common cycle: no replay). The filter
            # holds the last snapshot's state (the last advance finished: one that raised
            # may have left it past it), and no measurement lies after it.
            start_t = last_t
        else:
            # the last cycle at or before t0: the state to start from
            times = [t for t, _ in self._snaps]
            i = max(0, bisect.bisect_right(times, t0) - 1)
            start_t, start_state = self._snaps[i]
            replay_cycles = times[i + 1:]
            kept = (self._snaps, self._meas)    # rebound below, never changed in place
            self._snaps = self._snaps[:i + 1]
            self.kalman.restore(start_state)
            # ... after start_t: the measurements fused then and the cycles since
            events += [(m[0], 0, 'old', m) for m in self._meas if m[0] > start_t]
            events += [(t, 2, 'snap', None) for t in replay_cycles]
            self._meas = [m for m in self._meas if m[0] <= start_t]
        events.sort(key=lambda e: (e[0], e[1]))
        try:
            return self._run_events(events, start_t, now_s, heading)
        except Exception:
            if kept is not None:
                # a replay that raised part way (a refused measurement) had cut the history
                # back to its start: restored, so the next cycle replays it all again
                # instead of predicting from there without the measurements since
                self._snaps, self._meas = kept
            raise

    def _run_events(self, events, start_t, now_s, heading):
        """The events of :meth:`_advance` from ``start_t``, then the heading at now."""
        t = start_t
        result = StepResult()
        for te, _, kind, item in events:
            t = self._predict(t, te)
            if kind == 'snap':
                self._snaps.append((te, self.kalman.state()))
            elif kind == 'old':
                self._apply(item)
                self._meas.append(item)         # still fused: the next replay needs it
            elif kind == 'fix':
                nis = self.kalman.position_nis(item.x_m, item.y_m, item.cov, self.antenna)
                verdict = self.gate.judge(nis, item.stamp_s)
                result = StepResult(verdict, nis)
                if verdict == 'reinit':
                    return result
                if verdict == 'accept':
                    self._fuse(te, 'pos', (item.x_m, item.y_m), item.cov)
            elif kind == 'vel':
                self._fuse(te, 'vel', (item.vx_mps, item.vy_mps), item.var_m2ps2)
            if te == start_t and kind != 'snap':
                # fused at the start cycle's own time: that snapshot must hold it, since a
                # later replay from it only re-applies what came after it
                self._snaps[-1] = (start_t, self.kalman.state())
        t = self._predict(t, now_s)
        if heading is not None:
            self._fuse(now_s, 'heading', (heading.theta_rad, heading.omega_radps),
                       (heading.var_theta, heading.var_omega))
        if self._snaps and self._snaps[-1][0] == now_s:
            self._snaps[-1] = (now_s, self.kalman.state())
        else:
            self._snaps.append((now_s, self.kalman.state()))
        self._forget(now_s)
        self._clean = True
        return result

    def _fuse(self, t_s, kind, z, r):
        m = (t_s, self._seq, kind, z, r)
        self._seq += 1
        self._apply(m)
        self._meas.append(m)

    def _apply(self, m):
        _, _, kind, z, r = m
        if kind == 'pos':
            self.kalman.update_position(z[0], z[1], r, self.antenna)
        elif kind == 'vel':
            self.kalman.update_velocity(z[0], z[1], r, self.antenna)
        else:
            self.kalman.update_heading(z[0], r[0], z[1], r[1])

    def _command_at(self, t_s):
        """The command in effect at ``t_s`` and when it ends (the next command's time)."""
        if self._cmds and t_s >= self._cmds[-1][0]:
            return self._cmds[-1][1], float('inf')     # the latest: the common case
        times = [t for t, _ in self._cmds]
        j = bisect.bisect_right(times, t_s) - 1
        u = self._cmds[j][1] if j >= 0 else (0.0, 0.0)
        end = self._cmds[j + 1][0] if j + 1 < len(self._cmds) else float('inf')
        return u, end

    def _predict(self, t_from, t_to):
        """Predict from ``t_from`` to ``t_to`` with the commands in effect; returns t_to."""
        t = t_from
        while t_to > t:
            u, end = self._command_at(t)
            t_next = min(t_to, end)
            dt = min(t_next - t, self.max_predict_dt_s)
            self.kalman.predict(dt, u, q_scale=dt / self.period_s)
            t = t_next
        return t_to

    def _forget(self, now_s):
        """Drop what lies more than ``history_s`` before now (keeping one cycle there)."""
        horizon = now_s - self.history_s
        while len(self._snaps) > 1 and self._snaps[1][0] <= horizon:
            self._snaps.pop(0)
        oldest = self._snaps[0][0]
        if self._meas and self._meas[0][0] <= oldest:
            self._meas = [m for m in self._meas if m[0] > oldest]
        while len(self._cmds) > 1 and self._cmds[1][0] <= oldest:
            self._cmds.pop(0)

