"""What the robot does on each GNSS fix type: a policy per type, debounced against flicker.

RTK fixed (a 1-2 cm fix) is what the controller is tuned for. RTK float is decimetres,
single and DGPS are metres: driving on those at full speed puts the robot off the line by
more than a swath. The operator chooses per fix type (odometry_source's ``~on_float``,
``~on_dgps``, ``~on_single``): ``stop`` (zero command), ``slow`` (speed capped at
``~float_speed_mps``, the same curvature) or ``continue``. No fix, dead reckoning and unknown
types always stop (no fix is already a fault upstream).

Debounce (``~fix_type_hold_s``): under trees the receiver drops from fixed to float for a
few tenths of a second every second or two (AgOpenGPS #952). Acting on every change would
make the robot stop and start, jerking on each. So a change to a *stricter* action (slow
after continue, stop after slow) acts at once, since the worse fix is already there, while
a change back to a laxer one waits until the laxer fix types have held, without a break,
for the hold time. A flicker therefore keeps the robot slow until the fix has been steady
for that long; it never stops and starts more than once per hold time.
"""
from dataclasses import dataclass

ACTIONS = ('continue', 'slow', 'stop')          # laxest first
#: The fix types (reach_rs_driver/GnssStatus): none single dgps rtk_fixed rtk_float
#: dead_reckoning other.
FIX_TYPES = ('none', 'single', 'dgps', 'rtk_fixed', 'rtk_float', 'dead_reckoning', 'other')
DEFAULT_ON_FLOAT = 'slow'
DEFAULT_ON_DGPS = 'stop'
DEFAULT_ON_SINGLE = 'stop'
DEFAULT_FLOAT_SPEED_MPS = 0.2       # above the DAC dead band (71.43 / 421.3 = 0.17 m/s)
DEFAULT_FIX_TYPE_HOLD_S = 2.0

# what sensor_msgs/NavSatFix alone shows (p2p_nav_core.estimation.measurements.fix_type),
# for a receiver without gnss_status. GBAS is RTK without a usable covariance: fixed or
# float cannot be told, so it counts as float (the robot stops when it is not sure, or
# slows: on_float)
NAVSAT_FIX_TYPES = {'none': 'none', 'single': 'single', 'SBAS': 'dgps',
                    'RTK fixed': 'rtk_fixed', 'RTK float': 'rtk_float', 'GBAS': 'rtk_float'}


@dataclass(frozen=True)
class Decision:
    """What to do now, for the current fix type.

    ``action`` (continue | slow | stop), the speed cap (m/s; inf when none) and the reason,
    for the operator ('' when continuing)."""

    action: str
    speed_limit_mps: float
    reason: str


def _check_action(name, value):
    if value not in ACTIONS:
        raise ValueError(f'{name} must be one of {ACTIONS}, got {value!r}')
    return value


class FixTypePolicy:
    """The action for the current fix type, with the debounce of the module docstring."""

    def __init__(self, on_float=DEFAULT_ON_FLOAT, on_dgps=DEFAULT_ON_DGPS,
                 on_single=DEFAULT_ON_SINGLE, float_speed_mps=DEFAULT_FLOAT_SPEED_MPS,
                 hold_s=DEFAULT_FIX_TYPE_HOLD_S):
        self.actions = {'rtk_fixed': 'continue',
                        'rtk_float': _check_action('on_float', on_float),
                        'dgps': _check_action('on_dgps', on_dgps),
                        'single': _check_action('on_single', on_single)}
        if not float_speed_mps > 0.0:
            raise ValueError(f'float_speed_mps must be > 0, got {float_speed_mps}')
        if not hold_s >= 0.0:
            raise ValueError(f'hold_s must be >= 0, got {hold_s}')
        self.float_speed_mps = float(float_speed_mps)
        self.hold_s = float(hold_s)
        self.reset()

    def reset(self):
        """Forget the history: the next update acts on its fix type at once."""
        self._action = None         # the action in force
        self._cause = ''            # the fix type that set it
        self._last_t = None         # the last update's time
        # per action: since when every fix type seen asked for that action or a laxer one
        self._since = dict.fromkeys(ACTIONS)

    def action_for(self, fix_type):
        """The configured action of one fix type (stop for none and unknown types)."""
        return self.actions.get(fix_type, 'stop')

    def stricter(self, type_a, type_b):
        """Of two fix types, the one whose action is stricter (``type_a`` on a tie)."""
        rank = ACTIONS.index
        return type_b if rank(self.action_for(type_b)) > rank(self.action_for(type_a)) \
            else type_a

    def update(self, t_s, fix_type):
        """The :class:`Decision` at ``t_s`` (s) for the fix type seen now.

        A laxer action takes over once the fix types have asked for it, or a laxer one,
        for ``hold_s`` without a break: after stop (single), a float at 0.6 s and RTK fixed
        from 1.0 s give slow at 2.6 s and continue at 3.0 s (hold 2 s)."""
        if self._last_t is not None and t_s < self._last_t:
            self.reset()                        # time went back: the history means nothing
        self._last_t = t_s
        wanted = self.action_for(fix_type)
        rank = ACTIONS.index(wanted)
        for i, a in enumerate(ACTIONS):
            if rank > i:
                self._since[a] = None
            elif self._since[a] is None:
                self._since[a] = t_s
        if self._action is None or rank >= ACTIONS.index(self._action):
            self._action, self._cause = wanted, fix_type        # stricter, or the same
        else:
            for a in ACTIONS[:ACTIONS.index(self._action)]:      # the laxest first
                since = self._since[a]
                if since is not None and t_s - since >= self.hold_s:
                    self._action, self._cause = a, fix_type
                    break
        return self._decision(fix_type)

    def _decision(self, now_type):
        a = self._action
        limit = self.float_speed_mps if a == 'slow' else 0.0 if a == 'stop' else float('inf')
        if a == 'continue':
            return Decision(a, limit, '')
        held = '' if now_type == self._cause else \
            f' (now {now_type}, held {self.hold_s:g} s against flicker)'
        what = f'{limit:g} m/s' if a == 'slow' else 'stopped'
        return Decision(a, limit, f'fix type {self._cause}: {what} by the fix-type policy{held}')
