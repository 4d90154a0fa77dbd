"""Every controller's reset(): after it, the controller answers exactly as a fresh one.

The control-loop issue measured, after a stop and a resume with theta_e = 0.5 rad: pid
26.5 rad/s and fuzzy_pid 16.2 rad/s when the state of before the stop was kept (its
previous error and integral), 1.5 and 1.0 rad/s with a reset. Here the state is built by a
drive with the heading error swinging and then held near -0.4 rad; the resume is at 0.5.
"""
import math

import pytest

from p2p_nav_core.control import ControlInput, available_controllers, make_controller

#: the shipped controllers (other test modules register private ones named '_...')
BUILTIN = [n for n in available_controllers() if not n.startswith('_')]

RESUME = ControlInput(x_e=0.5, y_e=0.05, theta_e=0.5, omega=0.0, v=0.0, dt=0.05)


def drive(ctrl, n=200):
    for k in range(n):
        e = -0.4 + 0.1 * math.sin(0.2 * k)
        ctrl.compute(ControlInput(x_e=0.5, y_e=-0.2, theta_e=e, omega=0.1, v=0.3, dt=0.05))


@pytest.mark.parametrize('name', BUILTIN)
def test_reset_makes_a_controller_answer_as_a_fresh_one(name):
    fresh = make_controller(name).compute(RESUME)
    used = make_controller(name)
    drive(used)
    used.reset()
    assert used.compute(RESUME) == fresh


@pytest.mark.parametrize('name, fresh_omega', [('pid', 1.5), ('fuzzy_pid', 1.0)])
def test_without_reset_the_old_state_drives_the_resume(name, fresh_omega):
    # the figures: the fresh command is the proportional term alone (Kp * 0.5)
    fresh = make_controller(name).compute(RESUME).omega
    assert fresh == pytest.approx(fresh_omega, abs=0.05)
    kept = make_controller(name)
    drive(kept)
    stale = kept.compute(RESUME).omega
    # the derivative of the jump from -0.4 to 0.5 rad in one 0.05 s cycle, and the integral
    assert abs(stale) > 5 * abs(fresh), (fresh, stale)


def test_smc_has_no_state():
    a, b = make_controller('smc'), make_controller('smc')
    drive(a)
    assert a.compute(RESUME) == b.compute(RESUME)


@pytest.mark.parametrize('bad', [True, False, '0.3', None, float('nan'), float('inf')])
def test_gains_must_be_finite_numbers(bad):
    ctrl = make_controller('smc')
    with pytest.raises(ValueError, match='must be a finite number'):
        ctrl.set_params(k1=bad)
    assert ctrl.params['k1'] == 0.2                      # unchanged


@pytest.mark.parametrize('name', BUILTIN)
def test_every_parameter_has_a_range_a_doc_and_a_default_inside(name):
    cls = type(make_controller(name))
    assert set(cls.RANGES) == set(cls.PARAMS) == set(cls.DOCS)
    for k, default in cls.PARAMS.items():
        lo, hi = cls.RANGES[k]
        assert lo <= default <= hi, (k, default, lo, hi)
        assert '[' in cls.DOCS[k], f'{name}.{k}: the doc names no unit'
    names = [cls.ROS_PREFIX + k for k in cls.PARAMS]
    assert len(set(names)) == len(names)


@pytest.mark.parametrize('name', BUILTIN)
def test_out_of_range_is_refused_and_nothing_changes(name):
    ctrl = make_controller(name)
    k, (lo, hi) = next(iter(type(ctrl).RANGES.items()))
    before = dict(ctrl.params)
    for bad in (lo - 1.0, hi + 1.0):
        with pytest.raises(ValueError, match=f'{k}'):
            ctrl.set_params(**{k: bad})
    assert ctrl.params == before


def test_ros_names_do_not_collide_across_controllers():
    seen = {}
    for name in available_controllers():
        cls = type(make_controller(name))
        for k in cls.PARAMS:
            ros = cls.ROS_PREFIX + k
            assert ros not in seen, f'~{ros} is both {seen.get(ros)} and {name}'
            seen[ros] = name
