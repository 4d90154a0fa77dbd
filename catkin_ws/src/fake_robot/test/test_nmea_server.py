"""fake_robot's NMEA TCP server (ROS-free): broadcast, and suspend/resume as a receiver
whose server dies and comes back on the same port (the sim's `disconnect` fault)."""
import socket
import time

import pytest

from fake_robot.nmea_server import NmeaServer


def _client(port):
    c = socket.create_connection(('127.0.0.1', port), timeout=2.0)
    c.settimeout(2.0)
    return c


def _wait_clients(server, n, timeout_s=2.0):
    deadline = time.monotonic() + timeout_s
    while server.n_clients != n and time.monotonic() < deadline:
        time.sleep(0.01)
    assert server.n_clients == n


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
