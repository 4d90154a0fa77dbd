"""Unit tests of ntrip_client.link against the fake caster and receiver (ROS-free).

Each waits with a bound (never an exact timing): at most WAIT_S for what must happen.
"""
import socket
import threading
import time

import pytest

from ntrip_client.link import CasterLink, OutputLink, SerialOutput, TcpOutput
from p2p_nav_core.ntrip import client, rtcm
from p2p_nav_testing.descriptors import FD_SETSIZE, above_fd_setsize
from p2p_nav_testing.ntrip_fakes import FakeCaster, FakeReceiver

WAIT_S = 10.0
GGA = client.gga_from_fix(1534241730.2, 50.98244959, 3.77793531, 58.2, 0)


def wait_for(pred, what):
    deadline = time.monotonic() + WAIT_S
    while time.monotonic() < deadline:
        if pred():
            return
        time.sleep(0.02)
    pytest.fail(f'timed out waiting for {what}')


class Events:
    def __init__(self):
        self.lock = threading.Lock()
        self.items = []

    def __call__(self, kind, text):
        with self.lock:
            self.items.append((kind, text))

    def kinds(self):
        with self.lock:
            return [k for k, _ in self.items]

    def texts(self, kind):
        with self.lock:
            return [t for k, t in self.items if k == kind]


@pytest.fixture
def rig(request):
    """Caster, receiver, output link and a factory of caster links; all stopped after."""
    started = []

    def make(version, mount='MOUNT', user='rover', password='secret', wait_for_gga=True,
             caster_kwargs=None, wrap=None):
        # wrap(forward): the link's on_frames instead of forward, set before the start
        caster = FakeCaster('MOUNT', 'rover', 'secret', rate_hz=10.0, wait_for_gga=wait_for_gga,
                            **(caster_kwargs or {})).start()
        receiver = FakeReceiver().start()
        out_events, events = Events(), Events()
        output = OutputLink(TcpOutput('127.0.0.1', receiver.port, 2.0), out_events,
                            reconnect_max_backoff_s=0.5)
        frames = []
        link = CasterLink('127.0.0.1', caster.port, mount, user, password, version,
                          frames.extend, events, gga_source=lambda: (1, GGA),
                          connect_timeout_s=2.0, read_timeout_s=2.0,
                          reconnect_max_backoff_s=0.5)
        frames_out = frames

        def forward(fs):
            frames_out.extend(fs)
            for f in fs:
                output.write(f.raw)
        link.on_frames = forward if wrap is None else wrap(forward)
        output.start()
        wait_for(lambda: output.connected, 'the output connection')
        link.start()
        started.extend([link, output, caster, receiver])
        return caster, receiver, link, output, frames, events

    yield make
    for thing in started:
        thing.stop()


@pytest.mark.parametrize('version', [1, 2])
def test_frames_reach_the_receiver_and_the_gga_the_caster(rig, version):
    caster, receiver, link, output, frames, events = rig(version)
    wait_for(lambda: len(frames) >= 12, '12 frames')
    assert caster.ggas == [GGA.strip()] and not caster.bad_lines
    line, headers = caster.requests[0]
    assert line == f'GET /MOUNT HTTP/1.{version - 1}'
    assert (headers.get('ntrip-version') == 'Ntrip/2.0') == (version == 2)
    assert caster.answers[0] == ('ICY 200 OK' if version == 1 else 'HTTP/1.1 200 OK')
    wait_for(lambda: output.frames_written >= 12, '12 frames written')
    got = rtcm.RtcmFramer().feed(receiver.data())
    assert len(got) >= 12 and {f.number for f in got} == {1005, 1077}
    assert link.framer.bad_crc == 0     # the chunk framing of v2 was removed
    assert events.kinds()[0] == 'connected'


def test_caster_restart_on_the_same_port_reconnects(rig):
    caster, receiver, link, output, frames, events = rig(2)
    wait_for(lambda: len(frames) >= 5, '5 frames')
    caster.stop()
    wait_for(lambda: 'lost' in events.kinds(), 'the loss of the caster')
    time.sleep(1.0)                          # a few refused attempts, back-off growing
    n = len(frames)
    caster.start()
    wait_for(lambda: len(frames) >= n + 5, '5 more frames after the restart')
    assert link.connections == 2 and caster.streams == 2
    assert max(link.delays) <= 0.5 and 'open_failed' in events.kinds()
    assert len(caster.ggas) == 2         # one per connection


def test_bad_credentials_and_mount_point_are_named(rig):
    _, _, link, _, frames, events = rig(1, password='wrong')
    wait_for(lambda: events.texts('refused'), 'the refusal')
    assert "user 'rover'" in events.texts('refused')[0] and not frames
    _, _, link, _, frames, events = rig(2, mount='NOPE')
    wait_for(lambda: events.texts('refused'), 'the refusal')
    assert "no mount point 'NOPE'" in events.texts('refused')[0]
    wait_for(lambda: len(events.texts('refused')) >= 2, 'a retry')    # it keeps trying


def test_a_callback_that_raises_does_not_end_the_caster_thread(rig):
    """An exception out of on_frames (a bug: the node's log call once raised on an empty
    frame's missing number) ends that connection with the reason, not the thread: the link
    connects again after the back-off and the frames flow."""
    calls = []

    def buggy(forward):
        def on_frames(fs):
            calls.append(len(fs))
            if len(calls) == 1:
                raise TypeError('%d format: a real number is required, not NoneType')
            forward(fs)
        return on_frames
    caster, receiver, link, output, frames, events = rig(2, wrap=buggy)
    wait_for(lambda: len(frames) >= 5, '5 frames after the failed callback')
    assert link.is_alive() and link.connections == 2
    lost = [t for t in events.texts('lost') if 'internal error' in t]
    assert len(lost) == 1, events.items
    assert lost[0].startswith('ntrip://127.0.0.1:') and 'TypeError: %d format' in lost[0]
    assert 'test_link.py:' in lost[0]            # where it was raised


def test_a_callback_that_always_raises_backs_off(rig):
    """A callback that raises on every chunk ends every connection: the waits between them
    grow to the cap (0.5 s here) instead of starting short again at each connection, as
    after a good one, which would hammer the caster."""
    def broken(_forward):
        def on_frames(fs):
            raise ValueError('always')
        return on_frames
    caster, receiver, link, output, frames, events = rig(2, wrap=broken)
    wait_for(lambda: sum('internal error' in t for t in events.texts('lost')) >= 3,
             'three connections ended by the callback')
    assert link.is_alive() and max(link.delays) == 0.5 and not frames


def test_an_event_callback_that_raises_ends_neither_thread():
    """on_event raising (a bug in the node's logging or diagnostics) on every event: the
    output thread still connects and writes, and after the receiver closes it waits out
    the back-off and connects again; the caster thread keeps trying with a growing
    back-off. Each error is counted with its place. Before, the output thread died at its
    first 'connected' event and the caster thread at its first failure."""
    def broken(kind, text):
        raise RuntimeError(f'no {kind}')
    receiver = FakeReceiver().start()
    output = OutputLink(TcpOutput('127.0.0.1', receiver.port, 2.0), broken,
                        reconnect_max_backoff_s=0.5)
    closed = socket.socket()            # a port nothing listens on: every attempt fails
    closed.bind(('127.0.0.1', 0))
    caster = CasterLink('127.0.0.1', closed.getsockname()[1],
                        'MOUNT', 'rover', 'secret', 2, lambda fs: None, broken,
                        connect_timeout_s=0.5, reconnect_max_backoff_s=0.5)
    try:
        output.start()
        caster.start()
        wait_for(lambda: output.connected, 'the output connection')
        frame = rtcm.build_message(1005, 19)
        for _ in range(20):
            output.write(frame)
            time.sleep(0.02)
        wait_for(lambda: output.frames_written >= 5, 'frames written')
        receiver.stop()
        wait_for(lambda: not output.connected, 'the output to notice the close')
        receiver.start()
        wait_for(lambda: output.connections == 2 and output.connected, 'a second connection')
        wait_for(lambda: len(caster.delays) >= 3, 'three caster attempts')
        # connected, lost, connected (the count follows 'connected' a moment later)
        wait_for(lambda: output.event_errors >= 3, 'three event errors counted')
        assert output.is_alive() and caster.is_alive()
        assert caster.event_errors >= 2 and 'no open_failed' in caster.event_error
        assert output.event_error.startswith('RuntimeError: no ') and 'test_link.py:' in \
            output.event_error
        assert max(caster.delays) == 0.5
    finally:
        caster.stop()
        output.stop()
        receiver.stop()
        closed.close()


def test_silent_caster_is_reconnected(rig):
    # wait_for_gga and a link that sends none: the caster accepts and stays silent
    caster, _, link, _, frames, events = rig(1)
    link.gga_source = None
    caster.stop()
    caster.start()
    wait_for(lambda: any('no data for 2 s' in t for t in events.texts('lost')),
             'the silent link to be dropped')


def test_receiver_restart_drops_then_writes_again(rig):
    caster, receiver, link, output, frames, events = rig(1)
    wait_for(lambda: output.frames_written >= 5, '5 frames written')
    receiver.stop()
    wait_for(lambda: not output.connected, 'the output to notice the receiver closed')
    wait_for(lambda: output.frames_dropped >= 3, 'frames dropped while it is down')
    before = output.frames_written
    receiver.start()
    wait_for(lambda: output.frames_written >= before + 5, 'frames written again')
    assert output.connections == 2


def test_tcp_output_above_fd_setsize_writes_and_notices_the_close():
    """A TCP output whose socket is numbered above 1024 writes, and notices a closed
    receiver. select refused such a descriptor: every write ended the connection as an
    internal error (ValueError), and no correction reached the receiver."""
    receiver = output = None
    with above_fd_setsize(skip=pytest.skip):
        try:
            receiver = FakeReceiver().start()
            events = Events()
            output = OutputLink(TcpOutput('127.0.0.1', receiver.port, 2.0), events,
                                reconnect_max_backoff_s=0.5)
            output.start()
            wait_for(lambda: output.connected, 'the output connection')
            assert output.transport._sock.fileno() > FD_SETSIZE
            frame = rtcm.build_message(1005, 19)
            deadline = time.monotonic() + WAIT_S
            while output.frames_written < 5 and time.monotonic() < deadline:
                output.write(frame)
                time.sleep(0.05)
            wait_for(lambda: output.frames_written >= 5, '5 frames written')
            assert not events.texts('lost'), events.texts('lost')
            wait_for(lambda: len(receiver.data()) >= 5 * len(frame), 'the bytes received')
            receiver.stop()
            wait_for(lambda: 'lost' in events.kinds(), 'the output to notice the close')
            assert 'internal error' not in ' '.join(events.texts('lost'))
        finally:
            for thing in (output, receiver):
                if thing is not None:
                    thing.stop()


def test_serial_output_writes_frames_to_a_pseudo_terminal():
    import os
    import tty
    try:
        master, slave = os.openpty()
    except OSError as e:        # a chroot without /dev/pts (fresh_debian.sh); a machine has it
        pytest.skip(f'no pseudo-terminal: {e} (is /dev/pts mounted?)')
    tty.setraw(master)
    out = SerialOutput(os.ttyname(slave), 115200, 1.0)
    try:
        out.open()
        frames = rtcm.build_message(1005, 19) + rtcm.build_message(1077, 200)
        out.write(frames)
        out.poll()                          # never reads: the NMEA is reach_rs_driver's
        got = b''
        deadline = time.monotonic() + WAIT_S
        while len(got) < len(frames) and time.monotonic() < deadline:
            got += os.read(master, 4096)
        assert got == frames
    finally:
        out.close()
        os.close(master)
        os.close(slave)
    with pytest.raises(OSError, match='cannot open'):
        SerialOutput('/dev/nonexistent_ntrip_test', 115200, 1.0).open()
