"""rviz_track's view: the whole track centred and in view, the follow view kept (no ROS)."""
import os

import pytest
import yaml

from p2p_nav_testing.script_module import load_script

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, '..', 'scripts', 'rviz_track')


def _module():
    return load_script(SCRIPT)


def test_fit_view_centres_and_scales_to_the_tighter_side():
    mod = _module()
    # a 20 m x 5 m box in a 980 x 700 px view with a 1.15 margin: 980 / 23 = 42.6 px/m
    # (the width binds; the height would allow 700 / 5.75 = 121.7)
    x, y, scale = mod.fit_view([(0, 0), (20, 5), (10, 2)], 980, 700)
    assert (x, y) == (10.0, 2.5)
    assert scale == pytest.approx(980 / 23.0)
    # a straight east-west line: its 1 m minimum height does not bind
    assert mod.fit_view([(0, 0), (17, 0)], 980, 700)[2] == pytest.approx(980 / (17 * 1.15))
    with pytest.raises(ValueError):
        mod.fit_view([], 980, 700)


def test_track_config_keeps_the_follow_view_as_saved():
    mod = _module()
    with open(mod.DEFAULT_CONFIG) as f:
        config = yaml.safe_load(f)
    own = dict(config['Visualization Manager']['Views']['Current'])
    out = mod.track_config(config, [(0, 0), (16.96, 0.2)])
    views = out['Visualization Manager']['Views']
    assert views['Current']['Target Frame'] == 'map'
    assert views['Current']['X'] == pytest.approx(8.48)
    width = config['Window Geometry']['Width'] - mod.LEFT_DOCK_PX
    assert views['Current']['Scale'] == pytest.approx(width / (16.96 * 1.15), abs=1e-3)
    assert views['Saved'] == [dict(own, Name='follow the robot')]
    assert own['Target Frame'] == 'base_link'
