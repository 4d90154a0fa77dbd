"""The paper's eq. 5 SMC with integral action on the cross-track error (``smc_i``).

Why: eq. 5 has no integrator, so a constant disturbance of the turn rate leaves a standing
offset. A left/right motor gain mismatch of m (a fraction of the wheel speeds) turns the
robot at omega + m v / a_w (a_w the wheel track, 0.46 m): 3 % at the ~0.4 m/s eq. 5 drives
is 0.026 rad/s, which eq. 5 with the field gains balances only 11 cm beside a straight
line (measured in the unit test's loop); an IMU heading bias shifts its errors the same way.

The law: eq. 5 unchanged (:func:`~p2p_nav_core.control.smc.smc_command`, the same k1, k2,
k3, vr and defaults as ``smc``), plus an integral of the lateral error on the turn rate::

    e     = -cross_track      (m; the path's offset to the LEFT of the robot, y_e's sign)
    I    += e * dt            (m s)
    omega = omega_eq5 + ki * I

e is the path preview's cross-track error when ``ControlInput.path`` is given, else
``ControlInput.cross_track_m`` when finite, else eq. 1's y_e (the target's lateral offset,
the cross-track error when the robot drives along the path). The cross-track error is the
better one: it comes from the position alone, so it stays right under a heading bias,
which rotates y_e (by about x_e * bias: 9 mm for 1 deg at the 0.5 m target).

The integral acts on omega, outside eq. 5's saturated surface, so eq. 5's own terms are
exactly those of ``smc`` and the integral's share is plain to read: ki * I rad/s.

Anti-windup, three rules:

* the state is clamped so |ki * I| <= ``i_limit`` (rad/s): however long the robot is held
  off the path (stuck, lifted, a wheel blocked) the integral term never exceeds it, and it
  unwinds at once when the error changes sign. The default 0.1 rad/s covers a mismatch of
  ~10 % at 0.4 m/s;
* it integrates only while |e| <= ``i_band_m`` (m): far from the path (the start, a
  recovery) eq. 5 does the work and the integral does not fill up on a transient that it
  would then overshoot by. The band must hold the standing offset the integral is there
  to remove (eq. 5 leaves ~4 cm per % of mismatch): the default 0.3 m covers ~7 %;
* :meth:`reset` clears it: the node calls reset on every stop, so a resume starts from eq.
  5 alone.

Tuning: linearised on a straight line (the node's tracker: target 0.5 m ahead, look-ahead
point 1.1 m ahead; v ~0.4 m/s) eq. 5 with the field gains is omega = -0.227 d - 0.228 psi
(d the cross-track error, psi the heading to the path): d'' + 0.228 d' + 0.091 d = 0, a
lightly damped loop (0.30 rad/s, damping 0.38). The integral makes it s^3 + 0.228 s^2 +
0.091 s + v ki, unstable beyond ki = 0.052; ki = 0.015 puts its three poles at the fastest
common decay, 0.076 1/s (a 13 s time constant). So with the field gains smc_i removes an
offset over tens of metres, not in a few: eq. 5's own gains set the pace (see
test_smc_integral's figures). The defaults are therefore not the field gains: the same
search and budget as for the other new controllers (scripts/benchmark_controllers --tune,
docs/benchmark.md) chose k2 0.6 rad/s (the authors' own gain on slinger7.1 and 8.1), k3
0.1 1/s and ki 0.03, with k1 0.2 and v_r 0.3 kept.

The reference turn rate: eq. 5's omega_r is the authors' k3 theta_e; with a path it also
takes the path's own turn rate, kff v kappa (kappa the curvature at the robot's station),
so that on a bend the sliding surface is not held off zero by the bend itself, and the
integral is left with the offsets alone (without it, slinger8 max 0.28 m against 0.11 m
with the field gains, seed 1).
"""
import math

from p2p_nav_core.control.base import Command, register
from p2p_nav_core.control.smc import SlidingModeController, smc_command


@register
class IntegralSlidingModeController(SlidingModeController):
    """Eq. 5 plus a bounded integral of the cross-track error on the turn rate."""

    name = 'smc_i'
    # the defaults of the tuned parameters are scripts/benchmark_controllers --tune's result
    # (docs/benchmark.md: seeds 101-120, the field line and slinger8, 8 evaluations)
    PARAMS = dict(SlidingModeController.PARAMS, k2=0.6, k3=0.1, ki=0.03, i_limit=0.1,
                  i_band_m=0.3,
                  kff=1.0)
    RANGES = dict(SlidingModeController.RANGES, ki=(0.0, 1.0), i_limit=(0.0, 1.0),
                  i_band_m=(0.0, 2.0), kff=(0.0, 2.0))
    DOCS = dict(SlidingModeController.DOCS,
                ki='integral gain on the cross-track error [rad/(s2 m)]',
                i_limit='bound of the integral term |ki I| [rad/s]',
                i_band_m='integrate only while |cross-track| <= this [m]',
                kff='share of the path curvature in the reference turn rate, '
                    'omega_r += kff v kappa [-]')
    ROS_PREFIX = 'smci_'
    # scripts/benchmark_controllers --tune: each parameter's candidates, tried in this
    # order from the defaults (the same budget of evaluations for every controller)
    TUNE = {'k2': (0.3, 0.6), 'k1': (0.6,), 'ki': (0.03, 0.05, 0.1), 'k3': (0.1,)}

    def validate(self, params):
        """Eq. 5's checks (named smc_i), and refuse a negative ``ki``, ``i_limit``, ``i_band_m``."""
        for k in ('k1', 'k2', 'k3', 'ki', 'i_limit', 'i_band_m', 'kff'):
            if params[k] < 0.0:
                raise ValueError(f'{self.name}: {k} must be >= 0, got {params[k]}')
        if not params['vr'] > 0.0:
            raise ValueError(f'{self.name}: reference speed vr must be > 0 m/s, '
                             f'got {params["vr"]}')

    def reset(self):
        """Forget the integral (m s)."""
        self.integral = 0.0

    @staticmethod
    def lateral_error(inp):
        """The path's offset to the left of the robot (m): the integrated error (module doc)."""
        if inp.path is not None:
            return -inp.path.cross_track_m
        if math.isfinite(inp.cross_track_m):
            return -inp.cross_track_m
        return inp.y_e

    def integral_term(self):
        """The integral's share of omega, ki * I (rad/s)."""
        return self.params['ki'] * self.integral

    def compute(self, inp):
        """Eq. 5 for ``inp``, then integrate its lateral error and add ki * I to omega."""
        p = self.params
        v, w = smc_command(inp.x_e, inp.y_e, inp.theta_e, inp.omega,
                           p['k1'], p['k2'], p['k3'], p['vr'])
        e = self.lateral_error(inp)
        dt = inp.dt if math.isfinite(inp.dt) and inp.dt > 0.0 else 0.0
        if abs(e) <= p['i_band_m']:
            self.integral += e * dt
        if p['ki'] > 0.0:
            bound = p['i_limit'] / p['ki']
            self.integral = min(bound, max(-bound, self.integral))
        else:
            self.integral = 0.0
        # eq. 5's reference turn rate omega_r is the path's: v kappa where the path bends
        # (the authors, without a path, had only k3 theta_e); the integral is then left
        # with the offsets alone, not with every bend
        ff = p['kff'] * v * inp.path.curvature_1pm if inp.path is not None else 0.0
        return Command(v=v, omega=w + ff + self.integral_term())
