"""Fault tests (no ROS master) of reach_rs_driver.link, issue 7: a LinkReader with the
shipped defaults (the node's ~params) against a loopback NMEA server in this file that
can close, reset, go silent or go away.

  1. a silent link (accepted, nothing sent, never closed) is noticed within 2 s;
  2. data resumes within 5 s of a killed server's return (the server comes back just
     after a refused attempt, the worst moment: the reader then waits a whole back-off);
  3. 20 drop cycles of every kind: the reader thread survives and delivers lines after
     each, no file descriptor leaks, no busy loop while the server is away.
Each requirement is measured over 20 trials and the worst one is asserted; the figures
are printed (pytest -s shows them). Trials of 1 and 2 run in parallel, each with its own
server and reader, to keep the file well under a minute.
"""
import errno
import os
import random
import select
import socket
import struct
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import pytest

from reach_rs_driver.link import (DEFAULT_INITIAL_BACKOFF_S, DEFAULT_READ_TIMEOUT_S,
                                  DEFAULT_RECONNECT_MAX_BACKOFF_S, LinkClosed, LinkReader,
                                  TcpTransport)

TRIALS = 20
SILENT_NOTICE_MAX_S = 2.0   # issue 7: a silent link is noticed within 2 s
RESUME_MAX_S = 5.0          # issue 7: data within 5 s of the server's return
CPU_FRACTION_MAX = 0.10     # issue 7: CPU time / wall time while the server is away
ABSENT_S = 2.5              # how long the server stays away in the drop cycles
LINE_PERIOD_S = 0.05        # the server sends a line every 50 ms while streaming
WAIT_S = 20.0               # upper bound of every wait; never a timing assertion


def wait_until(pred, what, timeout_s=WAIT_S):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if pred():
            return
        time.sleep(0.01)
    raise AssertionError(f'timed out waiting for {what}')


def open_fds():
    return len(os.listdir('/proc/self/fd'))


def listen_on(port):
    """A listening socket on 127.0.0.1:``port`` (0: a free one). Re-binding the port of a
    server that just went away retries a moment on EADDRINUSE."""
    deadline = time.monotonic() + 2.0
    while True:
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind(('127.0.0.1', port))
            sock.listen(8)
            return sock
        except OSError as e:
            sock.close()
            if port == 0 or e.errno != errno.EADDRINUSE or time.monotonic() > deadline:
                raise
            time.sleep(0.01)


class Peer:
    """One accepted connection, served by its own thread: a line every LINE_PERIOD_S
    (``$GPTXT,<tag>,<n>*00``) unless ``silent``; notices when the client closes it."""

    _tags = iter(range(1, 1 << 30))
    _tags_lock = threading.Lock()

    def __init__(self, sock, silent):
        with Peer._tags_lock:
            self.tag = next(Peer._tags)
        self.sock = sock
        self.silent = silent
        self.accepted_at = time.monotonic()
        self.last_sent_at = None
        self.eof_at = None          # when the client closed it
        self._end = None            # 'close' (FIN) or 'reset' (RST), asked for by the test
        self.ended = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def line_prefix(self):
        return b'$GPTXT,%d,' % self.tag

    def _run(self):
        n = 0
        try:
            while self._end is None:
                readable, _, _ = select.select([self.sock], [], [], LINE_PERIOD_S)
                if readable:
                    try:
                        data = self.sock.recv(4096)
                    except OSError:
                        data = b''
                    if not data:
                        self.eof_at = time.monotonic()
                        return
                elif not self.silent:
                    try:
                        self.sock.sendall(b'$GPTXT,%d,%d*00\r\n' % (self.tag, n))
                    except OSError:
                        self.eof_at = time.monotonic()
                        return
                    self.last_sent_at = time.monotonic()
                    n += 1
            if self._end == 'reset':
                # SO_LINGER on, 0 s: close() sends RST instead of FIN
                self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER,
                                     struct.pack('ii', 1, 0))
        finally:
            self.sock.close()
            self.ended.set()

    def end(self, how):
        """Close ('close': FIN) or reset ('reset': RST) the connection, and wait for it."""
        self._end = how
        assert self.ended.wait(WAIT_S), 'a server connection did not end'
        self._thread.join(WAIT_S)


class NmeaServer:
    """A loopback NMEA server: accepts every connection and serves it with a Peer."""

    def __init__(self, port=0, silent=False):
        self.listener = listen_on(port)
        self.port = self.listener.getsockname()[1]
        self.listening_at = time.monotonic()
        self.silent = silent        # new connections get no data
        self.peers = []
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._accept_loop, daemon=True)
        self._thread.start()

    def _accept_loop(self):
        while True:
            try:
                sock, _ = self.listener.accept()
            except OSError:
                return              # the listener was shut down (kill)
            peer = Peer(sock, self.silent)
            with self._lock:
                self.peers.append(peer)

    def peer_list(self):
        with self._lock:
            return list(self.peers)

    def live_peers(self):
        return [p for p in self.peer_list() if not p.ended.is_set()]

    def drop_connections(self, how):
        for peer in self.live_peers():
            peer.end(how)

    def kill(self, how='reset'):
        """The server process dies: the listening socket goes (connection refused from
        now on), then every connection is closed or reset."""
        try:
            self.listener.shutdown(socket.SHUT_RDWR)   # wakes the blocked accept()
        except OSError:
            pass
        self.listener.close()
        self._thread.join(WAIT_S)
        assert not self._thread.is_alive(), 'the accept thread did not end'
        self.drop_connections(how)


class Client:
    """A LinkReader with the defaults of link.py (= the node's ~params) on 127.0.0.1:port,
    recording lines and link events with their monotonic times."""

    def __init__(self, port):
        self._lock = threading.Lock()
        self.lines = []     # (t, line)
        self.events = []    # (t, kind, text)
        self.reader = LinkReader(TcpTransport('127.0.0.1', port), self._on_lines,
                                 self._on_event)
        self.reader.start()

    def _on_lines(self, lines):
        t = time.monotonic()
        with self._lock:
            self.lines.extend((t, line) for line in lines)

    def _on_event(self, kind, text):
        t = time.monotonic()
        with self._lock:
            self.events.append((t, kind, text))

    def first_line_from(self, peer):
        """Time of the first line received from ``peer``, or None."""
        prefix = peer.line_prefix()
        with self._lock:
            return next((t for t, line in self.lines if line.startswith(prefix)), None)

    def event_times(self, kind, after=float('-inf')):
        with self._lock:
            return [t for t, k, _ in self.events if k == kind and t > after]

    def events_of(self, kind):
        with self._lock:
            return [(t, text) for t, k, text in self.events if k == kind]

    def stop(self):
        assert self.reader.stop(WAIT_S), 'the reader thread did not stop'


def in_parallel(trial, n):
    with ThreadPoolExecutor(max_workers=n) as pool:
        return [f.result() for f in [pool.submit(trial, i) for i in range(n)]]


def test_defaults_are_the_ones_these_figures_are_for():
    # the bounds below hold for these defaults (and docs/interfaces.md lists them)
    assert DEFAULT_READ_TIMEOUT_S == 1.0
    assert DEFAULT_INITIAL_BACKOFF_S == 0.25
    assert DEFAULT_RECONNECT_MAX_BACKOFF_S == 2.0


def test_silent_link_is_noticed_and_reopened():
    def trial(i):
        server = NmeaServer(silent=True)
        client = Client(server.port)
        try:
            # noticed = reported ('lost', silence) and closed (the server sees EOF), then
            # re-opened (a second connection)
            wait_until(lambda: len(server.peer_list()) >= 2, 'the silent link re-opened')
            first = server.peer_list()[0]
            wait_until(lambda: first.eof_at is not None, 'the silent link closed')
            lost = client.events_of('lost')
            assert lost and 'no data' in lost[0][1], lost
            # the silence starts when the connection exists: the earlier of the two ends
            t0 = min(first.accepted_at, client.event_times('connected')[0])
            return lost[0][0] - t0, first.eof_at - t0
        finally:
            client.stop()
            server.kill()

    results = in_parallel(trial, TRIALS)
    reported = [r for r, _ in results]
    closed = [c for _, c in results]
    print(f'\nsilent link, {TRIALS} trials: reported after {min(reported):.3f}..'
          f'{max(reported):.3f} s, closed after {min(closed):.3f}..{max(closed):.3f} s '
          f'(read timeout {DEFAULT_READ_TIMEOUT_S} s)')
    assert max(reported + closed) <= SILENT_NOTICE_MAX_S
    # and not before the read timeout: silence, not some other error, closed it
    assert min(reported) >= DEFAULT_READ_TIMEOUT_S - 0.05


def test_data_resumes_after_the_server_returns():
    def trial(i):
        rng = random.Random(700 + i)
        server = NmeaServer()
        port = server.port
        client = Client(port)
        try:
            wait_until(lambda: server.peer_list() and
                       client.first_line_from(server.peer_list()[0]) is not None,
                       'the first lines')
            killed_at = time.monotonic()
            server.kill('reset' if i % 2 else 'close')
            # come back just after the n-th refused attempt (n = 1..5: the back-off then
            # is 0.5, 1, 2, 2, 2 s, capped from n = 3): the reader waits that whole step
            n = 1 + i % 5
            wait_until(lambda: len(client.event_times('open_failed', killed_at)) >= n,
                       f'{n} refused attempts')
            time.sleep(rng.uniform(0.0, 0.05))
            server = NmeaServer(port)
            wait_until(lambda: server.peer_list() and
                       client.first_line_from(server.peer_list()[0]) is not None,
                       'lines from the server that came back', timeout_s=WAIT_S)
            assert client.reader.is_alive()
            return client.first_line_from(server.peer_list()[0]) - server.listening_at
        finally:
            client.stop()
            server.kill()

    resumed = in_parallel(trial, TRIALS)
    print(f'\nserver killed and back, {TRIALS} trials: data {min(resumed):.3f}..'
          f'{max(resumed):.3f} s after its return '
          f'(back-off cap {DEFAULT_RECONNECT_MAX_BACKOFF_S} s)')
    assert max(resumed) <= RESUME_MAX_S


def test_twenty_drop_cycles_no_crash_no_fd_leak_no_busy_loop():
    modes = ['close', 'reset', 'silent', 'absent'] * (TRIALS // 4)
    random.Random(7).shuffle(modes)
    fds_at_start = open_fds()
    server = NmeaServer()
    port = server.port
    client = Client(port)
    silent_noticed, resumed, cpu_fractions, attempts_away = [], [], [], []
    try:
        current = None

        def new_peer_delivered():
            nonlocal current
            peers = server.live_peers()
            if peers and peers[-1] is not current and client.first_line_from(peers[-1]):
                current = peers[-1]
                return True
            return False

        wait_until(new_peer_delivered, 'the first lines')
        # Counted in the same state as at the end (the listener, one served connection,
        # the reader's socket), after one whole connect so one-off lazy opens are in it.
        fds_before = open_fds()
        for cycle, mode in enumerate(modes):
            if mode in ('close', 'reset'):
                current.end(mode)
            elif mode == 'silent':
                current.silent = True
                wait_until(lambda: current.eof_at is not None, 'the silent link closed')
                silent_noticed.append(current.eof_at - current.last_sent_at)
            else:   # absent: the server dies, is away for ABSENT_S, comes back
                killed_at = time.monotonic()
                server.kill('reset')
                wait_until(lambda: client.event_times('open_failed', killed_at),
                           'a refused attempt')
                wall0, cpu0 = time.monotonic(), time.process_time()
                time.sleep(ABSENT_S)
                cpu_fractions.append((time.process_time() - cpu0) /
                                     (time.monotonic() - wall0))
                attempts_away.append(len(client.event_times('open_failed', killed_at)))
                server = NmeaServer(port)
            wait_until(new_peer_delivered, f'lines after cycle {cycle} ({mode})')
            if mode == 'absent':
                resumed.append(client.first_line_from(current) - server.listening_at)
            assert client.reader.is_alive(), f'reader thread died in cycle {cycle} ({mode})'
        for peer in server.peer_list():
            if peer is not current:
                assert peer.ended.wait(WAIT_S)
        fds_after = open_fds()
    finally:
        client.stop()
        server.kill()
    fds_at_end = open_fds()
    print(f'\n{len(modes)} drop cycles ({", ".join(modes)}): {client.reader.connections} '
          f'connections; fds {fds_before} -> {fds_after} while connected, '
          f'{fds_at_start} -> {fds_at_end} with nothing open; silent noticed after '
          f'{max(silent_noticed):.3f} s at worst; away {ABSENT_S} s: CPU '
          f'{100 * max(cpu_fractions):.2f} % of wall at worst, {max(attempts_away)} '
          f'attempts at most, data {max(resumed):.3f} s after the return at worst')
    assert client.reader.connections == 1 + len(modes)
    # The counts compare the same state, so a leak of one descriptor per cycle of a kind
    # shows as +5 or more. The +2 allow for one-off descriptors something else in the
    # process may open meanwhile (pytest, an import), which no cycle opens again.
    assert fds_after <= fds_before + 2
    assert fds_at_end <= fds_at_start + 2
    assert max(silent_noticed) <= SILENT_NOTICE_MAX_S
    assert max(resumed) <= RESUME_MAX_S
    assert max(cpu_fractions) < CPU_FRACTION_MAX
    # with the back-off (0.25 s doubling) at most a handful of attempts; a busy loop
    # would make thousands
    assert max(attempts_away) <= ABSENT_S / DEFAULT_INITIAL_BACKOFF_S + 1


def free_even_port():
    """A free port with an even number: Linux picks even source ports for connect(), so
    dialling an even local port where nothing listens can connect to itself."""
    for _ in range(100):
        with socket.socket() as probe:
            probe.bind(('127.0.0.1', 0))
            port = probe.getsockname()[1] & ~1
        try:
            listen_on(port).close()
        except OSError:
            continue
        return port
    raise AssertionError('no free even port')


def test_dialling_an_empty_local_port_never_yields_a_self_connected_socket():
    port = free_even_port()
    transport = TcpTransport('127.0.0.1', port)
    fds_before = open_fds()
    self_connects = refused = 0
    deadline = time.monotonic() + 5.0
    while not self_connects and time.monotonic() < deadline:
        try:
            transport.open()
        except LinkClosed as e:
            assert 'itself' in str(e), e
            self_connects += 1
        except ConnectionRefusedError:
            refused += 1
        else:
            transport.close()
            pytest.fail(f'open() gave a socket although nothing listens on {port}')
    if not self_connects:
        pytest.skip(f'the kernel did not pick port {port} as the source in {refused} '
                    f'attempts: nothing to check')
    print(f'\nself-connect to port {port} refused after {refused} refused attempts')
    assert open_fds() == fds_before     # every failed attempt closed its socket
    listen_on(port).close()             # and the port is free for the server to return
