"""Unit tests of ntrip_client.config: bad values are refused, naming the parameter."""
import pytest

from ntrip_client.config import read_config
from p2p_nav_runtime.params import ParamError, Params


def config(**given):
    return read_config(Params(lambda name, default: given.get(name, default)))


def test_defaults_are_valid():
    cfg = config()
    assert (cfg.ntrip_version, cfg.output, cfg.send_gga) == (2, 'serial', False)


@pytest.mark.parametrize('given, named', [
    ({'ntrip_version': 3}, '~ntrip_version'),
    ({'mountpoint': 'A B'}, '~mountpoint'),
    ({'mountpoint': '/MOUNT'}, '~mountpoint'),
    ({'output': 'udp'}, '~output'),
    ({'output': 'serial', 'output_serial_port': ''}, '~output_serial_port'),
    ({'output': 'tcp', 'output_host': ''}, '~output_host'),
    ({'gga_interval_s': 0.0}, '~gga_interval_s'),
    ({'send_gga': 'yes'}, '~send_gga'),
    ({'port': 0}, '~port'),
])
def test_bad_values_name_the_parameter(given, named):
    with pytest.raises(ParamError, match=named):
        config(**given)
