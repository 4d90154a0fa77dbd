"""Differential-drive kinematics and the authors' DAC fit."""
import math

import pytest
from hypothesis import given, strategies as st

from p2p_nav_core.control.kinematics import DacFit, body_twist, wheel_speeds, wheel_speeds_paper


def test_wheel_speeds_hand_worked():
    # v = 0.3 m/s, omega = 0.5 rad/s, track 0.46 m: a = 0.23, a*omega = 0.115.
    assert wheel_speeds(0.3, 0.5, 0.46) == pytest.approx((0.185, 0.415))
    # Pivot: v = 0, omega = 1 -> -0.23, +0.23.
    assert wheel_speeds(0.0, 1.0, 0.46) == pytest.approx((-0.23, 0.23))


@given(st.floats(-2, 2), st.floats(-3, 3))
def test_matches_paper_form_where_defined(v, omega):
    a = 0.23
    if abs(omega) < 1e-6 or abs(v) < 1e-6 or abs(abs(v / omega) - a) < 1e-3:
        return                                     # R undefined or R = +-a: paper form singular
    assert wheel_speeds(v, omega, 0.46) == pytest.approx(wheel_speeds_paper(v, omega, 0.46),
                                                         rel=1e-6, abs=1e-9)


@given(st.floats(-2, 2), st.floats(-3, 3))
def test_body_twist_inverts_wheel_speeds(v, omega):
    assert body_twist(*wheel_speeds(v, omega)) == pytest.approx((v, omega), abs=1e-12)


def test_dac_fit_hand_worked():
    fit = DacFit()
    assert fit.to_dac(0.5) == (139, True)          # 421.3*0.5 - 71.43 = 139.22
    assert fit.to_dac(0.3) == (55, True)           # 126.39 - 71.43 = 54.96
    assert fit.to_dac(0.1) == (0, True)            # 42.13 - 71.43 < 0: deadband
    assert fit.to_dac(1.0) == (300, True)          # 349.87 capped at 300
    assert fit.to_dac(-0.5) == (0, True)           # no reverse by default
    assert fit.to_dac(-0.5, allow_reverse=True) == (139, False)
    assert fit.to_dac(float('nan')) == (0, True)


def test_a_zero_speed_is_dac_zero_whatever_the_offset():
    # a fit with a positive offset (a motor that needs no counts to start, or a sign
    # mistake in the config): 0 m/s held (not the stop latch) must not drive it at 10 counts
    fit = DacFit(421.3, 10.0, 300)
    assert fit.to_dac(0.0) == (0, True) and fit.to_dac(-0.0, allow_reverse=True) == (0, True)
    assert fit.to_dac(0.01) == (14, True)          # 4.213 + 10 = 14.21: above 0, the fit


def test_dac_inverse():
    fit = DacFit()
    assert fit.to_speed(0) == 0.0 and fit.to_speed(-5) == 0.0
    assert fit.to_speed(139) == pytest.approx((139 + 71.43) / 421.3)
    assert fit.to_speed(1000) == pytest.approx(fit.max_speed_mps)
    assert fit.max_speed_mps == pytest.approx(371.43 / 421.3)
    for v in (0.2, 0.4, 0.8):
        assert fit.to_speed(fit.to_dac(v)[0]) == pytest.approx(v, abs=0.5 / 421.3 + 1e-12)


@pytest.mark.parametrize('kw', [dict(gain_per_mps=0), dict(dac_max=0), dict(dac_max=1024)])
def test_dac_fit_refuses_bad_parameters(kw):
    with pytest.raises(ValueError):
        DacFit(**kw)


def test_wheel_track_must_be_positive():
    with pytest.raises(ValueError):
        wheel_speeds(0.1, 0.1, 0.0)
    assert math.isclose(body_twist(0.1, 0.3, 0.4)[1], 0.5)
