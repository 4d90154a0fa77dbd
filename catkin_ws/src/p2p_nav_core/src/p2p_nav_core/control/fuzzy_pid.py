"""The paper's alternatives to SMC (Section III): Fuzzy PID and the plain PID baseline.

Both steer on the heading error ``theta_e`` (rad): omega = Kp*e + Ki*int(e) + Kd*de/dt, the
derivative through a first-order filter with coefficient N (Simulink's PID block,
D*N*s/(s+N)), integrated with the controller's ``dt``.

* ``pid``: fixed gains (the authors' P = 3, I = 0.9, D = 3) at constant speed ``v``, with
  a derivative filter of N = 10 rad/s where the authors' Simulink model had N = 100.
  Why: the nodes run the PID at 20 Hz, whose Nyquist rate is pi / 0.05 s = 63 rad/s. At
  N = 100 the filter passes everything the loop can see (backward Euler: 83 % of each new
  raw derivative), so D = 3 differentiates the heading noise of the IMU and of the fix
  (theta_e aims at a point ~1 m ahead, so 1.5 cm of RTK noise is ~1 deg of theta_e) and
  the command chatters. N = 10 (a time constant of two cycles) keeps the derivative action
  on the robot's own motion, which is slower. Measured in the default sim on the 30 x 20 m
  field (pid, seed 1, the first 1000 s, two runs side by side): cross-track RMS 0.0155 ->
  0.0116 m, p99 0.042 -> 0.031 m. The paper's study (:mod:`p2p_nav_core.sim.study`) keeps
  N = 100: it integrates at 2 ms without sensor noise, as Simulink did.
* ``fuzzy_pid``: base gains (P = 1, I = 1, D = 0) varied each cycle by the authors'
  ``fuzzypidomega.fis`` (inputs: distance error d_e in [0, 1] m and |theta_e| in [0, pi];
  outputs dKp, dKi, dKd: Kp = P + dKp, ...), and the speed from ``fuzzypidspeed.fis``
  (inputs |theta_e|, d_e; output v in [0, 1.2] m/s) scaled by ``speed_scale``.

The distance error d_e of the paper's Fig. 3 is read as the robot's distance to the
reference trajectory (the cross-track error): with the distance to the next point the
speed system would brake permanently, its "big distance" set covering every point
spacing the authors used. When the caller does not know the cross-track error
(``ControlInput.cross_track_m`` is NaN), |y_e| — the lateral offset to the target in the
robot frame, equal to the cross-track error when the robot drives along the path — is used.
"""
import math

from p2p_nav_core.control.base import Command, Controller, register
from p2p_nav_core.control.fuzzy import builtin_fis_path, load_fis


class _HeadingPid:
    """PID on the heading error with a filtered derivative (Simulink's parallel form)."""

    def __init__(self):
        self.reset()

    def reset(self):
        self.integral = 0.0
        self.prev_error = None
        self.deriv = 0.0

    def step(self, error, dt, kp, ki, kd, n):
        if dt <= 0.0 or not math.isfinite(dt):
            dt = 0.0
        self.integral += error * dt
        if self.prev_error is not None and dt > 0.0:
            # Backward-Euler discretisation of N*s/(s+N) applied to the error.
            raw = (error - self.prev_error) / dt
            alpha = n * dt / (1.0 + n * dt)
            self.deriv += alpha * (raw - self.deriv)
        self.prev_error = error
        return kp * error + ki * self.integral + kd * self.deriv


def _check_nonnegative(name, params, keys):
    for k in keys:
        if params[k] < 0:
            raise ValueError(f'{name}: {k} must be >= 0, got {params[k]}')


@register
class PidController(Controller):
    """Plain PID on the heading error at constant speed (the paper's baseline)."""

    name = 'pid'
    PARAMS = {'kp': 3.0, 'ki': 0.9, 'kd': 3.0, 'n': 10.0, 'v': 0.3}     # n: module docstring
    RANGES = {'kp': (0.0, 50.0), 'ki': (0.0, 50.0), 'kd': (0.0, 50.0), 'n': (0.1, 1000.0),
              'v': (0.0, 2.0)}
    DOCS = {'kp': 'proportional gain on theta_e [1/s]', 'ki': 'integral gain [1/s2]',
            'kd': 'derivative gain [-]', 'n': 'derivative filter coefficient [1/s]',
            'v': 'constant forward speed [m/s]'}
    ROS_PREFIX = 'pid_'

    def validate(self, params):
        """Refuse a negative gain or speed ``v`` (m/s), and a filter coefficient ``n`` <= 0."""
        _check_nonnegative(self.name, params, ('kp', 'ki', 'kd', 'v'))
        if params['n'] <= 0:
            raise ValueError(f'{self.name}: n must be > 0')

    def reset(self):
        """Forget the integral, the previous error and the filtered derivative."""
        self._pid = _HeadingPid()

    def compute(self, inp):
        """The PID on ``inp.theta_e`` over ``inp.dt``, at the constant speed ``v`` (m/s)."""
        p = self.params
        omega = self._pid.step(inp.theta_e, inp.dt, p['kp'], p['ki'], p['kd'], p['n'])
        return Command(p['v'], omega)


@register
class FuzzyPidController(Controller):
    """PID whose gains and speed come from the authors' Mamdani systems.

    ``omega_fis``, ``speed_fis``: paths of the gain and speed systems (default: the
    authors' ``fuzzypidomega.fis`` and ``fuzzypidspeed.fis``, see the module doc).
    """

    name = 'fuzzy_pid'
    PARAMS = {'kp': 1.0, 'ki': 1.0, 'kd': 0.0, 'n': 100.0, 'speed_scale': 1.0}
    # base gains, to which the rules add dKp, dKi, dKd
    RANGES = {'kp': (0.0, 50.0), 'ki': (0.0, 50.0), 'kd': (0.0, 50.0), 'n': (0.1, 1000.0),
              'speed_scale': (0.0, 2.0)}
    DOCS = {'kp': 'base proportional gain [1/s]', 'ki': 'base integral gain [1/s2]',
            'kd': 'base derivative gain [-]', 'n': 'derivative filter coefficient [1/s]',
            'speed_scale': 'scale of the speed system\'s output [-]'}
    ROS_PREFIX = 'fuzzy_pid_'

    def __init__(self, omega_fis=None, speed_fis=None, **params):
        self.omega_fis = load_fis(omega_fis or builtin_fis_path('fuzzypidomega.fis'))
        self.speed_fis = load_fis(speed_fis or builtin_fis_path('fuzzypidspeed.fis'))
        if len(self.omega_fis.inputs) != 2 or len(self.omega_fis.outputs) != 3:
            raise ValueError(f'{self.omega_fis.source}: expected 2 inputs (d_e, |theta_e|) '
                             'and 3 outputs (dKp, dKi, dKd)')
        if len(self.speed_fis.inputs) != 2 or len(self.speed_fis.outputs) != 1:
            raise ValueError(f'{self.speed_fis.source}: expected 2 inputs (|theta_e|, d_e) '
                             'and 1 output (speed)')
        super().__init__(**params)

    def validate(self, params):
        """Refuse a negative ``speed_scale`` and a filter coefficient ``n`` <= 0."""
        _check_nonnegative(self.name, params, ('speed_scale',))
        if params['n'] <= 0:
            raise ValueError(f'{self.name}: n must be > 0')

    def reset(self):
        """Forget the PID's state; ``last_gains`` are the base gains again."""
        self._pid = _HeadingPid()
        self.last_gains = (self.params['kp'], self.params['ki'], self.params['kd'])

    def gains(self, d_e, abs_theta_e):
        """(Kp, Ki, Kd) for a distance error (m) and an absolute heading error (rad)."""
        dkp, dki, dkd = self.omega_fis.evaluate(d_e, abs_theta_e)
        p = self.params
        return p['kp'] + dkp, p['ki'] + dki, p['kd'] + dkd

    def speed(self, d_e, abs_theta_e):
        """Forward speed (m/s) from the speed system.

        ``d_e``: the distance error (m); ``abs_theta_e``: the absolute heading error (rad).
        """
        return self.params['speed_scale'] * self.speed_fis.evaluate(abs_theta_e, d_e)[0]

    def compute(self, inp):
        """Gains and speed from the fuzzy systems, then the PID on ``inp.theta_e``.

        d_e is ``|inp.cross_track_m|``, or ``|inp.y_e|`` when that is NaN (module doc); the
        gains used are kept in ``last_gains``.
        """
        d_e = abs(inp.cross_track_m) if math.isfinite(inp.cross_track_m) else abs(inp.y_e)
        a = abs(inp.theta_e)
        kp, ki, kd = self.gains(d_e, a)
        self.last_gains = (kp, ki, kd)
        omega = self._pid.step(inp.theta_e, inp.dt, kp, ki, kd, self.params['n'])
        return Command(self.speed(d_e, a), omega)
