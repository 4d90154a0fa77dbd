"""Live parameters with dynamic_reconfigure, where a value out of its range is refused.

dynamic_reconfigure's own server clamps a value outside a parameter's [min, max] to the
nearest bound and calls the node with it: ``dynparam set /odometry_source k2 -1`` would set
k2 to 0 without a word. A robot tuned in the field must not take a typo for a gain, so
:class:`StrictServer` refuses the whole change instead, keeps the configuration it had
(which ``parameter_updates`` then shows again) and logs a warning naming the parameter and
its range. The ranges come from the same place as the start-up validation (each node's
``config`` module, the controllers' ``RANGES``), so both refuse the same values.

What the server cannot see: the dynparam client casts a value to the parameter's type
before it is sent, so ``dynparam set ... k2 true`` arrives as 1.0.
"""
from dynamic_reconfigure.server import Server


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
        if not lo <= value <= hi:
            problems.append(f'{name} {value!r} is outside [{lo}, {hi}]')
    return problems


class StrictServer(Server):
    """A dynamic_reconfigure server that refuses a change with a value out of range.

    ``config_type``: the generated ``<Name>Config`` module; ``callback(config, level)``:
    the node's, which returns the configuration it accepts (the old one to refuse a
    change); ``ros``: rospy, for the warning.
    """

    def __init__(self, config_type, callback, ros):
        self._ros = ros
        super().__init__(config_type, callback)

    def update_configuration(self, changes):
        """Apply ``changes`` ({name: value}) unless one is out of range; the configuration
        in force afterwards."""
        problems = out_of_range(self.type, changes)
        if problems:
            self._ros.logwarn(f'{self._ros.get_name()}: dynamic_reconfigure change refused, '
                              f'keeping the configuration: {"; ".join(problems)}')
            return self.config
        return super().update_configuration(changes)
