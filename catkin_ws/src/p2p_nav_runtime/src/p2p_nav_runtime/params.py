"""Reading and validating node parameters, the same way in every node.

ROS-free: :class:`Params` takes a getter ``get(name, default)`` (in a node,
``lambda n, d: rospy.get_param('~' + n, d)``) and refuses an invalid value with a
:class:`ParamError` whose message names the parameter, e.g.
``~rate_hz must be a finite number > 0, got 0``. Nodes catch it, log it as fatal and exit
non-zero. A default of :data:`REQUIRED` makes a parameter mandatory
(``~waypoint_file is required (no default)``).
"""
import math


class ParamError(ValueError):
    """An invalid parameter value; the message names the parameter."""


class _Required:
    def __repr__(self):
        return 'REQUIRED'


REQUIRED = _Required()
"""Default meaning "no default": an unset parameter is a :class:`ParamError`."""


def _is_number(value):
    return (not isinstance(value, bool) and isinstance(value, (int, float))
            and math.isfinite(value))


class Params:
    """Typed, validated access to a node's private parameters."""

    def __init__(self, get, prefix='~'):
        self._get = get
        self.prefix = prefix

    def _name(self, name):
        return f'{self.prefix}{name}'

    def raw(self, name, default=None):
        """The value as it is (or :data:`REQUIRED`'s error), unchecked."""
        value = self._get(name, default)
        if value is REQUIRED:
            raise ParamError(f'{self._name(name)} is required (no default)')
        return value

    def number(self, name, default, positive=False, nonnegative=False, lo=None, hi=None):
        """A finite float; optionally > 0, >= 0, or within [lo, hi]."""
        value = self.raw(name, default)
        conds = []
        if positive:
            conds.append('> 0')
        if nonnegative:
            conds.append('>= 0')
        if lo is not None and hi is not None:
            conds.append(f'in [{lo:g}, {hi:g}]')
        elif lo is not None:
            conds.append(f'>= {lo:g}')
        elif hi is not None:
            conds.append(f'<= {hi:g}')
        ok = _is_number(value)
        if ok:
            v = float(value)
            ok = ((not positive or v > 0) and (not nonnegative or v >= 0)
                  and (lo is None or v >= lo) and (hi is None or v <= hi))
        if not ok:
            cond = f' {" and ".join(conds)}' if conds else ''
            raise ParamError(f'{self._name(name)} must be a finite number{cond}, got {value!r}')
        return float(value)

    def timeout_longer_than_period(self, name, timeout_s, rate_name, period_s,
                                   what='control period'):
        """Refuse a timeout that is not longer than one period of the node's loop: a node
        that goes stale at the last tick before the deadline (age + period > timeout) would
        then never drive. Returns ``timeout_s``."""
        if not timeout_s > period_s:
            raise ParamError(f'{self._name(name)} ({timeout_s:g} s) must be longer than one '
                             f'{what} 1/{self._name(rate_name)} ({period_s:g} s)')
        return timeout_s

    def integer(self, name, default, lo=None, hi=None):
        """An int (not a bool) within [lo, hi]."""
        value = self.raw(name, default)
        ok = isinstance(value, int) and not isinstance(value, bool)
        if ok and lo is not None and value < lo:
            ok = False
        if ok and hi is not None and value > hi:
            ok = False
        if not ok:
            rng = f' in {lo}..{hi}' if lo is not None and hi is not None else (
                f' >= {lo}' if lo is not None else (f' <= {hi}' if hi is not None else ''))
            raise ParamError(f'{self._name(name)} must be an integer{rng}, got {value!r}')
        return value

    def string(self, name, default, allow_empty=False, choices=None, lower=False):
        """A string, stripped (and lower-cased if ``lower``); non-empty unless
        ``allow_empty``; one of ``choices`` if given."""
        value = self.raw(name, default)
        if not isinstance(value, str) or (not allow_empty and not value.strip()):
            kind = 'a string' if allow_empty else 'a non-empty string'
            raise ParamError(f'{self._name(name)} must be {kind}, got {value!r}')
        value = value.strip().lower() if lower else value.strip()
        if choices is not None and value not in choices:
            raise ParamError(f'{self._name(name)} must be one of {sorted(choices)}, '
                             f'got {value!r}')
        return value

    def boolean(self, name, default):
        value = self.raw(name, default)
        if not isinstance(value, bool):
            raise ParamError(f'{self._name(name)} must be true or false, got {value!r}')
        return value
