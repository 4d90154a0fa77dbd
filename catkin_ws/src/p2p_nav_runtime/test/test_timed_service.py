"""TimedService: connects in a worker, then calls in the caller's thread with a kernel
timeout on the kept socket; a silent service fails the call after the timeout."""
import socket
import threading
import time

import pytest
import rospy
from rospy.exceptions import TransportException, TransportTerminated

from p2p_nav_runtime import timed_service
from p2p_nav_runtime.timed_service import ServiceFailed, TimedService


class _Transport:
    """rospy's TCPROSTransport in miniature: send_message, a blocking receive_once (with
    rospy's ``setblocking(1)``), its own exceptions (TransportTerminated on a closed peer,
    as rospy's recv_buff raises), ``done``, and ``socket`` None once closed."""

    def __init__(self, sock, proxy):
        self.socket, self.proxy = sock, proxy
        self.done = False

    def send_message(self, req, seq):
        self.proxy.threads.append(threading.get_ident())
        try:
            self.socket.sendall(req)
        except OSError as e:
            raise TransportTerminated(str(e)) from e

    def receive_once(self):
        if self.socket is None:
            raise TransportException('connection not initialized')
        self.socket.setblocking(1)
        data = self.socket.recv(64)
        if not data:
            raise TransportTerminated('unable to receive data from sender')
        if data.startswith(b'!'):
            raise rospy.ServiceException('service cannot process request: ' + data[1:].decode())
        return [data]

    def close(self):
        self.done = True
        if self.socket is not None:
            self.socket.close()
        self.socket = None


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
        self.request_class = bytes
        self.closed = False
        _Proxy.made.append(self)

    def call(self, req):
        self.seq += 1
        self.transport.send_message(req, self.seq)
        return self.transport.receive_once()[0]

    def close(self):
        self.closed = True
        self.transport.close()
        self.server.close()


def _answer(n, delay_s=0.0, proxy=None):
    """Answer the next ``n`` requests on ``proxy``'s server side, each after ``delay_s``.

    ``proxy`` None: the next proxy made. The first call creates it, so the thread waits
    for it to exist."""
    before = len(_Proxy.made)

    def run():
        p = proxy
        if p is None:
            while len(_Proxy.made) == before:
                time.sleep(0.001)
            p = _Proxy.made[-1]
        for _ in range(n):
            req = p.server.recv(64)
            time.sleep(delay_s)
            p.server.sendall(b're:' + req)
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


def test_the_first_call_connects_in_the_worker_later_calls_run_in_the_callers_thread(service):
    _answer(3)
    assert service.call(b'a') == b're:a'
    proxy = _Proxy.made[-1]
    assert service.call(b'b') == b're:b'
    assert service.call(b'c') == b're:c'
    me = threading.get_ident()
    assert proxy.threads[0] != me                   # connecting: in the worker
    assert proxy.threads[1:] == [me, me]            # connected: no hop


def test_a_silent_service_fails_the_direct_call_after_the_timeout_and_reconnects(service):
    _answer(1)
    service.call(b'a')
    proxy = _Proxy.made[-1]
    start = time.monotonic()
    with pytest.raises(ServiceFailed, match='no answer within 0.2 s'):
        service.call(b'b')                          # nobody answers
    took = time.monotonic() - start
    assert 0.15 <= took < 1.0
    assert proxy.closed
    _answer(1)
    assert service.call(b'c') == b're:c'            # a new connection, through the worker
    assert len(_Proxy.made) == 2


def test_a_late_answer_within_the_timeout_is_taken(service):
    _answer(1)
    service.call(b'a')
    _answer(1, 0.05, _Proxy.made[-1])
    assert service.call(b'b') == b're:b'


def test_an_error_is_a_service_failure_that_names_the_service(service):
    _answer(1)
    service.call(b'a')
    _Proxy.made[-1].server.close()                  # the server went away
    with pytest.raises(ServiceFailed, match='^Angle: '):
        service.call(b'b')


def test_after_close_calls_fail(service):
    service.close()
    with pytest.raises(ServiceFailed, match='closed'):
        service.call(b'a')


def test_a_restarted_server_fails_the_call_then_the_next_call_reconnects(service):
    """rospy's transport raises TransportTerminated on a closed peer (not a ROSException):
    a ServiceFailed, and the next call connects to the new server."""
    _answer(1)
    service.call(b'a')
    old = _Proxy.made[-1]
    old.server.close()                              # the server process went away
    with pytest.raises(ServiceFailed, match='^Angle: TransportTerminated'):
        service.call(b'b')
    assert old.closed
    _answer(1)
    assert service.call(b'c') == b're:c'
    assert len(_Proxy.made) == 2


def test_an_error_answer_of_the_server_is_a_service_failure(service):
    _answer(1)
    service.call(b'a')
    proxy = _Proxy.made[-1]

    def refuse():
        proxy.server.recv(64)
        proxy.server.sendall(b'!IMU stale')
    threading.Thread(target=refuse, daemon=True).start()
    with pytest.raises(ServiceFailed, match='IMU stale'):
        service.call(b'b')


def test_a_connection_closed_under_the_caller_reconnects(service):
    """close() of the kept transport from elsewhere (socket None): the call connects again
    instead of using it."""
    _answer(1)
    service.call(b'a')
    _Proxy.made[-1].transport.close()
    _answer(1)
    assert service.call(b'b') == b're:b'
    assert len(_Proxy.made) == 2


def test_a_request_of_the_wrong_type_is_refused_before_it_is_sent(service):
    _answer(1)
    service.call(b'a')
    with pytest.raises(TypeError, match='is not a bytes'):
        service.call('not bytes')
    assert _Proxy.made[-1].threads[1:] == []        # nothing sent
