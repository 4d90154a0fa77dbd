"""Sliding Mode Control, the paper's eq. 5, as a :class:`~p2p_nav_core.control.Controller`.

Switching surface (eq. 4): s1 = x_e, s2 = theta_e + atan(v_r * y_e). Control laws (eq. 5)::

    v       = y_e*omega + v_r*cos(theta_e) + k1*sat(x_e)
    omega_c = omega_r + y_e*a_r / (1 + (v_r*y_e)^2)
              + v_r^2*sin(theta_e) / (1 + (v_r*y_e)^2)
              + k2*sat(theta_e + atan(v_r*y_e))

with omega_r = k3*theta_e (the reference turn rate, proportional to the heading error),
sat(s) = clamp(s, -1, 1), a_r = 0 (constant reference speed) and omega the *measured* turn
rate. Errors in the robot frame as in eq. 1: x_e ahead, y_e left, theta_e the heading error.
"""
import math

from p2p_nav_core.control.base import Command, Controller, register


def sat(s):
    """The saturation function of eq. 5: clamp to [-1, 1]."""
    return min(1.0, max(-1.0, s))


def smc_command(x_e, y_e, theta_e, omega, k1, k2, k3, vr, a_r=0.0):
    """Eq. 5: tracking errors and measured turn rate -> (v m/s, omega rad/s) to command.

    ``x_e``, ``y_e``: m; ``theta_e``: rad; ``omega``: the measured turn rate (rad/s);
    ``vr``: the reference speed (m/s); ``a_r``: the reference acceleration (m/s^2); the
    gains ``k1`` (m/s), ``k2`` (rad/s) and ``k3`` (1/s).
    """
    omega_r = k3 * theta_e
    den = 1.0 + (vr * y_e) ** 2
    v = y_e * omega + vr * math.cos(theta_e) + k1 * sat(x_e)
    w = (omega_r + y_e * a_r / den + vr ** 2 * math.sin(theta_e) / den
         + k2 * sat(theta_e + math.atan(vr * y_e)))
    return v, w


@register
class SlidingModeController(Controller):
    """Eq. 5 with the authors' final field gains as defaults (k1 0.2, k2 0.12, k3 0, v_r 0.3)."""

    name = 'smc'
    PARAMS = {'k1': 0.2, 'k2': 0.12, 'k3': 0.0, 'vr': 0.3}
    # the field gains the authors tried lie within 0..0.8 (k1, k2), 0..0.2 (k3), 0.3..0.4
    # (vr); the study used 1 for all; the robot's DAC cap is 0.88 m/s, its full scale 2.6
    RANGES = {'k1': (0.0, 5.0), 'k2': (0.0, 5.0), 'k3': (0.0, 5.0), 'vr': (0.01, 2.0)}
    DOCS = {'k1': 'gain on sat(x_e) [m/s]', 'k2': 'gain on sat(theta_e + atan(vr y_e)) [rad/s]',
            'k3': 'omega_r = k3 * theta_e [1/s]', 'vr': 'reference speed [m/s]'}

    def validate(self, params):
        """Refuse a negative gain and a reference speed ``vr`` (m/s) that is not > 0."""
        for k in ('k1', 'k2', 'k3'):
            if params[k] < 0.0:
                raise ValueError(f'smc: gain {k} must be >= 0, got {params[k]}')
        if not params['vr'] > 0.0:
            raise ValueError(f'smc: reference speed vr must be > 0 m/s, got {params["vr"]}')

    def compute(self, inp):
        """Eq. 5 for one :class:`ControlInput`, with its measured turn rate ``inp.omega``."""
        p = self.params
        v, w = smc_command(inp.x_e, inp.y_e, inp.theta_e, inp.omega,
                           p['k1'], p['k2'], p['k3'], p['vr'])
        return Command(v=v, omega=w)
