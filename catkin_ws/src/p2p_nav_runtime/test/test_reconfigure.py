"""StrictServer's checks, without a ROS master: the range check of a live change and the
type and range check of the start-up values.

The config type is a stand-in with the fields dynamic_reconfigure's generated
``<Name>Config`` modules have (``min``, ``max``, ``config_description`` with nested
groups); the start-up read goes through a patched ``rospy.get_param``.
"""
import math

import pytest
import rospy

from p2p_nav_runtime.params import ParamError
from p2p_nav_runtime.reconfigure import StrictServer, out_of_range, type_problem


class FakeConfig:
    """Two groups as dynamic_reconfigure nests them: gains (double, int) and a flag."""

    min = {'k2': 0.0, 'arrlength': 1, 'fast': False, 'name': ''}
    max = {'k2': 5.0, 'arrlength': 50, 'fast': True, 'name': ''}
    config_description = {
        'name': 'Default', 'parameters': [{'name': 'k2', 'type': 'double'}],
        'groups': {'track': {'name': 'track',
                             'parameters': [{'name': 'arrlength', 'type': 'int'},
                                            {'name': 'fast', 'type': 'bool'},
                                            {'name': 'name', 'type': 'str'}],
                             'groups': {}}}}


@pytest.mark.parametrize('changes, expected', [
    ({'k2': 0.0, 'arrlength': 50}, []),                          # the bounds are inside
    ({'k2': 5.0001}, ['k2 5.0001 is outside [0.0, 5.0]']),
    ({'k2': -1}, ['k2 -1 is outside [0.0, 5.0]']),
    ({'k2': math.nan}, ['k2 nan is outside [0.0, 5.0]']),       # NaN compares false
    ({'k2': math.inf, 'arrlength': 0}, ['k2 inf is outside [0.0, 5.0]',
                                        'arrlength 0 is outside [1, 50]']),
    ({'name': 'anything', 'groups': {'x': 1}}, []),               # strings, the group tree
    ({'unknown': 99}, []),                                        # not a parameter of it
])
def test_out_of_range(changes, expected):
    assert out_of_range(FakeConfig, changes) == expected


@pytest.mark.parametrize('kind, value, ok', [
    ('double', 0.3, True), ('double', 2, True), ('double', True, False),
    ('double', '0.3', False), ('double', math.nan, False), ('double', -math.inf, False),
    ('int', 7, True), ('int', 7.0, True), ('int', 7.5, False), ('int', False, False),
    ('bool', True, True), ('bool', 1, False), ('str', 'a', True), ('str', 3, False),
])
def test_type_problem(kind, value, ok):
    assert (type_problem(kind, value) is None) == ok


def _start_up(monkeypatch, values):
    """StrictServer's start-up read of ``values`` (the parameter server's), without the rest
    of __init__ (publishers and the service need a master)."""
    server = StrictServer.__new__(StrictServer)
    server.type = FakeConfig
    server.ns = '~'
    server.config = {'k2': 1.0, 'arrlength': 10, 'fast': False, 'name': ''}

    def get_param(name):
        key = name[len('~'):]
        if key not in values:
            raise KeyError(name)
        return values[key]
    monkeypatch.setattr(rospy, 'get_param', get_param)
    server._copy_from_parameter_server()
    return server.config


def test_start_up_values_in_range_are_taken(monkeypatch):
    config = _start_up(monkeypatch, {'k2': 0.4, 'arrlength': 12, 'fast': True})
    assert config == {'k2': 0.4, 'arrlength': 12, 'fast': True, 'name': ''}


@pytest.mark.parametrize('values, message', [
    ({'k2': 100.0}, '~k2 must lie in [0.0, 5.0], got 100.0'),    # clamped to 5 before
    ({'arrlength': 0}, '~arrlength must lie in [1, 50], got 0'),
    ({'k2': True}, '~k2 must be a number, got True'),
    ({'k2': 'fast'}, "~k2 must be a number, got 'fast'"),
    ({'arrlength': 2.5}, '~arrlength must be an integer, got 2.5'),
    ({'fast': 1}, '~fast must be true or false, got 1'),
    ({'k2': math.nan}, '~k2 must be a finite number, got nan'),
])
def test_start_up_value_refused_naming_it(monkeypatch, values, message):
    with pytest.raises(ParamError) as e:
        _start_up(monkeypatch, values)
    assert str(e.value).startswith(message)
