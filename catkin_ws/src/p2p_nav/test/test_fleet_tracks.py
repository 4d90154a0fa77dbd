"""fleet_tracks writes every robot's track and the shared datum (no ROS)."""
import math
import os

import numpy as np
import pytest
import yaml

from p2p_nav_core.geo.geodesy import LocalFrame
from p2p_nav_core.geo.waypoints import load_waypoints
from p2p_nav_testing.script_module import load_script

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, '..', 'scripts', 'fleet_tracks')
LINE = os.path.join(HERE, 'tracks', 'line_6m.csv')


def _module():
    return load_script(SCRIPT)


def test_parallel_copies_and_datum(tmp_path, capsys):
    mod = _module()
    out = tmp_path / 'fleet'
    assert mod.main(['--n', '3', '--out-dir', str(out), '--spacing-m', '2', LINE]) == 0
    assert capsys.readouterr().out == f'{out}\n'      # the <param command> value
    assert sorted(os.listdir(out)) == ['datum.yaml', 'robot1.csv', 'robot2.csv', 'robot3.csv']
    base = load_waypoints(LINE)
    frame = LocalFrame(*base.first)
    starts = [frame.to_local(*load_waypoints(out / f'robot{k}.csv').first) for k in (1, 2, 3)]
    for k, (x, y) in enumerate(starts):
        assert math.hypot(x, y) == pytest.approx(2.0 * k, abs=1e-3)
    with open(out / 'datum.yaml') as f:
        datum = yaml.safe_load(f)
    assert datum['robot3']['point_creator'] == {'datum_lat': pytest.approx(base.first[0]),
                                                'datum_lon': pytest.approx(base.first[1])}
    assert sorted(datum) == ['robot1', 'robot2', 'robot3']


def test_track_list(tmp_path):
    mod = _module()
    a = tmp_path / 'a.csv'
    a.write_text(open(LINE).read())
    out = tmp_path / 'fleet'
    assert mod.main(['--n', '2', '--out-dir', str(out), '--tracks', f'{a}, {LINE}']) == 0
    np.testing.assert_array_equal(load_waypoints(out / 'robot2.csv').latlon,
                                  load_waypoints(LINE).latlon)


def test_refuses_too_short_a_list_and_a_bad_file(tmp_path, capsys):
    mod = _module()
    out = str(tmp_path / 'fleet')
    assert mod.main(['--n', '3', '--out-dir', out, '--tracks', LINE]) == 2
    assert '1 files for 3 robots' in capsys.readouterr().err
    bad = tmp_path / 'bad.csv'
    bad.write_text('not a track\n')
    assert mod.main(['--n', '1', '--out-dir', out, str(bad)]) == 2
    assert 'bad.csv' in capsys.readouterr().err


def test_prunes_only_old_fleet_directories(tmp_path):
    mod = _module()
    root = tmp_path / 'p2p_fleet'
    old, new, other = root / 'tracks_old', root / 'tracks_new', root / 'keep_me'
    for d in (old, new, other):
        d.mkdir(parents=True)
    day = mod.PRUNE_AFTER_S
    os.utime(old, (0, 1000.0))
    os.utime(other, (0, 1000.0))
    os.utime(new, (0, 1000.0 + day))
    assert mod.prune_old(str(new), now_s=1000.0 + day + 10) == [str(old)]
    assert sorted(os.listdir(root)) == ['keep_me', 'tracks_new']
    # elsewhere (a parent not named p2p_fleet) nothing is touched
    elsewhere = tmp_path / 'tmp' / 'tracks_x'
    elsewhere.mkdir(parents=True)
    os.utime(elsewhere, (0, 0.0))
    assert mod.prune_old(str(tmp_path / 'tmp' / 'tracks_y'), now_s=1e9) == []
    assert elsewhere.exists()
