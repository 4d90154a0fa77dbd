"""The byte link to the Reach (TCP client or serial port) and the reader thread that keeps
it open. ROS-free, so it is unit-tested against a loopback server without a master.

A transport has ``open()``, ``read()`` and ``close()``. ``read()`` returns a non-empty
``bytes`` chunk, or raises :class:`LinkSilent` when no byte arrived for the read timeout,
or :class:`LinkClosed` when the peer closed / the device went away. The
:class:`LinkReader` thread opens the transport, reassembles lines with
:class:`p2p_nav_core.nmea.parse.LineAssembler`, hands every chunk's complete lines to a
callback, and on any link error closes and re-opens it with exponential back-off (capped),
waiting on an Event, so it never busy-loops and shutdown interrupts the wait at once.

The read timeout and the back-off are wall-clock I/O timeouts (socket / serial timeouts),
not control logic: they must work whatever ``/clock`` does.

The defaults bound the outage the driver adds (issue 7, test/test_link_faults.py): a link
silent for ``DEFAULT_READ_TIMEOUT_S`` is closed and re-opened (noticed within 2 s), and
once the Reach is back the next attempt comes at most ``DEFAULT_RECONNECT_MAX_BACKOFF_S``
later (data within 5 s of its return).
"""
import socket
import struct
import threading

from p2p_nav_core.backoff import Backoff
from p2p_nav_core.nmea.parse import LineAssembler

READ_CHUNK_BYTES = 4096
DEFAULT_READ_TIMEOUT_S = 1.0            # no byte this long: the link is silent, re-open it
DEFAULT_CONNECT_TIMEOUT_S = 2.0         # TCP connect (at least the read timeout)
DEFAULT_INITIAL_BACKOFF_S = 0.25        # first wait after a failure
DEFAULT_RECONNECT_MAX_BACKOFF_S = 2.0   # cap of the doubling wait between attempts


class LinkError(OSError):
    """The link cannot deliver data."""


class LinkSilent(LinkError):
    """No byte for the read timeout."""


class LinkClosed(LinkError):
    """The peer closed the connection or the device went away."""


class TcpTransport:
    """TCP client to the Reach's NMEA output (``host``:``port``)."""

    def __init__(self, host, port, read_timeout_s=DEFAULT_READ_TIMEOUT_S,
                 connect_timeout_s=None):
        self.host = host
        self.port = int(port)
        self.read_timeout_s = float(read_timeout_s)
        self.connect_timeout_s = float(connect_timeout_s or
                                       max(DEFAULT_CONNECT_TIMEOUT_S, self.read_timeout_s))
        self._sock = None
        self._lock = threading.Lock()

    def describe(self):
        return f'tcp://{self.host}:{self.port}'

    def open(self):
        self.close()        # never two sockets: a stale one would leak its descriptor
        sock = socket.create_connection((self.host, self.port), timeout=self.connect_timeout_s)
        try:
            # TCP simultaneous open: dialling a free local port can pick that very port as
            # the source and connect the socket to itself, a silent link that also keeps
            # the Reach (or a test server) from listening on it again.
            if sock.getsockname() == sock.getpeername():
                # abort (RST, SO_LINGER 0): a normal close would hold the port in TIME_WAIT
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack('ii', 1, 0))
                raise LinkClosed('connected to itself (nothing listens on the port)')
            sock.settimeout(self.read_timeout_s)
        except OSError:
            sock.close()
            raise
        with self._lock:
            self._sock = sock

    def read(self):
        sock = self._sock
        if sock is None:
            raise LinkClosed('not connected')
        try:
            data = sock.recv(READ_CHUNK_BYTES)
        except socket.timeout:
            raise LinkSilent(f'no data for {self.read_timeout_s:g} s') from None
        except OSError as e:
            raise LinkClosed(f'connection lost: {e}') from None
        if not data:
            raise LinkClosed('connection closed by the receiver')
        return data

    def close(self):
        with self._lock:
            sock, self._sock = self._sock, None
        if sock is not None:
            try:
                sock.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            sock.close()


class SerialTransport:
    """Serial port (pyserial, Debian python3-serial)."""

    def __init__(self, port, baud, read_timeout_s):
        self.port = port
        self.baud = int(baud)
        self.read_timeout_s = float(read_timeout_s)
        self._serial = None
        self._lock = threading.Lock()

    def describe(self):
        return f'serial://{self.port}@{self.baud}'

    def open(self):
        import serial  # pyserial; imported here so TCP use does not need it
        try:
            dev = serial.Serial(self.port, self.baud, timeout=self.read_timeout_s)
        except serial.SerialException as e:
            raise LinkClosed(f'cannot open {self.port}: {e}') from None
        with self._lock:
            self._serial = dev

    def read(self):
        import serial
        dev = self._serial
        if dev is None:
            raise LinkClosed('not open')
        try:
            data = dev.read(max(1, min(dev.in_waiting, READ_CHUNK_BYTES)))
        except (serial.SerialException, OSError, TypeError) as e:
            # TypeError: pyserial's read on a port closed from another thread
            raise LinkClosed(f'serial port lost: {e}') from None
        if not data:
            raise LinkSilent(f'no data for {self.read_timeout_s:g} s')
        return data

    def close(self):
        with self._lock:
            dev, self._serial = self._serial, None
        if dev is not None:
            try:
                dev.close()
            except OSError:
                pass


class LinkReader:
    """Reader thread: keeps ``transport`` open and calls ``on_lines(lines)`` with the
    complete lines (``bytes``) of every chunk received. ``on_event(kind, text)`` reports
    link events: kind is 'connected', 'lost' (with the reason) or 'open_failed'."""

    def __init__(self, transport, on_lines, on_event=None,
                 reconnect_max_backoff_s=DEFAULT_RECONNECT_MAX_BACKOFF_S,
                 initial_backoff_s=DEFAULT_INITIAL_BACKOFF_S, max_line_bytes=None):
        self.transport = transport
        self.on_lines = on_lines
        self.on_event = on_event or (lambda kind, text: None)
        self.backoff = Backoff(min(initial_backoff_s, reconnect_max_backoff_s),
                               reconnect_max_backoff_s)
        self.assembler = LineAssembler() if max_line_bytes is None \
            else LineAssembler(max_line_bytes)
        self.connections = 0
        self.bytes_received = 0
        self.delays = []          # every back-off wait, in order (for stats and tests)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name='reach_link', daemon=True)

    def start(self):
        self._thread.start()

    def stop(self, timeout_s=5.0):
        """Stop the thread and close the link; returns True if the thread ended."""
        self._stop.set()
        self.transport.close()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout_s)
        return not self._thread.is_alive()

    @property
    def stopped(self):
        return self._stop.is_set()

    def is_alive(self):
        """True while the reader thread runs."""
        return self._thread.is_alive()

    def _run(self):
        while not self._stop.is_set():
            try:
                self.transport.open()
            except OSError as e:
                delay = self._next_delay()
                self.on_event('open_failed', f'{self.transport.describe()}: {e}; '
                                             f'retrying in {delay:.2f} s')
                self._stop.wait(delay)
                continue
            if self._stop.is_set():
                break
            self.connections += 1
            self.assembler.reset()
            self.on_event('connected', self.transport.describe())
            reason = self._read_until_error()
            self.transport.close()
            if self._stop.is_set():
                break
            delay = self._next_delay()
            self.on_event('lost', f'{self.transport.describe()}: {reason}; '
                                  f're-opening in {delay:.2f} s')
            self._stop.wait(delay)
        self.transport.close()

    def _next_delay(self):
        delay = self.backoff.next()
        self.delays.append(delay)
        return delay

    def _read_until_error(self):
        got_data = False
        while not self._stop.is_set():
            try:
                chunk = self.transport.read()
            except OSError as e:
                return str(e) or type(e).__name__
            self.bytes_received += len(chunk)
            if not got_data:
                got_data = True
                self.backoff.reset()
            lines = self.assembler.feed(chunk)
            if lines:
                try:
                    self.on_lines(lines)
                except Exception as e:  # noqa: BLE001 - a bad line must not kill the link
                    self.on_event('callback_error', f'{type(e).__name__}: {e}')
        return 'stopped'
