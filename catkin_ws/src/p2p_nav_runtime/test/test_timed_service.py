"""TimedService: connects in a worker, then calls in the caller's thread with a kernel
timeout on the kept socket; a silent service fails the call after the timeout."""
import socket
import threading
import time

import pytest
import rospy

from p2p_nav_runtime import timed_service
from p2p_nav_runtime.timed_service import ServiceFailed, TimedService


class _Transport:
    """rospy's TCPROSTransport in miniature: send_message, a blocking receive_once (with
    rospy's ``setblocking(1)`` and its error mapping), the socket."""

    def __init__(self, sock, proxy):
        self.socket, self.proxy = sock, proxy

    def send_message(self, req, seq):
        self.proxy.threads.append(threading.get_ident())
        self.socket.sendall(req)

    def receive_once(self):
        self.socket.setblocking(1)
        try:
            data = self.socket.recv(64)
        except OSError as e:
            raise rospy.ServiceException(f'transport error completing service call: {e}') from e
        if not data:
            raise rospy.ServiceException('unable to receive data')
        return [data]


class _Proxy:
    """rospy's persistent ServiceProxy in miniature: ``call`` sends on the kept transport
    and blocks until the answer (it cannot time out)."""

    made = []

    def __init__(self, name, srv_type, persistent):
        assert persistent
        self.client, self.server = socket.socketpair()
        self.transport = _Transport(self.client, self)
        self.threads = []
        self.seq = 0
        self.closed = False
        _Proxy.made.append(self)

    def call(self, req):
        self.seq += 1
        self.transport.send_message(req, self.seq)
        return self.transport.receive_once()[0]

    def close(self):
        self.closed = True
        self.client.close()
        self.server.close()


def _answer(proxy, n, delay_s=0.0):
    """Answer the next ``n`` requests on ``proxy``'s server side, each after ``delay_s``."""
    def run():
        for _ in range(n):
            req = proxy.server.recv(64)
            time.sleep(delay_s)
            proxy.server.sendall(b're:' + req)
    t = threading.Thread(target=run, daemon=True)
    t.start()
    return t


@pytest.fixture
def service(monkeypatch):
    _Proxy.made.clear()
    monkeypatch.setattr(timed_service.rospy, 'ServiceProxy', _Proxy)
    svc = TimedService('Angle', object, 0.2)
    yield svc
    svc.close()


def _first_proxy(svc, answers):
    """Make the first call (which creates the proxy) answer: the proxy exists only once the
    call started, so answer from a thread that waits for it."""
    before = len(_Proxy.made)

    def answer_when_made():
        while len(_Proxy.made) == before:
            time.sleep(0.001)
        _answer(_Proxy.made[-1], answers).join()
    t = threading.Thread(target=answer_when_made, daemon=True)
    t.start()
    return t


def test_the_first_call_connects_in_the_worker_later_calls_run_in_the_callers_thread(service):
    _first_proxy(service, 3)
    assert service.call(b'a') == b're:a'
    proxy = _Proxy.made[-1]
    assert service.call(b'b') == b're:b'
    assert service.call(b'c') == b're:c'
    me = threading.get_ident()
    assert proxy.threads[0] != me                   # connecting: in the worker
    assert proxy.threads[1:] == [me, me]            # connected: no hop


def test_a_silent_service_fails_the_direct_call_after_the_timeout_and_reconnects(service):
    _first_proxy(service, 1)
    service.call(b'a')
    proxy = _Proxy.made[-1]
    start = time.monotonic()
    with pytest.raises(ServiceFailed, match='no answer within 0.2 s'):
        service.call(b'b')                          # nobody answers
    took = time.monotonic() - start
    assert 0.15 <= took < 1.0
    assert proxy.closed
    _first_proxy(service, 1)
    assert service.call(b'c') == b're:c'            # a new connection, through the worker
    assert len(_Proxy.made) == 2


def test_a_late_answer_within_the_timeout_is_taken(service):
    _first_proxy(service, 1)
    service.call(b'a')
    _answer(_Proxy.made[-1], 1, delay_s=0.05)
    assert service.call(b'b') == b're:b'


def test_an_error_is_a_service_failure_that_names_the_service(service):
    _first_proxy(service, 1)
    service.call(b'a')
    _Proxy.made[-1].server.close()                  # the server went away
    with pytest.raises(ServiceFailed, match='^Angle: '):
        service.call(b'b')


def test_after_close_calls_fail(service):
    service.close()
    with pytest.raises(ServiceFailed, match='closed'):
        service.call(b'a')
