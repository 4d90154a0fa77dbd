"""MasterWatch against real XML-RPC servers on the loopback (no ROS master needed).

A SimpleXMLRPCServer with getPid stands in for the master (rosmaster answers
getPid(caller_id) with [1, msg, pid]). Timings use short periods to keep the tests quick;
the bounds are lost_after_s + period_s (+ timeout_s) + MARGIN_S for a master that is gone,
slow_after_s instead of lost_after_s for one that has the request and does not answer,
MARGIN_S being generous for a loaded 2-core machine.
"""
import os
import socket
import subprocess
import sys
import textwrap
import threading
import time
from xmlrpc.server import SimpleXMLRPCRequestHandler, SimpleXMLRPCServer

import pytest

from p2p_nav_runtime.master_watch import (EXIT_CODE_MASTER_LOST, MasterWatch, from_params,
                                          master_answers, node_watch)
from p2p_nav_runtime.params import ParamError, Params

PERIOD_S = 0.1
LOST_AFTER_S = 0.5
MARGIN_S = 0.5


class KeepAliveHandler(SimpleXMLRPCRequestHandler):
    protocol_version = 'HTTP/1.1'           # as rosmaster's: it offers kept-alive connections


class FakeMaster:
    """An XML-RPC server on 127.0.0.1 (port 0) answering getPid; can stop or hang."""

    def __init__(self, pid=4242):
        self.pid = pid
        self.calls = 0
        self.connections = 0
        self.delay_s = 0.0                  # answer this late (a loaded machine)
        self.last_answer_t = None           # monotonic time of the last answer
        self.release = threading.Event()
        self.hang = False
        self.server = SimpleXMLRPCServer(('127.0.0.1', 0), KeepAliveHandler,
                                         logRequests=False, allow_none=True)
        self.server.verify_request = self._count_connection
        self.server.register_function(self.get_pid, 'getPid')
        self.uri = f'http://127.0.0.1:{self.server.server_address[1]}/'
        self.thread = threading.Thread(target=self.server.serve_forever, args=(0.05,),
                                       daemon=True)
        self.thread.start()

    def _count_connection(self, _request, _client_address):
        self.connections += 1
        return True

    def get_pid(self, caller_id):
        assert caller_id == '/test_node'
        self.calls += 1
        if self.hang:                       # the connection is accepted, no answer comes
            self.release.wait(30)
        if self.delay_s:
            time.sleep(self.delay_s)
        self.last_answer_t = time.monotonic()
        return [1, '', self.pid]

    def stop(self):
        self.release.set()
        self.server.shutdown()
        self.server.server_close()          # the port now refuses connections


class Recorder:
    """on_lost callback recording each call with its monotonic time."""

    def __init__(self):
        self.calls = []
        self.called = threading.Event()

    def __call__(self, reason):
        self.calls.append((time.monotonic(), reason))
        self.called.set()


@pytest.fixture
def master():
    m = FakeMaster()
    yield m
    m.stop()


def _watch(uri, on_lost, **kw):
    kw.setdefault('period_s', PERIOD_S)
    kw.setdefault('lost_after_s', LOST_AFTER_S)
    return MasterWatch(uri, '/test_node', on_lost, **kw)


def test_no_call_while_the_master_answers(master):
    rec = Recorder()
    # lost_after 1 s over 2 s: only a stall of this process for 1 s would report a loss
    watch = _watch(master.uri, rec, lost_after_s=1.0).start()
    time.sleep(2.0)
    assert watch.stop()
    assert rec.calls == []
    assert watch.master_pid == 4242
    # 2 s at 0.1 s: about 20 pings (fewer only if the machine stalls the thread)
    assert master.calls >= 10


def test_slow_master_is_not_lost(master):
    # every answer takes 3 periods (a loaded machine), well inside lost_after_s: a ping
    # waits for it instead of timing out after one period
    master.delay_s = 3 * PERIOD_S
    rec = Recorder()
    watch = _watch(master.uri, rec).start()
    time.sleep(4 * LOST_AFTER_S)
    assert watch.stop(timeout_s=2.0)
    assert rec.calls == []
    assert master.calls >= 4


def test_every_ping_is_a_fresh_connection(master):
    # so that a request written is one the master's host accepted (module docstring)
    watch = _watch(master.uri, Recorder()).start()
    time.sleep(10 * PERIOD_S)
    assert watch.stop()
    assert master.calls >= 3 and master.connections == master.calls


def test_master_slower_than_lost_after_but_answering_is_not_lost(master):
    # rosmaster on a loaded machine once took more than 1 s (lost_after_s) to answer: it
    # has the request, so the watch waits up to slow_after_s (default 2 x lost_after_s;
    # 3 x here, for a margin on a loaded machine) for it
    master.delay_s = 1.5 * LOST_AFTER_S
    rec = Recorder()
    watch = _watch(master.uri, rec, slow_after_s=3 * LOST_AFTER_S).start()
    time.sleep(4 * LOST_AFTER_S)
    assert watch.stop(timeout_s=2.0)
    assert rec.calls == []
    assert master.calls >= 2


def test_stopped_master_is_reported_once_in_time():
    m = FakeMaster()
    rec = Recorder()
    watch = _watch(m.uri, rec).start()
    time.sleep(3 * PERIOD_S)
    assert m.calls >= 1
    m.stop()
    assert rec.called.wait(LOST_AFTER_S + PERIOD_S + MARGIN_S)
    # counted from the last answer (not from stop(), which waits for the server's loop):
    # lost once no answer came for lost_after_s, found at the next ping
    delay_s = rec.calls[0][0] - m.last_answer_t
    assert LOST_AFTER_S <= delay_s <= LOST_AFTER_S + PERIOD_S + MARGIN_S
    time.sleep(2 * LOST_AFTER_S)
    assert len(rec.calls) == 1                  # once, and the thread has ended
    assert not watch.running
    reason = rec.calls[0][1]
    assert m.uri in reason and 'lost' in reason and 'ConnectionRefusedError' in reason
    assert watch.lost_reason == reason


def test_hanging_master_is_reported(master):
    rec = Recorder()
    watch = _watch(master.uri, rec).start()
    time.sleep(3 * PERIOD_S)
    master.hang = True
    t_hang = time.monotonic()
    bound_s = watch.slow_after_s + PERIOD_S + watch.timeout_s + MARGIN_S
    assert rec.called.wait(bound_s)
    assert rec.calls[0][0] - t_hang <= bound_s
    # it had the request: a slow master gets slow_after_s from its last answer, not less
    assert rec.calls[0][0] - master.last_answer_t >= watch.slow_after_s
    assert 'timed out (the request was sent: no answer)' in rec.calls[0][1]
    time.sleep(LOST_AFTER_S)
    assert len(rec.calls) == 1


class RawServer:
    """A TCP listener on 127.0.0.1 that accepts and then either holds every connection
    without a byte (``hang``) or sends ``reply`` and closes it."""

    def __init__(self, reply=None):
        self.reply = reply
        self.sock = socket.create_server(('127.0.0.1', 0))
        self.sock.settimeout(0.1)
        self.uri = f'http://127.0.0.1:{self.sock.getsockname()[1]}/'
        self.accepted = []
        self.done = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while not self.done.is_set():
            try:
                conn, _ = self.sock.accept()
            except socket.timeout:
                continue
            self.accepted.append(conn)
            if self.reply is not None:
                try:
                    conn.settimeout(1.0)
                    conn.recv(65536)
                    conn.sendall(self.reply)
                except OSError:
                    pass
                conn.close()

    def close(self):
        self.done.set()
        self.thread.join(1.0)
        for c in self.accepted:
            c.close()
        self.sock.close()


@pytest.mark.parametrize('reply, words', [
    (None, 'timed out'),                                                  # accepts, silent
    (b'HTTP/1.0 200 OK\r\nContent-Type: text/xml\r\n\r\nnot xml', 'Error'),   # not XML-RPC
    (b'garbage\r\n\r\n', 'BadStatusLine'),                                # not HTTP
])
def test_server_that_is_not_a_working_master_is_reported(reply, words):
    server = RawServer(reply)
    try:
        rec = Recorder()
        t0 = time.monotonic()
        watch = _watch(server.uri, rec).start()
        limit_s = watch.slow_after_s if reply is None else watch.lost_after_s
        bound_s = limit_s + PERIOD_S + watch.timeout_s + MARGIN_S
        assert rec.called.wait(bound_s)
        assert rec.calls[0][0] - t0 <= bound_s
        assert words in rec.calls[0][1]
        assert server.accepted                      # it did connect
        assert watch.master_pid is None
    finally:
        server.close()


def test_restarted_master_is_reported(master):
    rec = Recorder()
    watch = _watch(master.uri, rec).start()
    time.sleep(3 * PERIOD_S)
    master.pid = 4343                       # a new master on the same port
    assert rec.called.wait(PERIOD_S + MARGIN_S)
    assert 'restarted (pid 4242 -> 4343)' in rec.calls[0][1]
    time.sleep(3 * PERIOD_S)
    assert len(rec.calls) == 1 and not watch.running


def test_stop_is_prompt_and_silences(master):
    rec = Recorder()
    watch = _watch(master.uri, rec, period_s=5.0, lost_after_s=5.0).start()
    time.sleep(0.3)                         # first ping done, now in its 5 s wait
    t0 = time.monotonic()
    assert watch.stop()
    assert time.monotonic() - t0 < 1.0      # not the rest of the 5 s period
    master.stop()
    time.sleep(0.3)
    assert rec.calls == []


def test_stop_before_loss_prevents_the_call():
    m = FakeMaster()
    rec = Recorder()
    watch = _watch(m.uri, rec).start()
    time.sleep(2 * PERIOD_S)
    m.stop()
    assert watch.stop()
    time.sleep(LOST_AFTER_S + 2 * PERIOD_S)
    assert rec.calls == []


@pytest.mark.parametrize('kw, name', [
    (dict(period_s=0), 'period_s'),
    (dict(period_s=-0.25), 'period_s'),
    (dict(period_s=float('nan')), 'period_s'),
    (dict(period_s=float('inf')), 'period_s'),
    (dict(period_s=True), 'period_s'),
    (dict(period_s='0.25'), 'period_s'),
    (dict(lost_after_s=0), 'lost_after_s'),
    (dict(period_s=0.5, lost_after_s=0.4), 'lost_after_s must be >= period_s'),
    (dict(timeout_s=0), 'timeout_s'),
    (dict(slow_after_s=0), 'slow_after_s'),
    (dict(lost_after_s=1.0, slow_after_s=0.5), 'slow_after_s must be >= lost_after_s'),
    (dict(master_uri='localhost:11311'), 'master_uri'),
    (dict(master_uri='https://localhost:11311/'), 'master_uri'),
    (dict(master_uri=None), 'master_uri'),
    (dict(caller_id=''), 'caller_id'),
    (dict(on_lost=None), 'on_lost'),
])
def test_invalid_arguments_name_the_argument(kw, name):
    args = dict(master_uri='http://localhost:11311/', caller_id='/n', on_lost=print)
    args.update(kw)
    with pytest.raises(ValueError, match=name):
        MasterWatch(args.pop('master_uri'), args.pop('caller_id'), args.pop('on_lost'),
                    **args)


def test_default_timing():
    watch = MasterWatch('http://localhost:11311/', '/n', print)
    assert (watch.period_s, watch.lost_after_s, watch.timeout_s) == (0.25, 1.0, 0.25)
    assert watch.slow_after_s == 2.0
    assert not watch.running


def _params(**values):
    return Params(lambda name, default: values.get(name, default))


def test_from_params(master):
    assert from_params(_params(master_lost_after_s=0), master.uri, '/test_node', print) is None
    watch = from_params(_params(), master.uri, '/test_node', print)
    try:
        assert watch.running and watch.lost_after_s == 1.0 and watch.period_s == 0.25
    finally:
        assert watch.stop()
    watch = from_params(_params(master_lost_after_s=3), master.uri, '/test_node', print)
    assert watch.lost_after_s == 3.0
    assert watch.stop()


@pytest.mark.parametrize('value, words', [
    (-1.0, r'~master_lost_after_s must be a finite number >= 0, got -1.0'),
    ('1.0', r"~master_lost_after_s must be a finite number >= 0, got '1.0'"),
    (0.1, r'~master_lost_after_s must be 0 \(off\) or >= the ping period 0.25 s, got 0.1'),
])
def test_from_params_refuses_bad_values(value, words):
    with pytest.raises(ParamError, match=words):
        from_params(_params(master_lost_after_s=value), 'http://localhost:11311/', '/n', print)


# node_watch in a child process (it ends the process with os._exit). Its ``ros`` is a small
# namespace that runs the shutdown hooks like rospy and then, like rospy's unregistering
# from a master that accepts connections and never answers, hangs; so does its logerr
# after printing, as rospy's does (it asks that master for a parameter). With argument
# ``hang_hook`` the node's own hook hangs too, after commanding zero.
CHILD = textwrap.dedent('''
    import sys, threading, time, types
    from p2p_nav_runtime.master_watch import node_watch
    def say(line):                        # one write per line: threads print
        sys.stdout.write(line + '\\n')
        sys.stdout.flush()
    hooks = []
    def signal_shutdown(reason):
        say(f"shutdown {'lost' in reason and 'timed out' in reason}")
        for h in hooks:
            h()
        threading.Event().wait()
    def logerr(msg):
        say('logerr')
        threading.Event().wait()
    def node_hook():
        say('node hook: zero')
        if sys.argv[2] == 'hang_hook':
            threading.Event().wait()
    ros = types.SimpleNamespace(
        get_name=lambda: '/test_node', signal_shutdown=signal_shutdown, logerr=logerr,
        on_shutdown=hooks.append,
        get_param=lambda name, default: {'~master_lost_after_s': 0.5}.get(name, default))
    ros.on_shutdown(node_hook)
    watch, hook = node_watch(ros, sys.argv[1], period_s=0.1, exit_after_s=0.6, flush_s=0.1)
    ros.on_shutdown(hook)
    watch.start()
    say(f'watching {watch.lost_after_s} {time.monotonic()}')
    time.sleep(30)
''')


@pytest.mark.parametrize('mode, low_s, high_s', [
    # the server has the request and never answers: lost after slow_after_s, 2 x 0.5 s (+
    # one period and one 0.1 s ping timeout), then 0.1 s flush and at most 0.1 s for the
    # log line
    ('', 1.0, 1.0 + 0.1 + 0.1 + 0.2),
    # the node's hook hangs: the exit deadline, 0.6 s after the loss was noticed
    ('hang_hook', 1.0 + 0.6, 1.0 + 0.1 + 0.1 + 0.6),
])
def test_node_watch_ends_the_process_after_the_hooks(mode, low_s, high_s):
    server = RawServer()                    # accepts, never answers
    try:
        proc = subprocess.run([sys.executable, '-c', CHILD, server.uri, mode or '-'],
                              capture_output=True, text=True, timeout=20,
                              env=dict(os.environ))
        t_end = time.monotonic()            # CLOCK_MONOTONIC: the same in the child
    finally:
        server.close()
    assert proc.returncode == EXIT_CODE_MASTER_LOST, proc.stderr
    lines = proc.stdout.splitlines()
    words = lines[0].split()
    assert words[:2] == ['watching', '0.5']
    assert sorted(lines[1:]) == ['logerr', 'node hook: zero', 'shutdown True']
    assert lines.index('shutdown True') < lines.index('node hook: zero')
    run_s = t_end - float(words[2])
    assert low_s - 0.05 <= run_s <= high_s + MARGIN_S


def test_node_watch_disabled_and_stopped_by_another_shutdown(master):
    values = {'~master_lost_after_s': 0.0}
    ros = _Ros(values)
    assert node_watch(ros, master.uri) == (None, None)
    values['~master_lost_after_s'] = 1.0
    watch, hook = node_watch(ros, master.uri)
    assert not watch.running                # the caller starts it, once it has the hook
    watch.start()
    assert watch.running
    hook()                                  # rospy shutting down for another reason
    time.sleep(0.3)
    assert not watch.running
    assert watch.lost_reason is None


class _Ros:
    def __init__(self, values):
        self._values = values

    def get_name(self):
        return '/test_node'

    def get_param(self, name, default):
        return self._values.get(name, default)

    def logerr(self, msg):
        raise AssertionError(f'unexpected logerr {msg}')

    def signal_shutdown(self, reason):
        raise AssertionError(f'unexpected shutdown {reason}')


def test_master_answers_while_it_runs_and_not_once_it_is_gone():
    m = FakeMaster()
    assert master_answers(m.uri, '/test_node') is True
    m.stop()
    assert master_answers(m.uri, '/test_node') is False
