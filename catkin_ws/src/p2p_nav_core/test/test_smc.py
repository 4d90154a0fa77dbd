"""Sliding Mode Control, paper eq. 5, with hand-worked values."""
import math

import pytest
from hypothesis import given, strategies as st

from p2p_nav_core.control import ControlInput, make_controller
from p2p_nav_core.control.smc import SlidingModeController, sat, smc_command

GAINS = dict(k1=0.2, k2=0.12, k3=0.0, vr=0.3)


def test_sat_clamps_to_unit_interval():
    assert sat(0.3) == 0.3
    assert sat(5.0) == 1.0
    assert sat(-5.0) == -1.0
    assert sat(1.0) == 1.0


def test_on_the_path_ahead_of_target():
    # x_e = 0.5, y_e = theta_e = omega = 0: v = 0 + 0.3*cos(0) + 0.2*sat(0.5) = 0.3 + 0.1 = 0.4;
    # omega = 0 + 0 + 0.09*sin(0)/1 + 0.12*sat(0 + atan(0)) = 0.
    v, w = smc_command(0.5, 0.0, 0.0, 0.0, **GAINS)
    assert v == pytest.approx(0.4)
    assert w == pytest.approx(0.0)


def test_general_case_worked_by_hand():
    # x_e = 0.2, y_e = 0.5, theta_e = 0.3, omega = 0.1, k1 0.2, k2 0.12, k3 0.5, vr 0.3:
    # v   = 0.5*0.1 + 0.3*cos(0.3) + 0.2*0.2 = 0.05 + 0.286601 + 0.04 = 0.376601
    # den = 1 + (0.3*0.5)^2 = 1.0225; omega_r = 0.5*0.3 = 0.15
    # vr^2 sin(theta_e)/den = 0.09*0.295520/1.0225 = 0.026012
    # k2*sat(0.3 + atan(0.15)) = 0.12*(0.3 + 0.148890) = 0.053867
    # omega = 0.15 + 0 + 0.026012 + 0.053867 = 0.229878
    v, w = smc_command(0.2, 0.5, 0.3, 0.1, k1=0.2, k2=0.12, k3=0.5, vr=0.3)
    assert v == pytest.approx(0.376601, abs=1e-6)
    assert w == pytest.approx(0.229878, abs=1e-6)
    # a_r = 0.4 adds y_e*a_r/den = 0.5*0.4/1.0225 = 0.195599 to omega, nothing to v
    v2, w2 = smc_command(0.2, 0.5, 0.3, 0.1, k1=0.2, k2=0.12, k3=0.5, vr=0.3, a_r=0.4)
    assert v2 == pytest.approx(v)
    assert w2 - w == pytest.approx(0.195599, abs=1e-6)


def test_saturation_limits_the_switching_terms():
    # x_e = 10 -> k1*sat = 0.2 (not 2.0): v = 0.3 + 0.2 = 0.5; x_e = -10 -> 0.3 - 0.2 = 0.1
    assert smc_command(10.0, 0.0, 0.0, 0.0, **GAINS)[0] == pytest.approx(0.5)
    assert smc_command(-10.0, 0.0, 0.0, 0.0, **GAINS)[0] == pytest.approx(0.1)
    # theta_e = 1.5, y_e = 10: sat(1.5 + atan(3)) = 1 -> k2 term 0.12;
    # vr^2 sin(1.5)/(1 + 9) = 0.09*0.997495/10 = 0.0089775; omega = 0.1289775
    assert smc_command(0.0, 10.0, 1.5, 0.0, **GAINS)[1] == pytest.approx(0.1289775, abs=1e-6)


def test_target_to_the_left_turns_left():
    # y_e > 0 (target on the left), theta_e > 0: omega_cmd > 0 (CCW).
    assert smc_command(1.0, 0.5, 0.4, 0.0, **GAINS)[1] > 0
    assert smc_command(1.0, -0.5, -0.4, 0.0, **GAINS)[1] < 0


@given(st.floats(-5, 5), st.floats(-5, 5), st.floats(-math.pi, math.pi), st.floats(-2, 2))
def test_mirror_symmetry(x_e, y_e, th, om):
    # Mirroring left/right (y_e, theta_e, omega -> negatives) keeps v and negates omega_cmd.
    v1, w1 = smc_command(x_e, y_e, th, om, **GAINS)
    v2, w2 = smc_command(x_e, -y_e, -th, -om, **GAINS)
    assert v2 == pytest.approx(v1, abs=1e-12)
    assert w2 == pytest.approx(-w1, abs=1e-12)


def test_registered_controller_uses_eq5_and_live_gains():
    c = make_controller('smc')
    assert isinstance(c, SlidingModeController)
    assert c.params == {'k1': 0.2, 'k2': 0.12, 'k3': 0.0, 'vr': 0.3}
    cmd = c.compute(ControlInput(x_e=0.5, y_e=0.0, theta_e=0.0, omega=0.0))
    assert (cmd.v, cmd.omega) == (pytest.approx(0.4), pytest.approx(0.0))
    c.set_params(vr=0.5)         # v = 0.5 + 0.1
    assert c.compute(ControlInput(0.5, 0.0, 0.0)).v == pytest.approx(0.6)
    # the measured turn rate enters through y_e*omega: 0.5*0.2 = 0.1 more
    assert c.compute(ControlInput(0.5, 0.5, 0.0, omega=0.2)).v == pytest.approx(
        smc_command(0.5, 0.5, 0.0, 0.2, 0.2, 0.12, 0.0, 0.5)[0])


@pytest.mark.parametrize('bad', [dict(k1=-0.1), dict(k2=-1), dict(k3=-0.5), dict(vr=0.0),
                                 dict(vr=-0.3), dict(k1=float('nan'))])
def test_invalid_gains_refused(bad):
    with pytest.raises(ValueError):
        make_controller('smc', **bad)
