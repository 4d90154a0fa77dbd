"""Live parameters with dynamic_reconfigure, where a value out of its range is refused.

dynamic_reconfigure's own server clamps a value outside a parameter's [min, max] to the
nearest bound and calls the node with it: ``dynparam set /odometry_source k2 -1`` would set
k2 to 0 without a word. A robot tuned in the field must not take a typo for a gain, so
:class:`StrictServer` refuses the whole change instead, keeps the configuration it had
(which ``parameter_updates`` then shows again) and logs a warning naming the parameter and
its range. The ranges come from the same place as the start-up validation (each node's
``config`` module, the controllers' ``RANGES``), so both refuse the same values.

At start-up the server reads every parameter of the .cfg from the parameter server and
would clamp it too, also those the node itself does not read (``pid_kp: 100`` while the
controller is smc): :class:`StrictServer` checks each value's type and range first and
raises :class:`~p2p_nav_runtime.params.ParamError` naming it, so the node exits with the
bad-input code like any other bad parameter.

What the server cannot see: the dynparam client casts a value to the parameter's type
before it is sent, so ``dynparam set ... k2 true`` arrives as 1.0.
"""
import math

from dynamic_reconfigure.encoding import encode_config, extract_params
from dynamic_reconfigure.server import Server

from p2p_nav_runtime.params import ParamError


def out_of_range(config_type, changes):
    """The problems (strings) of ``changes`` ({name: value}) against ``config_type``'s
    bounds; empty when every number lies within [min, max]."""
    problems = []
    for name, value in changes.items():
        if name == 'groups' or name not in config_type.min:
            continue
        lo, hi = config_type.min[name], config_type.max[name]
        if isinstance(value, str) or isinstance(lo, str) or isinstance(hi, str):
            continue                    # strings: the node's callback checks them
        if not lo <= value <= hi:       # NaN fails both comparisons: refused too
            problems.append(f'{name} {value!r} is outside [{lo}, {hi}]')
    return problems


def type_problem(kind, value):
    """Why ``value`` cannot be a .cfg parameter of type ``kind`` ('int', 'double', 'bool',
    'str'), or None when it can. A bool is not a number here (YAML ``true`` for a gain is
    a slip), an int parameter wants an integral value, a double a finite one."""
    if kind == 'bool':
        return None if isinstance(value, bool) else 'must be true or false'
    if kind == 'str':
        return None if isinstance(value, str) else 'must be a string'
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return 'must be a number'
    if kind == 'int' and not (isinstance(value, int) or float(value).is_integer()):
        return 'must be an integer'
    if kind == 'double' and not math.isfinite(value):
        return 'must be a finite number'
    return None


class StrictServer(Server):
    """A dynamic_reconfigure server that refuses a change with a value out of range.

    ``config_type``: the generated ``<Name>Config`` module; ``callback(config, level)``:
    the node's, which returns the configuration it accepts (the old one to refuse a
    change); ``ros``: rospy, for the warning.
    """

    def __init__(self, config_type, callback, ros):
        self._ros = ros
        super().__init__(config_type, callback)

    def _copy_from_parameter_server(self):
        """Read the start-up values as the base class does, then refuse (ParamError) a value
        of the wrong type or out of range instead of letting ``__init__`` clamp it."""
        super()._copy_from_parameter_server()
        for param in extract_params(self.type.config_description):
            name = param['name']
            value = self.config[name]
            problem = type_problem(param['type'], value)
            if problem is None and out_of_range(self.type, {name: value}):
                problem = f'must lie in [{self.type.min[name]}, {self.type.max[name]}]'
            if problem is not None:
                raise ParamError(f'{self.ns}{name} {problem}, got {value!r} (the range of '
                                 f'the live parameter, in the node\'s .cfg)')

    def update_configuration(self, changes):
        """Apply ``changes`` ({name: value}) unless one is out of range; the configuration
        in force afterwards."""
        problems = out_of_range(self.type, changes)
        if problems:
            self._ros.logwarn(f'{self._ros.get_name()}: dynamic_reconfigure change refused, '
                              f'keeping the configuration: {"; ".join(problems)}')
            with self.mutex:
                # dynparam's client shows what parameter_updates says: the old values again
                self.update_topic.publish(encode_config(self.config))
                return self.config
        return super().update_configuration(changes)
