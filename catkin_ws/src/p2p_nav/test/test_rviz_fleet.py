"""rviz_fleet's config: one display group per robot, absolute topics, one grid (no ROS)."""
import os

import yaml

from p2p_nav_testing.script_module import load_script

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, '..', 'scripts', 'rviz_fleet')
TRACKS = os.path.join(HERE, 'tracks')


def _module():
    return load_script(SCRIPT)


def _topics(displays):
    return [d.get('Topic') or d.get('Marker Topic') for d in displays]


def test_fleet_config_groups_every_robot():
    mod = _module()
    with open(mod.DEFAULT_CONFIG) as f:
        config = yaml.safe_load(f)
    own = [d for d in config['Visualization Manager']['Displays']
           if 'Topic' in d or 'Marker Topic' in d]
    out = mod.fleet_config(config, ['robot1', 'robot2', 'robot3'])
    displays = out['Visualization Manager']['Displays']
    assert [d['Class'] for d in displays] == ['rviz/Grid'] + ['rviz/Group'] * 3
    for k, group in enumerate(displays[1:], start=1):
        assert group['Name'] == f'robot{k}'
        assert _topics(group['Displays']) == [f'/robot{k}/{t}' for t in _topics(own)]
    assert '/robot2/reference_path' in _topics(displays[2]['Displays'])
    assert out['Visualization Manager']['Views']['Current']['Target Frame'] == 'robot1/base_link'


def test_main_writes_a_view_of_every_track(tmp_path):
    mod = _module()
    line = open(os.path.join(TRACKS, 'line_6m.csv')).read()
    for k in (1, 2):
        (tmp_path / f'robot{k}.csv').write_text(line)
    out = tmp_path / 'fleet.rviz'
    assert mod.main(['--n', '2', '--track-dir', str(tmp_path), '--output', str(out)]) == 0
    with open(out) as f:
        config = yaml.safe_load(f)
    views = config['Visualization Manager']['Views']
    assert views['Current']['Target Frame'] == 'map'        # the whole fleet in view
    assert views['Saved'][0]['Name'] == 'follow robot1'
    assert views['Saved'][0]['Target Frame'] == 'robot1/base_link'
    assert len(config['Visualization Manager']['Displays']) == 3
