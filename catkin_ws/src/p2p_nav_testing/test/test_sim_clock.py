"""SimClock: a test-owned ROS clock, run at a rate of a (fake) wall clock or held."""
import threading
import time

import pytest

from p2p_nav_testing.sim_clock import SimClock


class FakeWall:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def test_runs_at_its_rate_from_the_start_time():
    wall = FakeWall()
    c = SimClock(1000.0, rate=0.25, wall=wall)
    assert c.now_ns() == 1000 * 10**9
    wall.t += 2.0                                    # 2 s of wall = 0.5 s at rate 0.25
    assert c.now_s() == pytest.approx(1000.5, abs=1e-9)
    assert c.wall_for(0.5) == pytest.approx(2.0)


def test_hold_stops_it_and_never_goes_back():
    wall = FakeWall()
    c = SimClock(10.0, wall=wall)
    wall.t += 1.0
    assert c.hold() == 11 * 10**9
    wall.t += 5.0
    assert c.now_ns() == 11 * 10**9 and c.held
    assert c.hold(12 * 10**9) == 12 * 10**9          # a step forward
    assert c.hold(3 * 10**9) == 12 * 10**9           # never back
    c.run()
    assert not c.held and c.now_ns() == 12 * 10**9   # runs on from the held value
    wall.t += 0.5
    assert c.now_ns() == 12 * 10**9 + 500_000_000


def test_run_changes_the_rate_without_a_jump():
    wall = FakeWall()
    c = SimClock(0.0, rate=1.0, wall=wall)
    wall.t += 1.0
    c.run(rate=0.5)
    assert c.now_s() == pytest.approx(1.0)
    wall.t += 1.0
    assert c.now_s() == pytest.approx(1.5)
    assert c.rate == 0.5


def test_every_change_is_published_and_the_thread_publishes_forward():
    seen = []
    lock = threading.Lock()

    def publish(ns):
        with lock:
            seen.append(ns)

    c = SimClock(5.0, rate=1.0, publish_ns=publish, period_s=0.002)
    c.hold(6 * 10**9)
    assert seen == [6 * 10**9]
    c.run()
    c.start()
    time.sleep(0.05)
    c.stop()
    with lock:
        values = list(seen)
    assert len(values) >= 5                          # about 25 at 2 ms
    assert all(b >= a for a, b in zip(values, values[1:]))
    assert values[-1] > 6 * 10**9


def test_holds_from_another_thread_never_publish_a_clock_that_goes_back():
    # a slow publisher (rospy's publish takes time): the thread's value, read before a
    # hold() that publishes a later one, must not be published after it
    seen = []

    def publish(ns):
        time.sleep(0.0005)
        seen.append(ns)

    c = SimClock(0.0, rate=1.0, publish_ns=publish, period_s=0.0005).start()
    try:
        for _ in range(200):
            c.hold(c.now_ns() + 1_000_000)
            c.run()
            time.sleep(0.0002)
    finally:
        c.stop()
    back = [(a, b) for a, b in zip(seen, seen[1:]) if b < a]
    assert len(seen) >= 400 and back == []          # 400 from hold() and run() alone


def test_sleep_waits_for_the_clock_and_refuses_a_held_one():
    c = SimClock(0.0, rate=4.0, period_s=0.001)
    t0 = time.monotonic()
    c.sleep(0.2)                                     # 0.05 s of wall at rate 4
    assert 0.04 <= time.monotonic() - t0 < 1.0
    assert c.now_s() >= 0.2
    c.hold()
    with pytest.raises(RuntimeError, match='held'):
        c.sleep(0.1)


def test_sleep_at_rate_goes_back_to_the_old_rate():
    c = SimClock(0.0, rate=0.25, period_s=0.001)
    t0 = time.monotonic()
    c.sleep_at_rate(0.1, 5.0)                        # 0.02 s of wall, not 0.4 s
    assert time.monotonic() - t0 < 0.3
    assert c.now_s() >= 0.1 and c.rate == 0.25


@pytest.mark.parametrize('kwargs, word', [
    (dict(start_s=-1.0), 'start_s'), (dict(start_s=float('nan')), 'start_s'),
    (dict(start_s=0.0, rate=0.0), 'rate'), (dict(start_s=0.0, rate=float('inf')), 'rate'),
    (dict(start_s=0.0, period_s=0.0), 'period_s')])
def test_bad_arguments_are_refused_by_name(kwargs, word):
    with pytest.raises(ValueError, match=word):
        SimClock(**kwargs)


def test_a_failing_publisher_ends_the_thread_and_is_kept():
    def publish(_ns):
        raise OSError('publisher closed')

    c = SimClock(0.0, publish_ns=publish, period_s=0.001)
    c.start()
    time.sleep(0.05)
    assert isinstance(c.error, OSError)
    c.stop()                                         # joins the ended thread
