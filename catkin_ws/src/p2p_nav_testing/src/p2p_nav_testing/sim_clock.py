"""A ROS clock owned by a test or a tool (``/use_sim_time`` true): it runs at a chosen rate
of wall time, or is held at a set value, and never goes back.

Node-level timing tests use it so that what they check is the node's own rule in ROS time,
not how busy the machine is: held, the clock makes a timeout exact; run at a quarter of
real rate, it shrinks the transport and scheduling delays of a loaded machine four times
against the same ROS-time bound. ROS-free: the owner passes ``publish_ns`` (for ROS, a
``/clock`` publisher: ``lambda ns: pub.publish(Clock(clock=rospy.Time(nsecs=ns)))``), which
the clock calls from its own thread every ``period_s`` of wall time and at every change.
"""
import math
import threading
import time


class SimClock:
    """ROS time in integer nanoseconds: ``start_s`` at creation, then ``rate`` x wall time.

    ``wall`` is the wall clock (seconds, monotonic); tests of this class pass their own.
    """

    def __init__(self, start_s, rate=1.0, publish_ns=None, period_s=0.005,
                 wall=time.monotonic):
        if not (math.isfinite(start_s) and start_s >= 0.0):
            raise ValueError(f'start_s must be a finite time >= 0, got {start_s!r}')
        self._check_rate(rate)
        if not (math.isfinite(period_s) and period_s > 0.0):
            raise ValueError(f'period_s must be a finite number > 0, got {period_s!r}')
        self._wall = wall
        self._publish_ns = publish_ns
        self.period_s = float(period_s)
        self._lock = threading.Lock()
        self._publish_lock = threading.Lock()   # taken before _lock, never after
        self._held_ns = None                    # None: running
        self._base_ns = int(round(start_s * 1e9))
        self._wall0 = wall()
        self._rate = float(rate)
        self._stop = threading.Event()
        self._thread = None
        self.error = None           # what ended the publishing thread, if anything

    @staticmethod
    def _check_rate(rate):
        if not (math.isfinite(rate) and rate > 0.0):
            raise ValueError(f'rate must be a finite number > 0, got {rate!r}')

    # -- reading ---------------------------------------------------------------------------
    def _now_locked(self):
        if self._held_ns is not None:
            return self._held_ns
        return self._base_ns + int((self._wall() - self._wall0) * self._rate * 1e9)

    def now_ns(self):
        with self._lock:
            return self._now_locked()

    def now_s(self):
        return self.now_ns() / 1e9

    @property
    def held(self):
        with self._lock:
            return self._held_ns is not None

    @property
    def rate(self):
        return self._rate

    # -- control ---------------------------------------------------------------------------
    def hold(self, t_ns=None):
        """Hold the clock at ``t_ns`` (default: where it is; never earlier than that) and
        return the held value."""
        with self._lock:
            now = self._now_locked()
            self._held_ns = now if t_ns is None else max(now, int(t_ns))
            held = self._held_ns
        self._publish()
        return held

    def run(self, rate=None):
        """Run from where the clock is, at ``rate`` (default: the last rate)."""
        if rate is not None:
            self._check_rate(rate)
        with self._lock:
            now = self._now_locked()
            self._held_ns = None
            self._base_ns, self._wall0 = now, self._wall()
            if rate is not None:
                self._rate = float(rate)
        self._publish()

    def wall_for(self, duration_s):
        """Wall seconds that ``duration_s`` of this clock takes while it runs."""
        return duration_s / self._rate

    def sleep(self, duration_s):
        """Sleep until the running clock has advanced ``duration_s``."""
        end = self.now_ns() + int(round(duration_s * 1e9))
        while self.now_ns() < end and not self._stop.is_set():
            if self.held:
                raise RuntimeError('SimClock.sleep while the clock is held would never end')
            time.sleep(min(self.period_s, max(1e-4, (end - self.now_ns()) / 1e9 / self._rate)))

    def sleep_at_rate(self, duration_s, rate):
        """Sleep ``duration_s`` of this clock while it runs at ``rate``, then run at the
        rate it had: a check that something holds over a span of ROS time need not be as
        slow as the timing it follows."""
        old = self._rate
        self.run(rate)
        try:
            self.sleep(duration_s)
        finally:
            self.run(old)

    # -- publishing ------------------------------------------------------------------------
    def _publish(self):
        # read and publish under one lock: the thread's value, read before a hold() that
        # published a later one, must not follow it (a clock that goes back, even by a
        # step, raises ROSTimeMovedBackwardsException in the nodes' timers)
        if self._publish_ns is not None:
            with self._publish_lock:
                self._publish_ns(self.now_ns())

    def start(self):
        """Publish from a daemon thread every ``period_s`` until :meth:`stop`."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._loop, name='sim_clock', daemon=True)
            self._thread.start()
        return self

    def stop(self):
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None

    def _loop(self):
        while not self._stop.wait(self.period_s):
            try:
                self._publish()
            except Exception as e:  # noqa: BLE001 -- e.g. a publisher closed at shutdown
                self.error = e              # the thread ends; the owner may look
                return
