"""The two byte links of ntrip_client, each kept open by its own thread (ROS-free).

:class:`CasterLink` connects to the caster, sends the request, reads the response and the
stream (:mod:`p2p_nav_core.ntrip.client`), frames the RTCM 3
(:mod:`p2p_nav_core.ntrip.rtcm`) and hands every chunk's frames to ``on_frames``. It sends
the latest GGA it is given (``gga_source()`` returns ``(sequence, sentence)`` or None) once
after each connection and again whenever the sequence changes. Any failure (refused,
closed, silent for ``read_timeout_s``, a refusal of the caster, an exception out of a
callback during the session: ``on_frames``, ``gga_source``) closes the socket and it
reconnects after the back-off
(:class:`p2p_nav_core.backoff.Backoff`, reset once a connection delivered a valid frame).

:class:`OutputLink` writes the frames to the receiver: a TCP client or a serial port. Its
thread opens the port with back-off and writes what :meth:`OutputLink.write` queued; while
the port is down, frames are dropped and counted (old corrections are worth nothing: the
receiver wants the newest). Bytes the receiver sends back over TCP are read and discarded,
which is also how a closed connection is noticed; a serial port is only written, so that
reach_rs_driver can read the receiver's NMEA from the same device.

Neither thread ever blocks a ROS callback: the node's callbacks only store, and these
threads only call the two callbacks, which take a lock for a few counters. The timeouts
are wall-clock I/O timeouts (socket and serial), whatever ``/clock`` does.
"""
import os
import queue
import select
import socket
import struct
import threading
import time
import traceback

from p2p_nav_core.backoff import Backoff
from p2p_nav_core.ntrip import rtcm
from p2p_nav_core.ntrip.client import NtripError, ResponseReader, build_request

POLL_S = 0.1                     # socket poll: GGA sends and stop requests wait at most this
INITIAL_BACKOFF_S = 0.25
READ_CHUNK_BYTES = 4096
OUTPUT_QUEUE_FRAMES = 200        # about 20 s of a caster's frames at 10 per second


def _connect(host, port, timeout_s):
    """A TCP socket to ``host``:``port``; refuses the self-connection TCP allows on a free
    local port (it would be a silent link that also keeps the server from listening)."""
    sock = socket.create_connection((host, port), timeout=timeout_s)
    if sock.getsockname() == sock.getpeername():
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack('ii', 1, 0))
        sock.close()
        raise ConnectionRefusedError('connected to itself (nothing listens on the port)')
    return sock


def _close(sock):
    if sock is None:
        return
    try:
        sock.shutdown(socket.SHUT_RDWR)
    except OSError:
        pass
    sock.close()


def _where(error):
    """``Type: message (file:line)`` of an unexpected exception, where it was raised.

    A link thread reports it as the reason its connection ended and connects again after
    the back-off, instead of dying with it: without the thread no corrections arrive again,
    and nothing would say so."""
    frames = traceback.extract_tb(error.__traceback__)
    at = f' ({os.path.basename(frames[-1].filename)}:{frames[-1].lineno})' if frames else ''
    return f'{type(error).__name__}: {error}{at}'


class _Thread:
    """Start/stop of a link thread that waits on an Event (so a stop is immediate)."""

    def __init__(self, name, on_event, reconnect_max_backoff_s):
        self.backoff = Backoff(min(INITIAL_BACKOFF_S, reconnect_max_backoff_s),
                               reconnect_max_backoff_s)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self.on_event = on_event
        self.event_errors = 0       # exceptions out of on_event, the last in event_error
        self.event_error = ''

    def start(self):
        """Start the thread."""
        self._thread.start()

    def stop(self, timeout_s=5.0):
        """Stop the thread; returns True if it ended."""
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout_s)
        return not self._thread.is_alive()

    def is_alive(self):
        """True while the thread runs."""
        return self._thread.is_alive()

    def _run(self):
        raise NotImplementedError

    def _event(self, kind, text):
        """``on_event(kind, text)``; an exception out of it is counted and kept
        (``event_errors``, ``event_error``), not raised. An event is a report: a bug in
        the reporting must not end the thread (no corrections again, and nothing would
        say so) nor skip the back-off's wait."""
        try:
            self.on_event(kind, text)
        except Exception as e:          # noqa: BLE001 -- see the docstring
            self.event_errors += 1
            self.event_error = _where(e)


class CasterLink(_Thread):
    """The caster connection (see the module docstring).

    ``on_frames(frames)`` gets the list of :class:`p2p_nav_core.ntrip.rtcm.Frame` of each
    chunk; ``on_event(kind, text)`` the events 'connected', 'lost', 'refused' (the caster
    said no: credentials, mount point) and 'open_failed'.
    """

    def __init__(self, host, port, mountpoint, username, password, version, on_frames,
                 on_event, gga_source=None, connect_timeout_s=5.0, read_timeout_s=10.0,
                 reconnect_max_backoff_s=30.0):
        super().__init__('ntrip_caster', on_event, reconnect_max_backoff_s)
        self.host, self.port = host, int(port)
        self.mountpoint, self.username = mountpoint, username
        self.request = build_request(host, port, mountpoint, username, password, version)
        self.on_frames = on_frames
        self.gga_source = gga_source
        self.connect_timeout_s = float(connect_timeout_s)
        self.read_timeout_s = float(read_timeout_s)
        self.framer = rtcm.RtcmFramer()
        self.connections = 0          # answered 200
        self.bytes_received = 0
        self.ggas_sent = 0
        self.last_error = ''
        self.delays = []

    def describe(self):
        """``ntrip://host:port/mount``."""
        return f'ntrip://{self.host}:{self.port}/{self.mountpoint.lstrip("/")}'

    def _run(self):
        while not self._stop.is_set():
            sock = None
            try:
                sock = _connect(self.host, self.port, self.connect_timeout_s)
            except OSError as e:
                self._failed('open_failed', f'{self.describe()}: {e}')
                continue
            try:
                reason = self._session(sock)
                kind = 'lost'
            except NtripError as e:
                reason, kind = str(e), 'refused'
            except OSError as e:
                reason, kind = f'connection lost: {e}', 'lost'
            except Exception as e:      # noqa: BLE001 -- a callback's bug must not end the thread
                reason, kind = f'internal error: {_where(e)}', 'lost'
            finally:
                _close(sock)
            if self._stop.is_set():
                break
            self._failed(kind, f'{self.describe()}: {reason}')

    def _failed(self, kind, text):
        delay = self.backoff.next()
        self.delays.append(delay)
        self.last_error = text
        self._event(kind, f'{text}; retrying in {delay:.2f} s')
        self._stop.wait(delay)

    def _session(self, sock):
        """One connection, until an error; returns the reason it ended."""
        sock.settimeout(POLL_S)
        sock.sendall(self.request)
        reader = ResponseReader(self.mountpoint, self.username)
        self.framer.reset()
        last_rx = time.monotonic()
        sent_seq = None
        good = False
        while not self._stop.is_set():
            if reader.response is not None and self.gga_source is not None:
                gga = self.gga_source()
                if gga is not None and gga[0] != sent_seq:
                    sock.sendall(gga[1].encode('ascii'))
                    sent_seq = gga[0]
                    self.ggas_sent += 1
            try:
                data = sock.recv(READ_CHUNK_BYTES)
            except socket.timeout:
                if time.monotonic() - last_rx > self.read_timeout_s:
                    return f'no data for {self.read_timeout_s:g} s'
                continue
            if not data:
                return 'closed by the caster'
            last_rx = time.monotonic()
            self.bytes_received += len(data)
            had_response = reader.response is not None
            body = reader.feed(data)
            if not had_response and reader.response is not None:
                self.connections += 1
                self._event('connected', f'{self.describe()} ({reader.response.status_line})')
            frames = self.framer.feed(body) if body else []
            if frames:
                self.on_frames(frames)
                if not good:            # after on_frames: a callback that raises each time
                    good = True         # must not reconnect without a growing back-off
                    self.backoff.reset()
            if reader.ended:
                return 'the caster ended the stream'
        return 'stopped'


class TcpOutput:
    """The receiver's corrections input over TCP (a client to ``host``:``port``)."""

    def __init__(self, host, port, connect_timeout_s):
        self.host, self.port = host, int(port)
        self.connect_timeout_s = float(connect_timeout_s)
        self._sock = None

    def describe(self):
        """``tcp://host:port``."""
        return f'tcp://{self.host}:{self.port}'

    def open(self):
        """Connect; raises OSError."""
        self.close()
        sock = _connect(self.host, self.port, self.connect_timeout_s)
        sock.settimeout(self.connect_timeout_s)       # a write blocked this long fails
        self._sock = sock

    def write(self, data):
        """Write all of ``data``; raises OSError."""
        self._sock.sendall(data)

    def poll(self):
        """Read and discard what the receiver sent; raises OSError when it closed.

        ``select.poll``, not ``select.select``: select refuses a descriptor of 1024 and
        above (ValueError), which a node with many files open gets; every write would then
        end the connection as an internal error, and no correction would reach the
        receiver."""
        sock = self._sock
        poller = select.poll()
        poller.register(sock, select.POLLIN | select.POLLPRI)
        while poller.poll(0):       # readable, hung up or failed: recv tells which
            if not sock.recv(READ_CHUNK_BYTES):
                raise ConnectionResetError('closed by the receiver')

    def close(self):
        """Close (idempotent)."""
        sock, self._sock = self._sock, None
        _close(sock)


class SerialOutput:
    """The receiver's corrections input on a serial port (pyserial)."""

    def __init__(self, port, baud, write_timeout_s):
        self.port, self.baud = port, int(baud)
        self.write_timeout_s = float(write_timeout_s)
        self._dev = None

    def describe(self):
        """``serial://port@baud``."""
        return f'serial://{self.port}@{self.baud}'

    def open(self):
        """Open the port; raises OSError."""
        import serial  # pyserial; imported here so TCP output does not need it
        self.close()
        try:
            self._dev = serial.Serial(self.port, self.baud, timeout=0,
                                      write_timeout=self.write_timeout_s)
        except (serial.SerialException, ValueError) as e:
            raise OSError(f'cannot open {self.port}: {e}') from None

    def write(self, data):
        """Write all of ``data``; raises OSError."""
        import serial
        try:
            self._dev.write(data)
        except (serial.SerialException, TypeError) as e:
            raise OSError(f'serial port lost: {e}') from None

    def poll(self):
        """Nothing: the port may be shared with reach_rs_driver reading the receiver's NMEA,
        and a read here would steal its bytes; a lost device shows on the next write."""
        if self._dev is None:
            raise OSError('serial port not open')

    def close(self):
        """Close (idempotent)."""
        dev, self._dev = self._dev, None
        if dev is not None:
            try:
                dev.close()
            except OSError:
                pass


class OutputLink(_Thread):
    """Keeps ``transport`` open and writes the queued frames (see the module docstring).

    ``on_event(kind, text)``: 'connected', 'lost', 'open_failed'.
    """

    def __init__(self, transport, on_event, reconnect_max_backoff_s=30.0):
        super().__init__('ntrip_output', on_event, reconnect_max_backoff_s)
        self.transport = transport
        self.connected = False
        self.connections = 0
        self.bytes_written = 0
        self.frames_written = 0
        self.frames_dropped = 0
        self.last_error = ''
        self._queue = queue.Queue(OUTPUT_QUEUE_FRAMES)

    def write(self, raw):
        """Queue one frame's bytes; dropped (and counted) while the port is down or full."""
        if not self.connected:
            self.frames_dropped += 1
            return
        try:
            self._queue.put_nowait(raw)
        except queue.Full:
            self.frames_dropped += 1

    def _run(self):
        while not self._stop.is_set():
            try:
                self.transport.open()
            except OSError as e:
                self._failed('open_failed', f'{self.transport.describe()}: {e}')
                continue
            self.connections += 1
            self.connected = True
            self._event('connected', self.transport.describe())
            try:
                reason = self._pump()
            except Exception as e:      # noqa: BLE001 -- a bug in the pump must not end the thread
                reason = f'internal error: {_where(e)}'
            self.connected = False
            self.transport.close()
            self._drain()
            if self._stop.is_set():
                break
            self._failed('lost', f'{self.transport.describe()}: {reason}')
        self.transport.close()

    def _failed(self, kind, text):
        delay = self.backoff.next()
        self.last_error = text
        self._event(kind, f'{text}; retrying in {delay:.2f} s')
        self._stop.wait(delay)

    def _drain(self):
        while True:
            try:
                self._queue.get_nowait()
            except queue.Empty:
                return
            self.frames_dropped += 1

    def _pump(self):
        wrote = False
        while not self._stop.is_set():
            try:
                raw = self._queue.get(timeout=POLL_S)
            except queue.Empty:
                raw = None
            try:
                self.transport.poll()
                if raw is not None:
                    self.transport.write(raw)
            except OSError as e:
                if raw is not None:
                    self.frames_dropped += 1
                return str(e) or type(e).__name__
            if raw is not None:
                self.bytes_written += len(raw)
                self.frames_written += 1
                if not wrote:
                    wrote = True
                    self.backoff.reset()
        return 'stopped'
