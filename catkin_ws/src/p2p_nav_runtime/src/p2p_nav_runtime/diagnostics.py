"""Diagnostics every node publishes on /diagnostics (diagnostic_updater), and their rules.

Each node gives :func:`start` its tasks, functions that fill a
``diagnostic_updater.DiagnosticStatusWrapper`` (level, message, key/values); the status is
published every :data:`PERIOD_S` from a guarded timer (the runner's), so a change of level
shows within one period: a fault turns a status to ERROR within 1 s, as the operations
issue asks, and back to OK after it. The names read ``<node>: <task>`` (rosdiagnostic,
the aggregator of ``config/diagnostics.yaml`` groups them into GPS, IMU, control, motors).

Levels: OK (0), WARN (1), ERROR (2). The thresholds of each task are documented next to it
in the node and in docs/interfaces.md.
"""
import collections
import statistics
import threading

import diagnostic_updater
from diagnostic_msgs.msg import DiagnosticStatus

OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR

#: Publishing period (s, ROS time): a change of level is seen within it.
PERIOD_S = 0.5


def start(runtime, hardware_id, tasks, period_s=PERIOD_S):
    """A diagnostic_updater.Updater with ``tasks`` ([(name, fn(stat))]), published every
    ``period_s`` (s) by a guarded timer of ``runtime``; returns it (``force_update()``
    publishes at once)."""
    updater = diagnostic_updater.Updater()
    updater.setHardwareID(hardware_id)
    for name, fn in tasks:
        updater.add(name, fn)
    runtime.timer(period_s, lambda _event: updater.force_update())
    return updater


class RateMeter:
    """Events per second over a sliding window of ROS time, and the time of the last one.

    Thread-safe: a node ticks it in a callback or a reader thread, and the diagnostics
    timer reads it in its own thread."""

    def __init__(self, window_s=2.0):
        self.window_s = float(window_s)
        self._t = collections.deque()
        self._lock = threading.Lock()

    def tick(self, t_s):
        """One event at ``t_s`` (s)."""
        with self._lock:
            self._t.append(t_s)
            self._drop(t_s)

    def _drop(self, now_s):
        while self._t and self._t[0] < now_s - self.window_s:
            self._t.popleft()

    def rate_hz(self, now_s):
        """Events per second in the window ending at ``now_s`` (s)."""
        with self._lock:
            self._drop(now_s)
            return len(self._t) / self.window_s

    def age_s(self, now_s):
        """Seconds since the last event (inf without one)."""
        with self._lock:
            return now_s - self._t[-1] if self._t else float('inf')


class DurationMeter:
    """Durations (s): p50, p99 and max over the last ``n``.

    Thread-safe: the loop adds to it, the diagnostics timer reads it (sorting a deque
    another thread appends to would raise)."""

    def __init__(self, n=200):
        self._dt = collections.deque(maxlen=n)
        self._lock = threading.Lock()

    def add(self, d_s):
        """One duration ``d_s`` (s)."""
        with self._lock:
            self._dt.append(d_s)

    def stats(self):
        """(p50, p99, max) of the durations (s), NaN without one."""
        with self._lock:
            dt = sorted(self._dt)
        if not dt:
            nan = float('nan')
            return nan, nan, nan
        p99 = dt[min(len(dt) - 1, int(round(0.99 * (len(dt) - 1))))]
        return statistics.median(dt), p99, dt[-1]


class PeriodMeter(DurationMeter):
    """The intervals between a loop's cycles (s): p50, p99 and max over the last ``n``."""

    def __init__(self, n=200):
        super().__init__(n)
        self._last = None

    def tick(self, t_s):
        """A cycle at ``t_s`` (s, ROS time)."""
        with self._lock:
            if self._last is not None and t_s > self._last:
                self._dt.append(t_s - self._last)
            self._last = t_s
