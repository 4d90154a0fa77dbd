"""Exponential reconnect back-off (p2p_nav_core.backoff), worked by hand."""
import pytest

from p2p_nav_core.backoff import Backoff


def test_doubles_capped_and_resets():
    b = Backoff(0.25, 5.0)
    # 0.25, 0.5, 1, 2, 4, then capped at 5
    assert [b.next() for _ in range(7)] == [0.25, 0.5, 1.0, 2.0, 4.0, 5.0, 5.0]
    b.reset()
    assert b.next() == 0.25


def test_a_cap_below_the_start_or_a_zero_start_is_refused():
    with pytest.raises(ValueError, match='initial_s <= max_s'):
        Backoff(0.0, 1.0)
    with pytest.raises(ValueError, match='initial_s <= max_s'):
        Backoff(2.0, 1.0)


def test_equal_start_and_cap_stays_constant():
    b = Backoff(2.0, 2.0)
    assert [b.next() for _ in range(3)] == [2.0, 2.0, 2.0]
