"""Parameter validation shared by every node."""
import pytest

from p2p_nav_runtime.params import REQUIRED, ParamError, Params


def _params(**values):
    return Params(lambda name, default: values.get(name, default))


def test_defaults_and_values():
    p = _params(rate_hz=10, name=' x ')
    assert p.number('rate_hz', 20.0, positive=True) == 10.0
    assert p.number('missing', 2.5) == 2.5
    assert p.integer('port', 9001, 1, 65535) == 9001
    assert p.string('name', 'y') == 'x'
    assert p.boolean('dry_run', False) is False


@pytest.mark.parametrize('kw, value, words', [
    (dict(positive=True), 0, '~v must be a finite number > 0, got 0'),
    (dict(positive=True), float('nan'), 'finite number > 0'),
    (dict(), True, 'finite number, got True'),            # a bool is not a number
    (dict(), '1e-6', "got '1e-6'"),                       # an unquoted launch value
    (dict(nonnegative=True), -1.0, '>= 0'),
    (dict(lo=0.0, hi=1.0), 1.5, 'in [0, 1]'),
])
def test_numbers_refused_naming_the_parameter(kw, value, words):
    with pytest.raises(ParamError, match=words.replace('[', r'\[').replace(']', r'\]')):
        _params(v=value).number('v', 1.0, **kw)


def test_integers_strings_booleans_refused():
    with pytest.raises(ParamError, match=r'~port must be an integer in 1..65535, got 0'):
        _params(port=0).integer('port', 9001, 1, 65535)
    with pytest.raises(ParamError, match='integer'):
        _params(n=2.0).integer('n', 1)
    with pytest.raises(ParamError, match='integer'):
        _params(n=True).integer('n', 1)
    with pytest.raises(ParamError, match='non-empty string'):
        _params(s='  ').string('s', 'x')
    assert _params(s='').string('s', 'x', allow_empty=True) == ''
    with pytest.raises(ParamError, match=r"one of \['x', 'y', 'z'\]"):
        _params(axis='w').string('axis', 'z', choices=('x', 'y', 'z'))
    with pytest.raises(ParamError, match='true or false'):
        _params(b='yes').boolean('b', False)


def test_required_parameter_without_default():
    # unset: refused by name whatever the type asked for; set: read as usual
    for read in (lambda p: p.string('waypoint_file', REQUIRED),
                 lambda p: p.number('waypoint_file', REQUIRED),
                 lambda p: p.raw('waypoint_file', REQUIRED)):
        with pytest.raises(ParamError, match=r'~waypoint_file is required'):
            read(_params())
    assert _params(waypoint_file=' /a.csv ').string('waypoint_file', REQUIRED) == '/a.csv'
    assert _params(n=3).integer('n', REQUIRED) == 3


def test_string_lower_before_choices():
    assert _params(axis=' Y ').string('axis', 'z', choices=('x', 'y', 'z'), lower=True) == 'y'
    with pytest.raises(ParamError, match="one of"):
        _params(axis='Y').string('axis', 'z', choices=('x', 'y', 'z'))     # case kept


def test_timeout_must_be_longer_than_one_period():
    p = Params(lambda n, d: d)
    assert p.timeout_longer_than_period('cmd_timeout_s', 0.5, 'rate_hz', 0.05) == 0.5
    # equal to one period: stale at every tick (age + period > timeout), never drives
    with pytest.raises(ParamError, match=r'~cmd_timeout_s \(0\.05 s\) must be longer than one '
                                         r'control period 1/~rate_hz \(0\.05 s\)'):
        p.timeout_longer_than_period('cmd_timeout_s', 0.05, 'rate_hz', 0.05)
    with pytest.raises(ParamError, match='one watchdog period'):
        p.timeout_longer_than_period('timeout_s', 0.01, 'rate_hz', 0.02, what='watchdog period')
