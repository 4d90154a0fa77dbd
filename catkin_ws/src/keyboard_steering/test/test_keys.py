"""Key decoding and the teleop state machine (pytest, no ROS)."""
import pytest

from keyboard_steering.keys import DOWN, LEFT, RIGHT, UP, KeyDecoder, Teleop


def press(t, *tokens):
    for tok in tokens:
        t.handle(tok)
    return t.command()


def test_decoder_plain_and_arrows():
    d = KeyDecoder()
    assert d.feed('f\x1b[Ab\x1b[B\x1b[C\x1b[D') == ['f', UP, 'b', DOWN, RIGHT, LEFT]
    assert d.feed('\x1bOA') == [UP]                      # application cursor mode


def test_decoder_sequence_split_across_reads():
    d = KeyDecoder()
    assert d.feed('\x1b') == []
    assert d.feed('[') == []
    assert d.feed('Dq') == [LEFT, 'q']


def test_decoder_swallows_other_sequences():
    d = KeyDecoder()
    assert d.feed('\x1b[3~') == []                       # Delete
    assert d.feed('\x1b[1;5A') == []                     # Ctrl-Up: not a plain arrow
    assert d.feed('\x1bs') == ['s']                      # ESC then a plain key keeps the key
    assert d.feed('\x1b[1\x1b[A') == [UP]                # broken sequence, new one recovers


def test_forward_back_and_turns():
    t = Teleop(speed_step_mps=0.1, max_speed_mps=0.8, omega_step_radps=0.2)
    assert t.command() == (0.0, 0.0)                     # nothing before a key
    assert press(t, 'f') == pytest.approx((0.1, 0.0))
    assert press(t, 'l') == pytest.approx((0.1, 0.2))    # arc left, v kept
    assert press(t, RIGHT) == pytest.approx((0.1, -0.2))
    assert press(t, UP) == pytest.approx((0.1, 0.0))     # forward = straight again
    assert press(t, 'b') == pytest.approx((-0.1, 0.0))
    assert press(t, 'F') == pytest.approx((0.1, 0.0))    # upper case works


def test_faster_wraps_like_the_authors():
    t = Teleop(speed_step_mps=0.1, max_speed_mps=0.3, omega_step_radps=0.2)
    press(t, 'b')
    assert press(t, 'a') == pytest.approx((-0.2, 0.0))   # keeps the direction
    assert press(t, 'a') == pytest.approx((-0.3, 0.0))   # 3 * 0.1 = max
    assert press(t, 'a') == pytest.approx((-0.1, 0.0))   # wraps to the slowest
    assert t.speed_mps == pytest.approx(0.1)


def test_faster_at_rest_changes_setting_only():
    t = Teleop()
    assert press(t, 'a', 'a') == (0.0, 0.0)
    assert press(t, 'f') == pytest.approx((0.3, 0.0))    # level 3 * 0.1


def test_stop_toggles_and_resumes():
    t = Teleop()
    press(t, 'f', 'a', 'l')                              # v 0.2, omega 0.2
    assert press(t, 's') == (0.0, 0.0)
    assert t.stopped
    assert press(t, 's') == pytest.approx((0.2, 0.2))    # s again: resume
    press(t, 's')
    assert press(t, 'r') == pytest.approx((0.0, -0.2))   # turn key after a stop: pivot only
    press(t, 's')
    assert press(t, 'b') == pytest.approx((-0.2, 0.0))   # drive key after a stop: new motion


@pytest.mark.parametrize('quit_key', ['q', 'Q', '\x03', '\x04'])
def test_quit_gives_zero_and_ignores_later_keys(quit_key):
    t = Teleop()
    press(t, 'f', 'a')
    assert press(t, quit_key) == (0.0, 0.0)
    assert t.quit
    assert press(t, 'f') == (0.0, 0.0)


def test_unknown_keys_ignored():
    t = Teleop()
    press(t, 'f')
    assert t.handle('x') is False
    assert t.command() == pytest.approx((0.1, 0.0))


@pytest.mark.parametrize('kwargs', [dict(speed_step_mps=0.0), dict(max_speed_mps=-1.0),
                                    dict(omega_step_radps=float('nan')),
                                    dict(speed_step_mps=0.5, max_speed_mps=0.4)])
def test_bad_settings_refused(kwargs):
    with pytest.raises(ValueError):
        Teleop(**kwargs)
