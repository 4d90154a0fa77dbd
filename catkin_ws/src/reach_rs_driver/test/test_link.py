"""Unit tests (no ROS master) of reach_rs_driver.link: back-off, the reader thread with a
scripted transport, and the TCP transport against a loopback socket."""
import socket
import threading
import time

import pytest

from reach_rs_driver.link import (LinkClosed, LinkReader, LinkSilent,
                                  SerialTransport, TcpTransport)

WAIT_S = 10.0   # upper bound of every wait; never a timing assertion


def wait_until(pred, what):
    deadline = time.monotonic() + WAIT_S
    while time.monotonic() < deadline:
        if pred():
            return
        time.sleep(0.01)
    raise AssertionError(f'timed out waiting for {what}')


class ScriptedTransport:
    """open() and read() follow a script: each open pops an item of ``opens`` (None = ok,
    an exception = fail), each read an item of the current connection's reads (bytes or
    an exception). A connection whose reads are used up is closed by the peer, except
    the last one: then ``done`` is set and reads block until close()."""

    def __init__(self, opens, reads):
        self.opens = list(opens)
        self.reads = [list(r) for r in reads]
        self.current = None
        self.open_calls = 0
        self.close_calls = 0
        self.done = threading.Event()
        self._closed = threading.Event()

    def describe(self):
        return 'scripted'

    def open(self):
        self.open_calls += 1
        if not self.opens:
            self.done.set()
            raise LinkClosed('script over')
        item = self.opens.pop(0)
        if item is not None:
            raise item
        self.current = self.reads.pop(0)
        self._closed.clear()

    def read(self):
        if self.current:
            item = self.current.pop(0)
            if isinstance(item, Exception):
                raise item
            return item
        if self.reads:
            raise LinkClosed('end of this scripted connection')
        self.done.set()
        self._closed.wait()
        raise LinkClosed('closed')

    def close(self):
        self.close_calls += 1
        self._closed.set()


def run_reader(transport, max_backoff_s=0.04):
    got, events = [], []
    reader = LinkReader(transport, got.extend, lambda k, t: events.append(k),
                        reconnect_max_backoff_s=max_backoff_s, initial_backoff_s=0.01)
    reader.start()
    wait_until(transport.done.is_set, 'the end of the script')
    assert reader.stop()
    return reader, got, events


def test_reader_reassembles_and_reconnects():
    t = ScriptedTransport(
        opens=[OSError('refused'), OSError('refused'), None, None, None],
        reads=[[b'$A*00\r\n$B', b'*00\r\n$PART'], [LinkSilent('silent')],
               [b'IAL*00\r\n', b'$C*00\n']])
    reader, got, events = run_reader(t)
    # '$PART' from the first connection must not be glued to 'IAL*00' of the third
    assert got == [b'$A*00', b'$B*00', b'IAL*00', b'$C*00']
    assert events == ['open_failed', 'open_failed', 'connected', 'lost', 'connected', 'lost',
                      'connected']
    assert reader.connections == 3
    # back-off: 0.01, 0.02 (refused twice); first link had data -> reset: 0.01; the silent
    # link had none: 0.02; the third had data (reset) and is then stopped
    assert reader.delays == [0.01, 0.02, 0.01, 0.02]


def test_reader_backoff_capped_without_busy_loop():
    t = ScriptedTransport(opens=[OSError('refused')] * 6, reads=[])
    reader, got, events = run_reader(t, max_backoff_s=0.04)
    assert got == []
    assert reader.delays[:6] == [0.01, 0.02, 0.04, 0.04, 0.04, 0.04]
    assert t.open_calls == 7


def test_reader_survives_a_failing_callback():
    t = ScriptedTransport(opens=[None], reads=[[b'$A*00\n', b'$B*00\n']])
    seen, events = [], []

    def on_lines(lines):
        seen.extend(lines)
        if len(seen) == 1:
            raise RuntimeError('boom')

    reader = LinkReader(t, on_lines, lambda k, txt: events.append(k),
                        reconnect_max_backoff_s=0.04, initial_backoff_s=0.01)
    reader.start()
    wait_until(t.done.is_set, 'the end of the script')
    assert reader.stop()
    assert seen == [b'$A*00', b'$B*00']
    assert 'callback_error' in events


@pytest.fixture
def listener():
    s = socket.socket()
    s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    s.bind(('127.0.0.1', 0))
    s.listen(2)
    s.settimeout(WAIT_S)
    yield s
    s.close()


def test_tcp_transport_data_silence_and_close(listener):
    port = listener.getsockname()[1]
    t = TcpTransport('127.0.0.1', port, read_timeout_s=0.2)
    t.open()
    conn, _ = listener.accept()
    conn.sendall(b'$GNGGA,1*00\r\n')
    data = b''
    while len(data) < 13:
        data += t.read()
    assert data == b'$GNGGA,1*00\r\n'
    with pytest.raises(LinkSilent):
        t.read()
    conn.close()
    with pytest.raises(LinkClosed):
        t.read()
    t.close()
    t.close()   # idempotent
    with pytest.raises(LinkClosed):
        t.read()


def test_tcp_reader_end_to_end_and_prompt_stop(listener):
    port = listener.getsockname()[1]
    got = []
    reader = LinkReader(TcpTransport('127.0.0.1', port, read_timeout_s=5.0), got.extend,
                        reconnect_max_backoff_s=0.5)
    reader.start()
    conn, _ = listener.accept()
    for piece in (b'$GNGGA,', b'1*00\r', b'\n$GNRMC,2*00\r\n'):
        conn.sendall(piece)
        time.sleep(0.01)
    wait_until(lambda: len(got) == 2, 'two lines')
    assert got == [b'$GNGGA,1*00', b'$GNRMC,2*00']
    # the server drops: the reader dials again
    conn.close()
    conn2, _ = listener.accept()
    conn2.sendall(b'$X*00\n')
    wait_until(lambda: len(got) == 3, 'a line on the second connection')
    # stop() returns while a 5 s read is blocking: close() unblocks it
    assert reader.stop(timeout_s=WAIT_S)
    conn2.settimeout(WAIT_S)
    assert conn2.recv(10) == b''
    conn2.close()


def test_serial_transport_missing_device_is_a_link_error():
    t = SerialTransport('/dev/does-not-exist-reach', 115200, 0.1)
    with pytest.raises(LinkClosed):
        t.open()
