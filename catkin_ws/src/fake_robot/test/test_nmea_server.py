"""fake_robot's NMEA TCP server (ROS-free): broadcast, and suspend/resume as a receiver
whose server dies and comes back on the same port (the sim's `disconnect` fault)."""
import socket
import time

import pytest

from fake_robot.nmea_server import KEEPALIVE_LINE, NmeaServer, keepalive_due
from p2p_nav_core.nmea.parse import Ignored, parse_sentence
from p2p_nav_testing.descriptors import FD_SETSIZE, above_fd_setsize


def _client(port):
    c = socket.create_connection(('127.0.0.1', port), timeout=2.0)
    c.settimeout(2.0)
    return c


def _wait_clients(server, n, timeout_s=2.0):
    deadline = time.monotonic() + timeout_s
    while server.n_clients != n and time.monotonic() < deadline:
        time.sleep(0.01)
    assert server.n_clients == n


def _wait_live(server, n, timeout_s=2.0):
    """Until live_clients() is ``n`` (a closed client is seen once its FIN arrived)."""
    deadline = time.monotonic() + timeout_s
    while server.live_clients() != n and time.monotonic() < deadline:
        time.sleep(0.01)
    assert server.live_clients() == n


def test_broadcast_suspend_resume_same_port():
    server = NmeaServer('127.0.0.1', 0)
    try:
        port = server.port
        assert port > 0 and server.listening
        c = _client(port)
        _wait_clients(server, 1)
        assert server.broadcast(b'$GNGGA,1*00\r\n') == 1
        assert c.recv(100) == b'$GNGGA,1*00\r\n'

        server.suspend()
        assert not server.listening and server.n_clients == 0
        assert c.recv(100) == b''                       # the connection was closed
        c.close()
        with pytest.raises(ConnectionRefusedError):     # and nobody listens any more
            _client(port)
        assert server.broadcast(b'lost\r\n') == 0
        server.suspend()                                # idempotent

        server.resume()
        assert server.listening and server.port == port
        c2 = _client(port)
        _wait_clients(server, 1)
        assert server.broadcast(b'back\r\n') == 1
        assert c2.recv(100) == b'back\r\n'
        server.resume()                                 # no-op while listening
        assert server.n_clients == 1
        c2.close()
    finally:
        server.close()
    assert not server.listening
    server.resume()                                     # closed for good
    assert not server.listening


def test_live_clients_drops_a_client_that_closed_without_a_send():
    """live_clients() drops a client that closed its end at once, not at a failed send.

    The start gate asks it: a driver that closed the link (its read timeout) must not count.
    A client that sent data (corrections) is alive, and its data stays unread."""
    server = NmeaServer('127.0.0.1', 0)
    try:
        a, b = _client(server.port), _client(server.port)
        _wait_clients(server, 2)
        assert server.live_clients() == 2
        b.sendall(b'\xd3\x00\x00')                      # an RTCM-ish frame to the receiver
        a.close()
        _wait_live(server, 1)
        assert server.n_clients == 1 and server.dropped == 1
        assert server.broadcast(b'$GNTXT*00\r\n') == 1
        assert b.recv(100) == b'$GNTXT*00\r\n'
        b.close()
    finally:
        server.close()
    assert server.live_clients() == 0


def test_live_clients_sees_a_closed_client_above_fd_setsize():
    """live_clients() works for descriptors above select's FD_SETSIZE (1024).

    A process with many files open gets its client sockets numbered above 1024; select
    refused those, and the count fell back to the clients known, closed ones included."""
    server = None
    with above_fd_setsize(skip=pytest.skip):
        try:
            server = NmeaServer('127.0.0.1', 0)
            a, b = _client(server.port), _client(server.port)
            _wait_clients(server, 2)
            assert min(c.fileno() for c in server._clients) > FD_SETSIZE
            assert server.live_clients() == 2
            a.close()
            _wait_live(server, 1)
            assert server.n_clients == 1 and server.dropped == 1
            b.close()
        finally:
            if server is not None:
                server.close()


def test_the_keep_alive_line_is_ignored_by_the_driver():
    """The keep-alive line is a sentence that reach_rs_driver's parser ignores.

    fake_robot sends it when the link is idle (node._keep_gps_link): not rejected (that
    would be a warning), not a fix."""
    line = KEEPALIVE_LINE.decode('ascii')
    assert line.startswith('$GNTXT,') and line.endswith('\r\n')
    assert isinstance(parse_sentence(line.strip()), Ignored)


def test_keep_alive_only_on_an_idle_link_that_is_meant_to_talk():
    """Due after period_s of silence, never in the outage and disconnect faults.

    Those faults are silence on purpose (the driver must notice them); every other state,
    and None before the first plant step, sends sentences, so a silent link there is a
    held clock."""
    for status in (None, 'fix', 'float', 'no_fix', 'empty', 'jump'):
        assert keepalive_due(0.3, status, 0.3)
        assert keepalive_due(5.0, status, 0.3)
        assert not keepalive_due(0.29, status, 0.3)
    for status in ('outage', 'disconnect'):
        assert not keepalive_due(5.0, status, 0.3)


def test_idle_time_restarts_at_every_broadcast():
    """idle_s counts wall time from the last broadcast, with or without clients."""
    server = NmeaServer('127.0.0.1', 0)
    try:
        time.sleep(0.15)
        assert server.idle_s() >= 0.15
        t_before = time.monotonic()
        server.broadcast(KEEPALIVE_LINE)             # no client: still a send of the sim's
        assert server.idle_s() <= time.monotonic() - t_before
        c = _client(server.port)
        _wait_clients(server, 1)
        time.sleep(0.12)
        assert server.idle_s() >= 0.12
        t_before = time.monotonic()
        assert server.broadcast(KEEPALIVE_LINE) == 1
        assert server.idle_s() <= time.monotonic() - t_before
        assert c.recv(256) == KEEPALIVE_LINE
        c.close()
        assert not server.closed
    finally:
        server.close()
    assert server.closed
