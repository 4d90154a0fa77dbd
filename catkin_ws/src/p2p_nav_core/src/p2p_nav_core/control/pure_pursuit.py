"""Pure pursuit (Coulter 1992) as a :class:`~p2p_nav_core.control.Controller`.

Each cycle the goal point is the path point at the lookahead distance L from the robot,
ahead of its projection (:meth:`~p2p_nav_core.control.path.PathPreview.point_ahead`), in the
robot frame (x_g ahead, y_g left). The arc through the robot, tangent to its heading, that
passes through the goal has the curvature::

    gamma = 2 * y_g / D^2          (D = hypot(x_g, y_g), the distance to the goal)
    v     = v_ref,    omega = v * gamma

On the path D = L (Coulter's 2 x / l^2 in his axes); near the path's end the goal is the
end itself and D < L. The lookahead grows with the speed: L = clamp(l0 + kv * |v|, L_min,
L_max), ``v`` the estimated speed (``ControlInput.v``, m/s); kv = 0 (the default) keeps L
constant. Linearised on a straight path at speed v the loop is s^2 + (2 v / L) s +
2 v^2 / L^2: damping 0.71 whatever v and L, natural frequency sqrt(2) v / L (0.71 rad/s at
0.3 m/s and L = 0.6 m); a larger L is smoother and slower, and cuts corners more. The
default L = 0.4 m is the tuning's (scripts/benchmark_controllers --tune, docs/benchmark.md).

Without a path (``ControlInput.path`` None) the goal is eq. 1's target point (x_e, y_e),
whose distance is the lookahead. D is floored at L_min either way, so a goal that comes
close (the last point of a track) cannot ask for an unbounded curvature.

A goal behind the robot (x_g < 0) still gives gamma = 2 y_g / D^2: the robot turns toward
its side on an arc through it; a goal straight behind (y_g = 0) gives gamma = 0. The node
turns in place at corners itself, so this only happens when the robot has been pushed
past the goal.
"""
from p2p_nav_core.control.base import Command, Controller, register


def lookahead_m(speed_mps, l0_m, gain_s, l_min_m, l_max_m):
    """The speed-scaled lookahead distance (m): clamp(l0 + gain * |speed|, l_min, l_max)."""
    return min(l_max_m, max(l_min_m, l0_m + gain_s * abs(speed_mps)))


def pursuit_curvature(x_goal_m, y_goal_m, floor_m=0.0):
    """Curvature (1/m, left positive) of the arc from the robot to a goal in its frame.

    gamma = 2 y / D^2 with D the goal's distance (m), floored at ``floor_m``; 0 for a goal
    at the robot itself.
    """
    d2 = max(x_goal_m * x_goal_m + y_goal_m * y_goal_m, floor_m * floor_m)
    if d2 <= 0.0:
        return 0.0
    return 2.0 * y_goal_m / d2


@register
class PurePursuitController(Controller):
    """Pure pursuit (Coulter 1992): the arc to a goal point at a lookahead on the path."""

    name = 'pure_pursuit'
    # the defaults of the tuned parameters are scripts/benchmark_controllers --tune's result
    # (docs/benchmark.md: seeds 101-120, the field line and slinger8, 8 evaluations)
    PARAMS = {'v': 0.3, 'lookahead_m': 0.4, 'lookahead_gain_s': 0.0,
              'lookahead_min_m': 0.3, 'lookahead_max_m': 2.0}
    RANGES = {'v': (0.0, 2.0), 'lookahead_m': (0.05, 5.0), 'lookahead_gain_s': (0.0, 10.0),
              'lookahead_min_m': (0.05, 5.0), 'lookahead_max_m': (0.05, 10.0)}
    DOCS = {'v': 'constant forward speed [m/s]',
            'lookahead_m': 'lookahead distance at standstill, l0 [m]',
            'lookahead_gain_s': 'lookahead growth with the speed, L = l0 + gain * v [s]',
            'lookahead_min_m': 'smallest lookahead, also the floor of the goal distance [m]',
            'lookahead_max_m': 'largest lookahead [m]'}
    ROS_PREFIX = 'pp_'
    # scripts/benchmark_controllers --tune: each parameter's candidates, tried in this
    # order from the defaults (the same budget of evaluations for every controller)
    TUNE = {'lookahead_m': (0.4, 0.5, 0.8, 1.0), 'lookahead_gain_s': (0.5, 1.0, 2.0),
            'lookahead_min_m': (0.2,)}

    def validate(self, params):
        """Refuse ``lookahead_min_m`` > ``lookahead_max_m`` (m) and a negative speed or gain."""
        if params['lookahead_min_m'] > params['lookahead_max_m']:
            raise ValueError(f'{self.name}: lookahead_min_m ({params["lookahead_min_m"]}) must '
                             f'be <= lookahead_max_m ({params["lookahead_max_m"]})')
        for k in ('v', 'lookahead_gain_s'):
            if params[k] < 0.0:
                raise ValueError(f'{self.name}: {k} must be >= 0, got {params[k]}')

    def lookahead(self, speed_mps):
        """The lookahead distance (m) at an estimated speed (m/s)."""
        p = self.params
        return lookahead_m(speed_mps, p['lookahead_m'], p['lookahead_gain_s'],
                           p['lookahead_min_m'], p['lookahead_max_m'])

    def goal(self, inp):
        """The goal point (ahead, left) in the robot frame (m) for one ControlInput.

        On ``inp.path`` at the lookahead (speed ``inp.v``); eq. 1's target (x_e, y_e) when
        there is no path.
        """
        if inp.path is None:
            return inp.x_e, inp.y_e
        return inp.path.point_ahead(self.lookahead(inp.v))

    def compute(self, inp):
        """Speed ``v`` and omega = v * 2 y_g / D^2 toward :meth:`goal` (module doc)."""
        p = self.params
        xg, yg = self.goal(inp)
        gamma = pursuit_curvature(xg, yg, p['lookahead_min_m'])
        return Command(v=p['v'], omega=p['v'] * gamma)
