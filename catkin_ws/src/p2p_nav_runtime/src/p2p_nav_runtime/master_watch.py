"""Noticing that the ROS master is gone (issue 7: nodes stop and exit, roslaunch respawns them).

rospy does not notice a dead master by itself: existing TCPROS connections keep working, so
a node goes on driving with a graph that can no longer change. :class:`MasterWatch` pings the
master's XML-RPC API (``getPid(caller_id)``) every ``period_s`` of wall time from a daemon
thread and calls ``on_lost(reason)`` once when no ping succeeded for ``lost_after_s``. It
also calls it when the master answers with another PID than at first: a restarted master
has forgotten every registration, so the node is as cut off as with no master.

ROS-free: only ``xmlrpc.client``, ``threading`` and ``time.monotonic`` (wall clock: /clock
may stop with the master). Each call has its own socket timeout (a custom transport; the
process-wide ``socket.setdefaulttimeout`` is left alone). A node starts one in main(),
after constructing its node object, with :func:`watch_node`::

    watch_node(rospy, rosgraph.get_master_uri())

When the master is lost, the node's rospy.on_shutdown hooks command zero and the process
exits with code 3 (:data:`EXIT_CODE_MASTER_LOST`), so that roslaunch can respawn it.
"""
import http.client
import os
import sys
import threading
import time
import urllib.parse
import xml.parsers.expat
import xmlrpc.client

from p2p_nav_runtime.params import ParamError, Params

DEFAULT_PERIOD_S = 0.25
DEFAULT_LOST_AFTER_S = 1.0
PARAM_NAME = 'master_lost_after_s'
HARD_EXIT_AFTER_S = 1.0     # the process ends this long after the loss, whatever hangs
EXIT_CODE_MASTER_LOST = 3   # exit code of a node that lost its master
FLUSH_S = 0.1               # after the node's shutdown hooks: their last messages leave

# What a failed ping raises: refused/reset/timed out, an HTTP or XML-RPC error or fault,
# an answer that is not XML, or one that is not getPid's [1, msg, pid].
PING_ERRORS = (OSError, http.client.HTTPException, xmlrpc.client.Error,
               xml.parsers.expat.ExpatError, ValueError)


class _TimeoutTransport(xmlrpc.client.Transport):
    """HTTP transport whose connections time out after ``timeout_s`` (connect and read)."""

    def __init__(self, timeout_s):
        super().__init__()
        self.timeout_s = timeout_s

    def make_connection(self, host):
        conn = super().make_connection(host)
        conn.timeout = self.timeout_s       # used when the socket is (re)connected
        if conn.sock is not None:
            conn.sock.settimeout(self.timeout_s)
        return conn


def _positive_finite(name, value):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
            0 < value < float('inf')):
        raise ValueError(f'{name} must be a finite number > 0, got {value!r}')
    return float(value)


class MasterWatch:
    """Pings ``master_uri`` every ``period_s``; ``on_lost(reason)`` once when it is gone.

    A ping waits for its answer until ``lost_after_s`` after the last answer (at least
    ``timeout_s``, default ``period_s``): a master that is only slow, on a loaded machine,
    is not lost as long as it answers within ``lost_after_s``, and one that accepts the
    connection and never answers is noticed about as late as one that refuses it, within
    ``lost_after_s + period_s`` (+ ``timeout_s``) of its last answer.
    ``on_lost`` runs in the watch thread, which ends after it.
    """

    def __init__(self, master_uri, caller_id, on_lost, period_s=DEFAULT_PERIOD_S,
                 lost_after_s=DEFAULT_LOST_AFTER_S, timeout_s=None):
        self.period_s = _positive_finite('period_s', period_s)
        self.lost_after_s = _positive_finite('lost_after_s', lost_after_s)
        if self.lost_after_s < self.period_s:
            raise ValueError(f'lost_after_s must be >= period_s ({self.period_s:g}), '
                             f'got {lost_after_s!r}')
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

    def ping(self, timeout_s=None):
        """One getPid call (waiting ``timeout_s``, default the watch's ``timeout_s``): the
        master's PID, or raises one of :data:`PING_ERRORS`."""
        self._transport.timeout_s = self.timeout_s if timeout_s is None else timeout_s
        try:
            answer = self._proxy.getPid(self.caller_id)
        except PING_ERRORS:
            self._transport.close()     # a half-used connection must not be reused
            raise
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
                try:
                    pid = self.ping(max(self.timeout_s,
                                        last_ok + self.lost_after_s - started))
                except PING_ERRORS as exc:
                    last_error = f'{type(exc).__name__}: {exc}'
                else:
                    if self.master_pid is None:
                        self.master_pid = pid
                    elif pid != self.master_pid:
                        self._lost(f'ROS master at {self.master_uri} was restarted (pid '
                                   f'{self.master_pid} -> {pid}): registrations are gone')
                        return
                    last_ok = time.monotonic()      # the answer: alive until then
                now = time.monotonic()
                if now - last_ok >= self.lost_after_s:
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


def master_answers(master_uri, caller_id, timeout_s=DEFAULT_PERIOD_S):
    """Whether the master at ``master_uri`` answers one getPid within ``timeout_s``.

    For a node whose start failed on a call to the master (main(): the master killed
    while the node was still constructing), so that it reports the loss, not a bug."""
    watch = MasterWatch(master_uri, caller_id, lambda _reason: None, timeout_s=timeout_s)
    try:
        watch.ping()
    except PING_ERRORS:
        return False
    finally:
        watch._transport.close()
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


def from_params(params, master_uri, caller_id, on_lost, period_s=DEFAULT_PERIOD_S):
    """A started :class:`MasterWatch` from the node parameter ``~master_lost_after_s``
    (:func:`lost_after_param`; 0 disables: returns None)."""
    lost_after_s = lost_after_param(params, period_s)
    if lost_after_s == 0:
        return None
    return MasterWatch(master_uri, caller_id, on_lost, period_s=period_s,
                       lost_after_s=lost_after_s).start()


def _hard_exit(code):
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(code)


def watch_node(ros, master_uri, period_s=DEFAULT_PERIOD_S, exit_after_s=HARD_EXIT_AFTER_S,
               flush_s=FLUSH_S):
    """Start the watch of a ROS node; call it in main() after constructing the node object.

    ``ros`` is the rospy module (duck-typed: this module does not import it; it uses
    get_name, get_param, logerr, signal_shutdown and on_shutdown); ``master_uri`` is
    ``rosgraph.get_master_uri()``. The parameter is ``~master_lost_after_s`` (see
    :func:`from_params`; 0: no watch, returns None). A shutdown hook is registered here,
    so it runs after the node's own hooks (registered in its constructor).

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
    watch = from_params(params, master_uri, caller_id, on_lost, period_s=period_s)
    if watch is not None:
        def after_node_hooks():
            watch.stop(timeout_s=0.0)
            time.sleep(flush_s)
            if watch.lost_reason is not None:
                log_done.wait(flush_s)
                _hard_exit(EXIT_CODE_MASTER_LOST)

        ros.on_shutdown(after_node_hooks)
    return watch
