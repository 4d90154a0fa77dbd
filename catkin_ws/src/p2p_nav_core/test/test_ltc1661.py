"""LTC1661 frames and the wheel-command -> DAC/pin mapping, expectations worked out by hand."""
import pytest
from hypothesis import given, strategies as st

from p2p_nav_core.hw import ltc1661
from p2p_nav_core.hw.ltc1661 import (HIGH, LOW, frame, load_update_a, load_update_b, safe_output,
                                     sleep_frame, wake_frame, wheel_output)


def test_frames_hand_worked():
    # load A 139: 0x9 << 12 = 0x9000; 139 << 2 = 556 = 0x22C; 0x9000 | 0x22C = 0x922C
    assert list(load_update_a(139)) == [0x92, 0x2C]
    # load B 300: 300 << 2 = 1200 = 0x4B0; 0xA000 | 0x4B0 = 0xA4B0
    assert list(load_update_b(300)) == [0xA4, 0xB0]
    # load B 1: 1 << 2 = 4 -> 0xA004 (the two don't-care bits stay 0)
    assert list(load_update_b(1)) == [0xA0, 0x04]
    # load A 512: 512 << 2 = 2048 = 0x800 -> 0x9800
    assert list(load_update_a(512)) == [0x98, 0x00]
    # full scale 1023: 1023 << 2 = 4092 = 0xFFC -> 0x9FFC
    assert list(load_update_a(1023)) == [0x9F, 0xFC]
    # sleep 0xE000, wake 0xD000
    assert list(sleep_frame()) == [0xE0, 0x00]
    assert list(wake_frame()) == [0xD0, 0x00]


def test_value_is_clamped_to_10_bits():
    assert load_update_a(2000) == load_update_a(1023)       # never spills into the code bits
    assert list(load_update_b(1024)) == [0xAF, 0xFC]
    assert list(load_update_a(-5)) == [0x90, 0x00]
    assert list(load_update_a(138.6)) == list(load_update_a(139))


def test_bad_code_rejected():
    with pytest.raises(ValueError):
        frame(0x10, 0)
    with pytest.raises(ValueError):
        frame(-1, 0)


@given(st.integers(0, 15), st.integers(0, 1023))
def test_frame_round_trips(code, value):
    hi, lo = frame(code, value)
    word = hi << 8 | lo
    assert word >> 12 == code
    assert (word >> 2) & 0x3FF == value
    assert word & 0b11 == 0


def _pins(out, roles):
    return {out.pins[r] for r in roles}


def test_forward_both():
    out = wheel_output(100, 250)
    assert (out.dac_a, out.dac_b) == (100, 250)
    assert _pins(out, ltc1661.LEFT_DIR_ROLES) == {HIGH}     # left forward = HIGH
    assert _pins(out, ltc1661.RIGHT_DIR_ROLES) == {LOW}     # right forward = LOW
    assert _pins(out, ltc1661.LEFT_STOP_ROLES + ltc1661.RIGHT_STOP_ROLES) == {LOW}
    assert out.pins['enable'] == HIGH
    assert out.frames() == [bytes([0x91, 0x90]), bytes([0xA3, 0xE8])]  # 100<<2=0x190, 250<<2=0x3E8


def test_reverse_uses_magnitude_and_flips_direction():
    out = wheel_output(-100, -50)
    assert (out.dac_a, out.dac_b) == (100, 50)
    assert _pins(out, ltc1661.LEFT_DIR_ROLES) == {LOW}
    assert _pins(out, ltc1661.RIGHT_DIR_ROLES) == {HIGH}
    assert _pins(out, ltc1661.LEFT_STOP_ROLES + ltc1661.RIGHT_STOP_ROLES) == {LOW}


def test_zero_side_asserts_its_stop_only():
    out = wheel_output(0, 200)
    assert (out.dac_a, out.dac_b) == (0, 200)
    assert _pins(out, ltc1661.LEFT_STOP_ROLES) == {HIGH}
    assert _pins(out, ltc1661.RIGHT_STOP_ROLES) == {LOW}
    assert _pins(out, ltc1661.LEFT_DIR_ROLES) == {HIGH}     # stopped side rests at forward level


def test_safe_output():
    out = safe_output()
    assert (out.dac_a, out.dac_b) == (0, 0)
    assert _pins(out, ltc1661.LEFT_STOP_ROLES + ltc1661.RIGHT_STOP_ROLES) == {HIGH}
    assert out.frames() == [bytes([0x90, 0x00]), bytes([0xA0, 0x00])]
    assert set(out.pins) == set(ltc1661.ALL_ROLES)


def test_over_range_command_clamped():
    out = wheel_output(5000, -5000)
    assert (out.dac_a, out.dac_b) == (1023, 1023)
    # a cap below the full scale (motor_driver ~dac_max): magnitude capped, sign kept
    capped = wheel_output(400, -301, value_max=300)
    assert (capped.dac_a, capped.dac_b) == (300, 300)
    assert capped.pins['dir_front_right'] == HIGH            # right still reverse
    assert wheel_output(299, 0, value_max=300).dac_a == 299
    for bad in (0, 1024, 300.0, True):
        with pytest.raises(ValueError, match='value_max'):
            wheel_output(1, 1, value_max=bad)
    assert out.pins['dir_front_right'] == HIGH               # right reverse
