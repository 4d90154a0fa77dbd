"""Noticing that the ROS master is gone (issue 7: nodes stop and exit, roslaunch respawns them).

rospy does not notice a dead master by itself: existing TCPROS connections keep working, so
a node goes on driving with a graph that can no longer change. :class:`MasterWatch` pings the
master's XML-RPC API (``getPid(caller_id)``) every ``period_s`` of wall time from a daemon
thread and calls ``on_lost(reason)`` once when no ping succeeded for ``lost_after_s``, or,
while the master has the request and has not answered yet, for ``slow_after_s``
(``SLOW_FACTOR`` times as long). It also calls it when the master answers with another PID
than at first: a restarted master has forgotten every registration, so the node is as cut
off as with no master.

Every ping opens a fresh connection, so "the master has the request" means its host
accepted a new TCP connection on the master's port and the request was written to it. A
killed master refuses the connection, an unreachable one (a remote master, the Wi-Fi gone)
does not connect: both are lost after ``lost_after_s``. A master that took the request is
there but maybe slow: on a loaded 2-core machine (two sim graphs at once) rosmaster once
took more than 1 s to answer a getPid, and two nodes exited on a "lost" master that was
there; a frozen master (SIGSTOP) looks the same and is noticed after ``slow_after_s``. (On a
kept-alive connection, as rosmaster offers, a request to an unreachable host is written
into the socket's buffer as well, and the two could not be told apart.)

ROS-free: only ``xmlrpc.client``, ``socket``, ``threading`` and ``time.monotonic`` (wall
clock: /clock may stop with the master). Each call has its own socket timeouts (a custom
transport; the process-wide ``socket.setdefaulttimeout`` is left alone). The node runner
(:func:`p2p_nav_runtime.node.main`) makes one with :func:`node_watch` and starts it before
it constructs the node object; its own shutdown hook, registered before, calls the watch's
after the node's safe output::

    watch, hook = node_watch(rospy, rosgraph.get_master_uri())
    watch.start()                       # once hook is where the runner's hook finds it

When the master is lost, the node's rospy.on_shutdown hooks command zero and the process
exits with code 3 (:data:`EXIT_CODE_MASTER_LOST`), so that roslaunch can respawn it.
"""
import http.client
import os
import socket
import sys
import threading
import time
import urllib.parse
import xml.parsers.expat
import xmlrpc.client

from p2p_nav_runtime.params import ParamError, Params

DEFAULT_PERIOD_S = 0.25
DEFAULT_LOST_AFTER_S = 1.0
SLOW_FACTOR = 2.0           # slow_after_s = SLOW_FACTOR * lost_after_s (the request is in)
PARAM_NAME = 'master_lost_after_s'
HARD_EXIT_AFTER_S = 1.0     # the process ends this long after the loss, whatever hangs
EXIT_CODE_MASTER_LOST = 3   # exit code of a node that lost its master
FLUSH_S = 0.1               # after the node's shutdown hooks: their last messages leave

# What a failed ping raises: refused/reset/timed out, an HTTP or XML-RPC error or fault,
# an answer that is not XML, or one that is not getPid's [1, msg, pid].
PING_ERRORS = (OSError, http.client.HTTPException, xmlrpc.client.Error,
               xml.parsers.expat.ExpatError, ValueError)


class _TimeoutTransport(xmlrpc.client.Transport):
    """HTTP transport with a connect deadline and an answer deadline (``time.monotonic``),
    each timeout at least ``floor_s``; ``sent`` says whether the last request reached the
    server (connected and written), i.e. whether it was its answer that did not come."""

    def __init__(self, floor_s):
        super().__init__()
        self.floor_s = floor_s
        self.connect_by = self.answer_by = 0.0
        self.sent = False

    def _left_s(self, deadline):
        return max(self.floor_s, deadline - time.monotonic())

    def make_connection(self, host):
        conn = super().make_connection(host)    # a new one: MasterWatch.ping closes each
        conn.timeout = self._left_s(self.connect_by)    # used when the socket connects
        return conn

    def send_request(self, host, handler, request_body, debug):
        self.sent = False           # also for the transport's own retry on a new socket
        conn = super().send_request(host, handler, request_body, debug)
        self.sent = True            # connected, and the request is written
        if conn.sock is not None:
            conn.sock.settimeout(self._left_s(self.answer_by))
        return conn


def _positive_finite(name, value):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
            0 < value < float('inf')):
        raise ValueError(f'{name} must be a finite number > 0, got {value!r}')
    return float(value)


class MasterWatch:
    """Pings ``master_uri`` every ``period_s``; ``on_lost(reason)`` once when it is gone.

    A ping connects within ``lost_after_s`` of the last answer and waits for its answer
    until ``slow_after_s`` after it (each at least ``timeout_s``, default ``period_s``): a
    master that refuses or cannot be reached is noticed within ``lost_after_s + period_s``
    (+ ``timeout_s``) of its last answer; one that is only slow is not lost as long as it
    answers within ``slow_after_s`` (default ``SLOW_FACTOR * lost_after_s``), and one that
    takes the request and never answers is noticed within ``slow_after_s + period_s``
    (+ ``timeout_s``). ``on_lost`` runs in the watch thread, which ends after it.
    """

    def __init__(self, master_uri, caller_id, on_lost, period_s=DEFAULT_PERIOD_S,
                 lost_after_s=DEFAULT_LOST_AFTER_S, timeout_s=None, slow_after_s=None):
        self.period_s = _positive_finite('period_s', period_s)
        self.lost_after_s = _positive_finite('lost_after_s', lost_after_s)
        if self.lost_after_s < self.period_s:
            raise ValueError(f'lost_after_s must be >= period_s ({self.period_s:g}), '
                             f'got {lost_after_s!r}')
        self.slow_after_s = (SLOW_FACTOR * self.lost_after_s if slow_after_s is None
                             else _positive_finite('slow_after_s', slow_after_s))
        if self.slow_after_s < self.lost_after_s:
            raise ValueError(f'slow_after_s must be >= lost_after_s ({self.lost_after_s:g}), '
                             f'got {slow_after_s!r}')
        self.timeout_s = (self.period_s if timeout_s is None
                          else _positive_finite('timeout_s', timeout_s))
        if not callable(on_lost):
            raise ValueError(f'on_lost must be callable, got {on_lost!r}')
        url = urllib.parse.urlsplit(master_uri if isinstance(master_uri, str) else '')
        if url.scheme != 'http' or not url.hostname:
            raise ValueError(f'master_uri must be an http://host:port/ URI, got {master_uri!r}')
        if not isinstance(caller_id, str) or not caller_id:
            raise ValueError(f'caller_id must be a non-empty string, got {caller_id!r}')
        self.master_uri = master_uri
        self.caller_id = caller_id
        self.on_lost = on_lost
        self._transport = _TimeoutTransport(self.timeout_s)
        self._proxy = xmlrpc.client.ServerProxy(master_uri, transport=self._transport)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name='master_watch', daemon=True)
        self.master_pid = None      # the PID of the first answer
        self.lost_reason = None     # set when on_lost was called

    def start(self):
        self._thread.start()
        return self

    def stop(self, timeout_s=1.0):
        """Stop pinging (interrupts the wait at once); True if the thread has ended."""
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout_s)
        return not self._thread.is_alive()

    @property
    def running(self):
        return self._thread.is_alive()

    @property
    def request_sent(self):
        """Whether the last ping's request reached the master (connected and written)."""
        return self._transport.sent

    def ping(self, timeout_s=None, answer_timeout_s=None):
        """One getPid call on a fresh connection, connected within ``timeout_s`` (default
        the watch's ``timeout_s``) and answered within ``answer_timeout_s`` (default the
        same), both from now: the master's PID, or raises one of :data:`PING_ERRORS` (after
        a timeout, :attr:`request_sent` says whether the master had the request)."""
        t = self._transport
        connect_s = self.timeout_s if timeout_s is None else timeout_s
        now = time.monotonic()
        t.connect_by = now + connect_s
        t.answer_by = now + (connect_s if answer_timeout_s is None else answer_timeout_s)
        t.sent = False
        try:
            answer = self._proxy.getPid(self.caller_id)
        finally:
            t.close()               # never a kept-alive connection (module docstring)
        if not (isinstance(answer, (list, tuple)) and len(answer) == 3 and answer[0] == 1
                and isinstance(answer[2], int)):
            raise ValueError(f'unexpected getPid answer {answer!r}')
        return answer[2]

    def _run(self):
        last_ok = time.monotonic()
        last_error = 'no answer yet'
        try:
            while not self._stop.is_set():
                started = time.monotonic()
                limit_s = self.lost_after_s
                try:
                    pid = self.ping(
                        max(self.timeout_s, last_ok + self.lost_after_s - started),
                        max(self.timeout_s, last_ok + self.slow_after_s - started))
                except PING_ERRORS as exc:
                    last_error = f'{type(exc).__name__}: {exc}'
                    # it had the request: slow or frozen; the answer's deadline was
                    # slow_after_s after the last answer (or timeout_s, if later)
                    if isinstance(exc, socket.timeout) and self.request_sent:
                        limit_s = self.slow_after_s
                        last_error += ' (the request was sent: no answer)'
                else:
                    if self.master_pid is None:
                        self.master_pid = pid
                    elif pid != self.master_pid:
                        self._lost(f'ROS master at {self.master_uri} was restarted (pid '
                                   f'{self.master_pid} -> {pid}): registrations are gone')
                        return
                    last_ok = time.monotonic()      # the answer: alive until then
                now = time.monotonic()
                if now - last_ok >= limit_s:
                    self._lost(f'ROS master at {self.master_uri} lost: no answer for '
                               f'{now - last_ok:.2f} s (last error: {last_error})')
                    return
                self._stop.wait(max(0.0, started + self.period_s - now))
        finally:
            self._transport.close()

    def _lost(self, reason):
        if self._stop.is_set():
            return
        self.lost_reason = reason
        self.on_lost(reason)


def master_answers(master_uri, caller_id, timeout_s=DEFAULT_LOST_AFTER_S):
    """Whether the master at ``master_uri`` answers one getPid: connected within
    ``timeout_s``, answered within ``SLOW_FACTOR * timeout_s`` (the watch's rule).

    For a node whose start failed on a call to the master (main(): the master killed
    while the node was still constructing), so that it reports the loss, not a bug."""
    watch = MasterWatch(master_uri, caller_id, lambda _reason: None, timeout_s=timeout_s)
    try:
        watch.ping(timeout_s, SLOW_FACTOR * timeout_s)
    except PING_ERRORS:
        return False
    return True


def lost_after_param(params, period_s=DEFAULT_PERIOD_S):
    """``~master_lost_after_s`` (s; default 1.0, 0 = no watch), read with ``params``
    (:class:`p2p_nav_runtime.params.Params`); ParamError for a value that is neither 0 nor
    >= ``period_s``."""
    lost_after_s = params.number(PARAM_NAME, DEFAULT_LOST_AFTER_S, nonnegative=True)
    if lost_after_s != 0 and lost_after_s < period_s:
        raise ParamError(f'{params.prefix}{PARAM_NAME} must be 0 (off) or >= the ping '
                         f'period {period_s:g} s, got {lost_after_s:g}')
    return lost_after_s


def from_params(params, master_uri, caller_id, on_lost, period_s=DEFAULT_PERIOD_S,
                start=True):
    """A :class:`MasterWatch` (started, unless ``start`` is False) from the node parameter
    ``~master_lost_after_s`` (:func:`lost_after_param`; 0 disables: returns None)."""
    lost_after_s = lost_after_param(params, period_s)
    if lost_after_s == 0:
        return None
    watch = MasterWatch(master_uri, caller_id, on_lost, period_s=period_s,
                        lost_after_s=lost_after_s)
    return watch.start() if start else watch


def _hard_exit(code):
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(code)


def node_watch(ros, master_uri, period_s=DEFAULT_PERIOD_S, exit_after_s=HARD_EXIT_AFTER_S,
               flush_s=FLUSH_S):
    """The watch of a ROS node, not started yet: ``(watch, hook)``, or ``(None, None)`` when
    it is off. Store both, then ``watch.start()``: a loss noticed at once finds the hook.

    ``ros`` is the rospy module (duck-typed: this module does not import it; it uses
    get_name, get_param, logerr and signal_shutdown); ``master_uri`` is
    ``rosgraph.get_master_uri()``. The parameter is ``~master_lost_after_s`` (see
    :func:`from_params`; 0: no watch). Start it before constructing the node: the node's
    calls to the master have no timeout, and a master lost while they hang ends the process
    ``exit_after_s`` after the loss was noticed. Call ``hook`` on shutdown after the node's
    safe output (the runner's one hook does, registered before the watch starts: rospy
    drops a hook added while its shutdown runs).

    When the master is lost, ``signal_shutdown(reason)`` runs the node's hooks (they
    command zero), then this module's hook: it waits ``flush_s`` of wall time (a rospy
    publisher with a queue sends from a thread of its own, and rospy closes every
    connection right after the hooks: without the pause the zero command just published
    was lost in one trial of three of the master-loss rostest) and for the error line
    (``logerr``, from a thread of its own, at most ``flush_s`` more), then ends the
    process with ``os._exit(EXIT_CODE_MASTER_LOST)``. The rest of rospy's shutdown would
    only unregister from the lost master: it has no timeout there (60 s, or none at all
    against a master that accepts connections and never answers), and neither has any
    rospy log call, which asks the master for ``/rosout_disable_topics_generation`` while
    that parameter is unset; nor would it wake rospy.spin() (a 0.5 s poll) any sooner.
    Should a node's own hook hang, the process is ended all the same ``exit_after_s``
    after the loss was noticed.

    On any other shutdown the hook only stops the watch and waits ``flush_s``, for the
    same reason.
    """
    caller_id = ros.get_name()
    log_done = threading.Event()

    def log_lost(reason):
        try:
            ros.logerr(f'{caller_id}: {reason}; shutting down')
        finally:
            log_done.set()

    def on_lost(reason):
        timer = threading.Timer(exit_after_s, _hard_exit, (EXIT_CODE_MASTER_LOST,))
        timer.daemon = True
        timer.start()
        threading.Thread(target=log_lost, args=(reason,), name='master_lost_log',
                         daemon=True).start()
        ros.signal_shutdown(reason)

    params = Params(lambda name, default: ros.get_param('~' + name, default))
    watch = from_params(params, master_uri, caller_id, on_lost, period_s=period_s,
                        start=False)
    if watch is None:
        return None, None

    def after_node_hooks():
        watch.stop(timeout_s=0.0)
        time.sleep(flush_s)
        if watch.lost_reason is not None:
            log_done.wait(flush_s)
            _hard_exit(EXIT_CODE_MASTER_LOST)

    return watch, after_node_hooks
