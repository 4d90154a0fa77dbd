"""point_creator.config: start_at, line_offset_m, the authors' tracker options (no ROS master)."""
import pytest

from p2p_nav_runtime.params import ParamError, Params
from point_creator.config import LIVE, MAX_LINE_OFFSET_M, read_config


def cfg(**params):
    params.setdefault('waypoint_file', 'track.csv')
    return read_config(Params(lambda name, default: params.get(name, default)))


def test_start_at_and_line_offset_defaults_and_values():
    c = cfg()
    assert c.start_at == 'first' and c.line_offset_m == 0.0
    c = cfg(start_at='Nearest', line_offset_m=-0.25)
    assert c.start_at == 'nearest' and c.line_offset_m == -0.25
    # the live bound is the start-up bound: +-2 m
    assert LIVE['line_offset_m'][2:4] == (-MAX_LINE_OFFSET_M, MAX_LINE_OFFSET_M) == (-2.0, 2.0)
    assert cfg(line_offset_m=2.0).line_offset_m == 2.0


def test_the_authors_tracker_options_default_to_todays():
    c = cfg()
    assert c.max_advance_per_call == 0 and c.authors_axes is False
    c = cfg(max_advance_per_call=1, authors_axes=True)
    assert c.max_advance_per_call == 1 and c.authors_axes is True


@pytest.mark.parametrize('params, name', [
    ({'max_advance_per_call': -1}, '~max_advance_per_call'),
    ({'max_advance_per_call': 1.5}, '~max_advance_per_call'),
    ({'authors_axes': 'yes'}, '~authors_axes'),
    ({'start_at': 'middle'}, '~start_at'),
    ({'start_at': 3}, '~start_at'),
    ({'line_offset_m': 2.5}, '~line_offset_m'),
    ({'line_offset_m': float('nan')}, '~line_offset_m'),
    ({'line_offset_m': 'left'}, '~line_offset_m'),
])
def test_bad_values_are_refused_by_name(params, name):
    with pytest.raises(ParamError, match=name):
        cfg(**params)
