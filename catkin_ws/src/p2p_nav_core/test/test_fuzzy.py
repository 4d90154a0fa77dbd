"""Mamdani inference on the authors' .fis files, checked with pencil-level arithmetic."""
import filecmp
import math

import numpy as np
import pytest

from p2p_nav_core.control import ControlInput, make_controller
from p2p_nav_core.control.fuzzy import (FisError, builtin_fis_path, load_fis, parse_fis, trapmf,
                                        trimf)
from p2p_nav_core.control.fuzzy_pid import FuzzyPidController, PidController


@pytest.fixture(scope='module')
def omega_fis():
    return load_fis(builtin_fis_path('fuzzypidomega.fis'))


@pytest.fixture(scope='module')
def speed_fis():
    return load_fis(builtin_fis_path('fuzzypidspeed.fis'))


@pytest.mark.parametrize('name', ['fuzzypidomega.fis', 'fuzzypidspeed.fis'])
def test_shipped_systems_are_the_authors_files(field_data, name):
    assert filecmp.cmp(builtin_fis_path(name), field_data / 'fuzzy' / name, shallow=False)


def test_structure_as_the_files_define_it(omega_fis, speed_fis):
    assert [v.name for v in omega_fis.inputs] == ['afstandserror', 'hoekerror']
    assert [v.name for v in omega_fis.outputs] == ['dKp', 'dKi', 'dKd']
    assert omega_fis.outputs[0].range == (-2.0, 4.0)
    assert len(omega_fis.rules) == 9 and len(speed_fis.rules) == 9
    assert omega_fis.inputs[1].mfs[2].shape == 'trapmf'
    assert speed_fis.outputs[0].range == (0.0, 1.2)


def test_membership_shapes():
    x = np.array([-1.0, 0.0, 0.2, 0.4, 0.5])
    assert trimf(x, 0.0, 0.4, 0.8).tolist() == pytest.approx([0, 0, 0.5, 1, 0.75])
    assert trapmf(x, 0.0, 0.2, 0.4, 0.6).tolist() == pytest.approx([0, 0, 1, 1, 0.5])
    assert trimf(np.array([0.0]), -0.4167, 0.0, 0.4)[0] == 1.0


def test_on_the_line_heading_right(omega_fis, speed_fis):
    # d_e = 0, |theta_e| = 0: only rule 1 (S, ZO) fires, strength 1 -> dKp ZO, dKi P, dKd N.
    assert omega_fis.firing_strengths(0.0, 0.0) == [1, 0, 0, 0, 0, 0, 0, 0, 0]
    dkp, dki, dkd = omega_fis.evaluate(0.0, 0.0)
    # ZO = trimf(-0.5, 1, 2.5), symmetric and inside [-2, 4]: centroid 1.
    assert dkp == pytest.approx(1.0, abs=1e-9)
    # P = trapmf(0.15, 0.6, 1.5, 1.8) cut at the range end 0.9: ramp 0.15..0.6 (area 0.225,
    # centroid 0.45) + flat 0.6..0.9 (area 0.3, centroid 0.75) -> 0.32625/0.525 = 0.6214.
    # MATLAB samples the range at 101 points; a discrete centroid differs from the exact one
    # by less than half a grid step (here 0.018, 0.06 and 0.012).
    assert dki == pytest.approx(0.6214, abs=0.009)
    # N = trapmf(-6, -5, -2, -0.5) cut at -3: flat -3..-2 (area 1, centroid -2.5) + ramp
    # -2..-0.5 (area 0.75, centroid -1.5) -> -3.625/1.75 = -2.0714.
    assert dkd == pytest.approx(-2.0714, abs=0.03)
    # Speed: (ZO, S) -> VF = trapmf(0.6, 0.8, 2, 3) cut at 1.2: ramp area 0.1 (centroid
    # 0.7333) + flat area 0.4 (centroid 1.0) -> 0.47333/0.5 = 0.9467 m/s.
    assert speed_fis.evaluate(0.0, 0.0)[0] == pytest.approx(0.9467, abs=0.006)


def test_partial_memberships(omega_fis, speed_fis):
    # d_e = 0.25: S = (0.4-0.25)/0.4 = 0.375, M = (0.25-0.1)/0.3 = 0.5; theta 0: ZO = 1.
    w = omega_fis.firing_strengths(0.25, 0.0)
    assert w[0] == pytest.approx(0.375) and w[3] == pytest.approx(0.5)
    assert sum(w) == pytest.approx(0.875)
    # Speed mixes F (0.5, centroid 0.5) and VF (0.375, centroid ~0.95): strictly between.
    v = speed_fis.evaluate(0.0, 0.25)[0]
    assert 0.5 < v < 0.9467
    # Big heading error (pi/2: BIG = 1, trapmf shoulder from 1.047) -> slow (S) whatever d_e.
    # S = trimf(-0.5, 0, 0.2) cut at the range start 0: a right triangle on [0, 0.2] whose
    # centroid is a third of the base from the vertical side: 0.2/3 = 0.0667.
    assert speed_fis.evaluate(math.pi / 2, 0.0)[0] == pytest.approx(0.0667, abs=0.006)


def test_inputs_clipped_to_range(omega_fis):
    assert omega_fis.evaluate(5.0, 10.0) == omega_fis.evaluate(1.0, math.pi)
    with pytest.raises(ValueError):
        omega_fis.evaluate(float('nan'), 0.0)


@pytest.mark.parametrize('bad, words', [
    ("[System]\nName='x'\nType='sugeno'\n", "Type='sugeno' is not supported"),
    ("Name='x'\n", 'before the first [section]'),
])
def test_unsupported_files_are_refused(bad, words):
    with pytest.raises(FisError, match=words.replace('[', r'\[')):
        parse_fis(bad, 'x.fis')


def test_pid_hand_worked():
    pid = make_controller('pid', kp=3.0, ki=0.9, kd=0.0, v=1.0)
    # e = 0.1 rad for 0.1 s: P 0.3 + I 0.9*0.01 = 0.309.
    c = pid.compute(ControlInput(0.0, 0.0, 0.1, dt=0.1))
    assert c.v == 1.0 and c.omega == pytest.approx(0.309)
    with pytest.raises(ValueError):
        PidController(kp=-1)


def test_pid_derivative_filter():
    # D only, N = 100, dt = 0.01: alpha = 1/2. Error steps 0 -> 0.1: raw derivative 10/s,
    # filtered 5/s, D = 1 -> omega = 5.
    pid = make_controller('pid', kp=0.0, ki=0.0, kd=1.0, n=100.0)
    pid.compute(ControlInput(0.0, 0.0, 0.0, dt=0.01))
    assert pid.compute(ControlInput(0.0, 0.0, 0.1, dt=0.01)).omega == pytest.approx(5.0)


def test_pid_default_derivative_filter_at_the_nodes_rate():
    # the default N = 10 at the nodes' 20 Hz: alpha = 0.5 / 1.5 = 1/3; the error steps
    # 0 -> 0.1 rad: raw derivative 2 rad/s, filtered 0.6667, D = 3 -> 2.0 rad/s, plus
    # P 3 * 0.1 = 0.3 and I 0.9 * 0.1 * 0.05 = 0.0045. (N = 100: alpha 5/6, D gives 5.0.)
    pid = make_controller('pid')
    assert pid.params['n'] == 10.0
    pid.compute(ControlInput(0.0, 0.0, 0.0, dt=0.05))
    assert pid.compute(ControlInput(0.0, 0.0, 0.1, dt=0.05)).omega == pytest.approx(2.3045)
    # a one-cycle spike of 0.02 rad (the heading noise): of its raw derivative, what
    # reaches omega on the first cycle: kd 3 x 0.4 rad/s x alpha, 40 % of what N = 100 passes
    sharp = make_controller('pid', kp=0.0, ki=0.0, n=100.0)
    soft = make_controller('pid', kp=0.0, ki=0.0)
    for c in (sharp, soft):
        c.compute(ControlInput(0.0, 0.0, 0.0, dt=0.05))
    assert sharp.compute(ControlInput(0.0, 0.0, 0.02, dt=0.05)).omega == pytest.approx(1.0)
    assert soft.compute(ControlInput(0.0, 0.0, 0.02, dt=0.05)).omega == pytest.approx(0.4)


def test_fuzzy_pid_uses_the_systems():
    c = FuzzyPidController()
    out = c.compute(ControlInput(1.0, 0.0, 0.0, dt=0.05, cross_track_m=0.0))
    kp, ki, kd = c.last_gains
    assert kp == pytest.approx(2.0, abs=1e-9)              # P 1 + dKp 1
    assert ki == pytest.approx(1.6214, abs=0.009)          # I 1 + dKi 0.6214
    assert out.v == pytest.approx(0.9467, abs=0.006)
    assert out.omega == pytest.approx(0.0)                 # no heading error yet
    # Without a known cross-track error it falls back to |y_e|.
    c.reset()
    out2 = c.compute(ControlInput(1.0, 0.25, 0.0, dt=0.05))
    assert out2.v == pytest.approx(c.speed(0.25, 0.0))


def test_scalar_degree_equals_vectorised_membership(omega_fis, speed_fis):
    xs = np.linspace(-1.0, 4.5, 1101)
    for var in omega_fis.inputs + omega_fis.outputs + speed_fis.inputs:
        for mf in var.mfs:
            assert [mf.degree(float(x)) for x in xs] == pytest.approx(mf(xs).tolist())
