"""Key decoding and the teleop state machine (pytest, no ROS)."""
import pytest

from p2p_nav_core.control.kinematics import DacFit

from keyboard_steering.keys import DOWN, LEFT, RIGHT, UP, KeyDecoder, Teleop, min_moving_speed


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
    assert press(t, RIGHT) == pytest.approx((0.1, 0.0))  # the turn keys add up
    assert press(t, RIGHT) == pytest.approx((0.1, -0.2))
    assert press(t, 'l', 'l') == pytest.approx((0.1, 0.2))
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


def test_control_is_taken_by_a_drive_key_and_given_back_only_by_h():
    t = Teleop()
    assert not t.in_control
    for key in ('q', 'x', '\r', 'b'):                   # no key but h counts as a hand-back
        u = Teleop(allow_reverse=False)
        u.handle(key)
        assert u.hand_backs == 0 and not u.in_control
    assert t.handle('h') is True and t.hand_backs == 1  # h always hands back: it frees a
    assert not t.in_control                              # lock an ended instance left held
    press(t, 'a')                                        # any drive key takes control
    assert t.in_control
    assert press(t, 's') == (0.0, 0.0)                   # taking it with s: stopped
    assert press(t, 's') == (0.0, 0.0)                   # resumes the motion it had: none
    press(t, 'f')
    assert press(t, 'h') == (0.0, 0.0)
    assert not t.in_control and 'AUTOPILOT' in t.status()
    assert press(t, 's') == (0.0, 0.0) and t.in_control and t.stopped


def test_quit_keeps_control_so_the_robot_stays_stopped():
    t = Teleop()
    press(t, 'f', 'q')
    assert t.in_control and t.command() == (0.0, 0.0)
    assert 'control kept' in t.status()


def test_backward_without_reverse_says_so_and_does_nothing():
    t = Teleop(allow_reverse=False)
    press(t, 'f')
    assert t.handle('b') is False
    assert press(t) == pytest.approx((0.1, 0.0))
    assert 'reverse is off' in t.status()
    press(t, 'f')
    assert 'reverse is off' not in t.status()            # the note lasts one key


def test_speeds_start_at_the_dead_band_edge():
    # DAC = 421.3 v - 71.43 rounds to 1 from 0.1707 m/s: the slowest step is 0.18, then
    # 0.28 ... 0.78 (<= 0.8), then back to 0.18
    fit = DacFit()
    assert min_moving_speed(fit) == 0.18
    t = Teleop(min_speed_mps=min_moving_speed(fit), fit=fit, wheel_track_m=0.46)
    assert press(t, 'f') == pytest.approx((0.18, 0.0))
    assert t.wheels() == (4, 4)                          # 421.3 * 0.18 - 71.43 = 4.4
    speeds = [press(t, 'a')[0] for _ in range(7)]
    assert speeds == pytest.approx([0.28, 0.38, 0.48, 0.58, 0.68, 0.78, 0.18])


def test_the_dead_band_is_shown_when_no_wheel_would_move():
    # a pivot at 0.2 rad/s: wheels -/+ 0.046 m/s, both in the dead band (and no reverse)
    fit = DacFit()
    t = Teleop(min_speed_mps=0.18, fit=fit, wheel_track_m=0.46, allow_reverse=False)
    assert press(t, 'l') == pytest.approx((0.0, 0.2))
    assert t.wheels() == (0, 0)
    assert 'dead band' in t.status()
    press(t, 'l', 'l', 'l', 'l')                         # 1.0 rad/s: right wheel 0.23 m/s
    assert t.wheels() == (0, 25)                         # 421.3 * 0.23 - 71.43 = 25.5
    assert 'dead band' not in t.status()
    assert press(t, 'l') == pytest.approx((0.0, 1.0))    # capped at max_omega_radps


def test_status_rounds_what_it_shows():
    t = Teleop(speed_step_mps=0.1, max_speed_mps=0.8)
    press(t, 'f', 'a', 'a')                              # 0.1 + 0.1 + 0.1
    assert t.speed_mps == 0.3
    assert 'v +0.30 m/s' in t.status() and '0.30000000000000004' not in t.status()
