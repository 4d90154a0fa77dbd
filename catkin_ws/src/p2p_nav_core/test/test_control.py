"""The controller interface: registry, parameters, angle wrapping; the closed loop on a line."""
import math

import pytest

from p2p_nav_core.control import Command, Controller, make_controller, register
from p2p_nav_core.geo.angles import wrap_angle


@pytest.mark.parametrize('a, w', [(0.0, 0.0), (math.pi, math.pi), (-math.pi, math.pi),
                                  (3 * math.pi / 2, -math.pi / 2), (-3 * math.pi, math.pi),
                                  (2 * math.pi, 0.0), (7.0, 7.0 - 2 * math.pi)])
def test_wrap_angle_half_open_interval(a, w):
    assert wrap_angle(a) == pytest.approx(w)
    assert -math.pi < wrap_angle(a) <= math.pi


@register
class _Proportional(Controller):
    name = '_test_p'
    PARAMS = {'kp': 1.0, 'v': 0.5}

    def validate(self, params):
        if params['kp'] < 0:
            raise ValueError('kp must be >= 0')

    def compute(self, inp):
        return Command(self.params['v'], self.params['kp'] * inp.theta_e)


def test_registry_and_live_parameters():
    from p2p_nav_core.control import ControlInput
    c = make_controller('_test_p', kp=2.0)
    assert c.compute(ControlInput(0, 0, 0.1)).omega == pytest.approx(0.2)
    c.set_params(kp=3.0)
    assert c.compute(ControlInput(0, 0, 0.1)).omega == pytest.approx(0.3)
    with pytest.raises(ValueError, match='unknown parameter'):
        c.set_params(kd=1.0)
    with pytest.raises(ValueError, match='kp must be'):
        c.set_params(kp=-1)
    assert c.params['kp'] == 3.0                     # a refused change changes nothing
    with pytest.raises(ValueError, match='finite'):
        c.set_params(kp=float('inf'))
    with pytest.raises(ValueError, match='unknown controller'):
        make_controller('nope')


@pytest.mark.parametrize('with_path', [True, False])
@pytest.mark.parametrize('name, params', [
    ('pure_pursuit', {'lookahead_m': 0.6}),     # test_pure_pursuit.py's HAND
    ('stanley', {'wheelbase_m': 0.5}),          # test_stanley.py's HAND
], ids=['pure_pursuit', 'stanley'])
def test_closed_loop_converges_on_a_straight_line(line_loop, name, params, with_path):
    # 0.3 m right of the line heading 10 deg further right, 16 m: measured 0.0 mm at the end
    run = line_loop(make_controller(name, **params), with_path=with_path)
    assert run.station_m[-1] > 15.0
    assert abs(run.cross_track_m[-1]) < 0.02
    assert run.final_offset_m(4.0) < 0.002
    assert max(abs(run.cross_track_m)) < 0.32            # no overshoot beyond the start
