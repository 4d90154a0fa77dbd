"""The one interface every path-tracking controller implements.

A controller gets the tracking errors and the measured state, and returns the body twist
to command. The simulation study, odometry_source and later controllers all use it, so a
controller is chosen by name (``~controller``) and its gains are plain keyword parameters
that can be changed live with :meth:`Controller.set_params`.

Frames: errors as in the paper's eq. 1, in the robot frame: ``x_e`` ahead, ``y_e`` left of
the robot (m), ``theta_e`` the heading error (rad, wrapped to (-pi, pi]).
"""
from dataclasses import dataclass
import math


@dataclass(frozen=True)
class ControlInput:
    """What a controller sees each cycle."""

    x_e: float                 # error to the target, ahead of the robot (m)
    y_e: float                 # error to the target, left of the robot (m)
    theta_e: float             # heading error (rad)
    omega: float = 0.0         # measured turn rate (rad/s)
    v: float = 0.0             # measured/estimated forward speed (m/s)
    dt: float = 0.05           # time since the previous cycle (s)
    # signed distance to the path, when known; the node leaves it NaN (fuzzy_pid's d_e is
    # then |y_e|, as the authors'); the path controllers take path.cross_track_m
    cross_track_m: float = float('nan')
    # the reference path around the robot (p2p_nav_core.control.path.PathPreview), or None
    # when no path is known: a controller that steers by the path's geometry (pure
    # pursuit, Stanley, MPC) then falls back to eq. 1's target point
    path: object = None


#: the controller's dt is the time since its previous cycle, clamped to these multiples of
#: the period: shorter would blow a derivative up on jitter, longer is a stall (5 periods
#: is 0.25 s at 20 Hz; the fix timeout stops the robot at 0.5 s)
MIN_DT_PERIODS = 0.2
MAX_DT_PERIODS = 5.0


def controller_dt(now_s, last_s, period_s):
    """The ``dt`` (s) of a controller's cycle, clamped to [0.2, 5] periods.

    ``now_s``: this cycle (s); ``last_s``: the previous one (None after a reset: one
    period); ``period_s``: the control period (s)."""
    if last_s is None:
        return period_s
    return min(max(now_s - last_s, MIN_DT_PERIODS * period_s), MAX_DT_PERIODS * period_s)


@dataclass(frozen=True)
class Command:
    """Body twist to command: forward speed (m/s) and turn rate (rad/s, CCW positive)."""

    v: float
    omega: float


class Controller:
    """Base class of every controller: gains in ``params``, one :meth:`compute` per cycle.

    Subclasses set ``name``, ``PARAMS`` (name -> default), ``RANGES`` (name -> (lowest,
    highest): what the parameter may take, at start-up and live, in dynamic_reconfigure
    too), ``DOCS`` (name -> meaning and unit) and ``ROS_PREFIX`` (the ROS parameter of
    ``k`` is ``~<ROS_PREFIX>k``: two controllers may both have a ``kp``), and implement
    :meth:`compute`. Unknown or invalid parameters raise ``ValueError``.
    """

    name = 'base'
    PARAMS = {}
    RANGES = {}
    DOCS = {}
    ROS_PREFIX = ''

    def __init__(self, **params):
        self.params = dict(self.PARAMS)
        self.set_params(**params)
        self.reset()

    def set_params(self, **params):
        """Change some parameters (gains) live; the others keep their values.

        Each value must be a finite number (not a bool, nor a string); the whole new set is
        checked by :meth:`validate`, and nothing changes when a ``ValueError`` is raised.
        Unknown names raise ``ValueError`` naming the known ones.
        """
        unknown = set(params) - set(self.PARAMS)
        if unknown:
            raise ValueError(f'{self.name}: unknown parameter(s) {sorted(unknown)}; '
                             f'known: {sorted(self.PARAMS)}')
        new = dict(self.params)
        for k, v in params.items():
            # a number, not a boolean (true is not 1.0) nor a string ('0.3' is a typo)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f'{self.name}: parameter {k} must be a finite number, '
                                 f'got {v!r}')
            new[k] = float(v)
        self.validate(new)
        for k, v in new.items():
            lo, hi = self.RANGES.get(k, (-math.inf, math.inf))
            if not lo <= v <= hi:
                raise ValueError(f'{self.name}: {k} must be in [{lo:g}, {hi:g}], got {v:g}')
        self.params = new

    def validate(self, params):
        """Raise ValueError for an invalid parameter set (override)."""

    def reset(self):
        """Forget internal state (integrators, filters, the previous error).

        odometry_source calls it on every cycle that does not track (fix loss, stale fix,
        gate rejection, a failed service, stop_topic, end of track) and on a change of
        gains or controller, so that a resume starts from the current error alone."""

    def compute(self, inp):
        """ControlInput -> Command."""
        raise NotImplementedError


_REGISTRY = {}


def register(cls):
    """Class decorator: make a controller available to :func:`make_controller`."""
    _REGISTRY[cls.name] = cls
    return cls


def available_controllers():
    """The sorted names of the registered controllers (the built-in ones loaded first)."""
    _load_builtin()
    return sorted(_REGISTRY)


def controller_class(name):
    """The controller class registered as ``name``; ValueError naming the known ones."""
    _load_builtin()
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ValueError(f'unknown controller {name!r}; available: {sorted(_REGISTRY)}') from None


def make_controller(name, **params):
    """A controller by name (``smc``, ...) with its parameters."""
    return controller_class(name)(**params)


def _load_builtin():
    # Importing the modules registers their controllers.
    import importlib
    for mod in ('p2p_nav_core.control.smc', 'p2p_nav_core.control.fuzzy_pid',
                'p2p_nav_core.control.smc_integral', 'p2p_nav_core.control.pure_pursuit',
                'p2p_nav_core.control.stanley', 'p2p_nav_core.control.mpc'):
        try:
            importlib.import_module(mod)
        except ModuleNotFoundError as e:
            if e.name != mod:
                raise
