"""The Stanley controller (Hoffmann et al. 2007) on a virtual bicycle (``stanley``).

Hoffmann, Tomlin, Montemerlo, Thrun, "Autonomous automobile trajectory tracking for
off-road driving" (ACC 2007) steer the front wheels by::

    delta = psi_e + atan(k e / (k_soft + v))     (clamped to +-delta_max)

psi_e the heading error to the path and e the cross-track error of the FRONT AXLE, v the
measured speed; k_soft keeps the gain finite at standstill. Linearised on a straight line
the front axle's error obeys e' = -k v / (k_soft + v) e: it decays exponentially, at
k = 1/s about 0.75 1/s at 0.3 m/s.

A differential drive has no front axle: a virtual bicycle of wheelbase L (``wheelbase_m``)
puts one L ahead of the robot's centre (the rear axle, which turns about itself as a
diff-drive does), and the bicycle's turn rate is the command::

    omega = v_ref * tan(delta) / L,    v = v_ref

The front point, (x + L cos theta, y + L sin theta) in the map frame, is projected onto
the path near the robot's station (:meth:`~p2p_nav_core.control.path.PathPreview.project`,
which does not move the tracker's station); e is its signed distance (left of the path
positive) and psi_e the path's direction at its foot minus the heading. Signs: a robot
LEFT of the path (e > 0) gets delta < 0, a right turn (Hoffmann's e is positive to the
right; this code's is the path preview's, left positive, hence the minus below).

Optional yaw-rate damping (``yaw_damping_s``, Hoffmann's k_d,yaw; 0 by default): delta -=
k_d (omega_measured - v_ref * curvature), the path's curvature at the front foot. It damps
the heading oscillation that the IMU's yaw rate shows; the paper's robot has no steering
servo, so Hoffmann's steering-delay term has no counterpart.

Without a path (``ControlInput.path`` None), from eq. 1's errors: psi_e = theta_e (the
bearing to the tracker's look-ahead point, which already leans toward the path, so the
fallback steers more firmly than on the path) and e = -y_e (the target is on the path, so
the robot lies -y_e to its left when it drives along the path).
"""
import math

from p2p_nav_core.control.base import Command, Controller, register
from p2p_nav_core.geo.angles import wrap_angle


def stanley_steering(psi_e, e_left_m, speed_mps, k, k_soft, delta_max):
    """Hoffmann's steering angle (rad) for a heading error and a front-axle offset.

    ``psi_e``: the path's direction minus the heading (rad); ``e_left_m``: the front
    axle's distance LEFT of the path (m); ``speed_mps``: the measured speed (its size is
    used); ``k`` (1/s), ``k_soft`` (m/s); the result is clamped to +-``delta_max`` (rad).
    """
    delta = psi_e - math.atan(k * e_left_m / (k_soft + abs(speed_mps)))
    if not math.isfinite(delta):
        return delta            # NaN: not clamped to a full lock; the node stops on it
    return min(delta_max, max(-delta_max, delta))


@register
class StanleyController(Controller):
    """Stanley (Hoffmann et al. 2007): heading error plus atan of the front axle's offset."""

    name = 'stanley'
    # the defaults of the tuned parameters are scripts/benchmark_controllers --tune's result
    # (docs/benchmark.md: seeds 101-120, the field line and slinger8, 8 evaluations)
    PARAMS = {'v': 0.3, 'k': 1.0, 'k_soft': 0.1, 'wheelbase_m': 0.3, 'delta_max': 1.0,
              'yaw_damping_s': 0.0}
    RANGES = {'v': (0.0, 2.0), 'k': (0.0, 20.0), 'k_soft': (0.001, 5.0),
              'wheelbase_m': (0.05, 5.0), 'delta_max': (0.05, 1.5), 'yaw_damping_s': (0.0, 5.0)}
    DOCS = {'v': 'constant forward speed [m/s]',
            'k': 'gain on the front axle cross-track error, atan(k e / (k_soft + v)) [1/s]',
            'k_soft': 'softening speed, keeps the gain finite at standstill [m/s]',
            'wheelbase_m': 'virtual bicycle wheelbase: the front axle this far ahead [m]',
            'delta_max': 'largest steering angle of the virtual bicycle [rad]',
            'yaw_damping_s': 'yaw-rate damping, delta -= kd (omega - v curvature) [s]'}
    ROS_PREFIX = 'stanley_'
    # scripts/benchmark_controllers --tune: each parameter's candidates, tried in this
    # order from the defaults (the same budget of evaluations for every controller)
    TUNE = {'k': (0.5, 2.0, 4.0), 'k_soft': (0.3,), 'yaw_damping_s': (0.1, 0.3),
            'wheelbase_m': (0.3,)}

    def validate(self, params):
        """Refuse a negative speed, gain or damping, and ``k_soft`` or ``wheelbase_m`` <= 0."""
        for k in ('v', 'k', 'yaw_damping_s'):
            if params[k] < 0.0:
                raise ValueError(f'{self.name}: {k} must be >= 0, got {params[k]}')
        for k in ('k_soft', 'wheelbase_m', 'delta_max'):
            if not params[k] > 0.0:
                raise ValueError(f'{self.name}: {k} must be > 0, got {params[k]}')

    def errors(self, inp):
        """(psi_e rad, e m left of the path, curvature 1/m) of the front axle (module doc)."""
        pv = inp.path
        if pv is None:
            return inp.theta_e, -inp.y_e, 0.0
        wb = self.params['wheelbase_m']
        foot = pv.project(pv.x_m + wb * math.cos(pv.theta_rad),
                          pv.y_m + wb * math.sin(pv.theta_rad))
        return (wrap_angle(foot.heading_rad - pv.theta_rad), foot.cross_track_m,
                pv.curvature_at(foot.station_m))

    def compute(self, inp):
        """Speed ``v`` and the virtual bicycle's turn rate v tan(delta) / L."""
        p = self.params
        psi_e, e, curvature = self.errors(inp)
        delta = psi_e
        if p['yaw_damping_s'] > 0.0:
            delta -= p['yaw_damping_s'] * (inp.omega - p['v'] * curvature)
        delta = stanley_steering(delta, e, inp.v, p['k'], p['k_soft'], p['delta_max'])
        return Command(v=p['v'], omega=p['v'] * math.tan(delta) / p['wheelbase_m'])
