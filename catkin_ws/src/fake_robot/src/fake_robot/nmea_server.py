"""A TCP server that streams NMEA sentences to every connected client, like a Reach
receiver's "TCP server" position output. ROS-free."""
import select
import socket
import threading
import time

from p2p_nav_core.nmea.write import with_checksum

# What fake_robot sends while the link is idle and the GPS is meant to talk (a receiver's
# text message; reach_rs_driver ignores it; fields of at most 24 characters, or the driver
# rejects it).
KEEPALIVE_LINE = with_checksum('GNTXT,01,01,02,sim keep-alive').encode('ascii')
# GPS states in which nothing is on the wire on purpose (the faults the driver must notice).
SILENT_GPS_STATUSES = ('outage', 'disconnect')


def keepalive_due(idle_s, gps_status, period_s):
    """Whether a keep-alive line is due: the link idle for ``period_s`` of wall time.

    A receiver talks at its rate of wall time; the sim's GPS talks at its rate of sim time,
    which stands still while fake_robot holds its clock (the start gate, a fleet's owner
    waiting for its robots, pacing on a lagging graph, up to ~sync_max_wait_s) and runs
    slower than wall time below speedup 1. reach_rs_driver drops a link silent for its
    ~read_timeout_s (1 s) and re-opens it after a back-off, so the sim would fake a link
    fault the robot never had. Never during a GPS outage or disconnect (``gps_status`` in
    SILENT_GPS_STATUSES): that silence is the fault under test. ``gps_status`` None (before
    the first plant step) is not silent."""
    return idle_s >= period_s and gps_status not in SILENT_GPS_STATUSES


class NmeaServer:
    """Listens on ``host:port`` (port 0 = any free port, see :attr:`port`); every
    :meth:`broadcast` goes to all clients connected at that moment. A client that does
    not take the data within ``send_timeout_s`` or has gone away is dropped."""

    def __init__(self, host, port, send_timeout_s=0.2):
        self.host = host
        self.send_timeout_s = send_timeout_s
        self._clients = []
        self._lock = threading.Lock()
        self._send_lock = threading.Lock()     # one broadcast at a time: whole sentences
        self._last_send_s = time.monotonic()   # wall time of the last broadcast
        self._closed = threading.Event()
        self.accepted = 0
        self.dropped = 0
        self._sock = self._thread = None
        self.port = int(port)
        self._listen()
        self.port = self._sock.getsockname()[1]

    def _listen(self):
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind((self.host, self.port))
            sock.listen(4)
        except OSError:
            sock.close()
            raise
        sock.settimeout(0.2)
        stop = threading.Event()
        self._sock, self._stop_accept = sock, stop
        self._thread = threading.Thread(target=self._accept_loop, args=(sock, stop),
                                        name='nmea_accept', daemon=True)
        self._thread.start()

    @property
    def listening(self):
        return self._sock is not None

    def suspend(self):
        """The receiver's server dies: stop listening (new connections are refused) and
        close every client connection. :meth:`resume` brings it back on the same port."""
        sock, self._sock = self._sock, None
        if sock is not None:
            self._stop_accept.set()
            try:
                sock.close()
            except OSError:
                pass
            self._thread.join(timeout=1.0)
        self._drop_all()

    def resume(self):
        """Listen again on the same port after :meth:`suspend` (no-op when listening)."""
        if self._sock is None and not self._closed.is_set():
            self._listen()

    def _accept_loop(self, sock, stop):
        while not (self._closed.is_set() or stop.is_set()):
            try:
                conn, _ = sock.accept()
            except socket.timeout:
                continue
            except OSError:
                break
            if stop.is_set() or self._closed.is_set():     # suspended while accepting
                conn.close()
                break
            conn.settimeout(self.send_timeout_s)
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            with self._lock:
                self._clients.append(conn)
                self.accepted += 1

    @property
    def n_clients(self):
        with self._lock:
            return len(self._clients)

    def live_clients(self):
        """The number of connected clients, after dropping those that closed their end.

        :attr:`n_clients` only learns that a client has gone when a send to it fails; this
        looks: a socket that polls readable or hung up and reads end-of-file (peeking,
        without taking data a client may have sent, e.g. corrections) or fails has gone. A
        client that sent data and then closed reads as alive until the next send fails.
        ``poll``, not ``select``: select refuses descriptors of FD_SETSIZE (1024) and above,
        which a process with many files or sockets open hands out."""
        with self._lock:
            clients = list(self._clients)
        if not clients:
            return 0
        poller = select.poll()
        by_fd, gone = {}, []
        for c in clients:
            fd = c.fileno()
            if fd < 0:                          # closed meanwhile (a suspend): gone
                gone.append(c)
                continue
            by_fd[fd] = c
            poller.register(fd, select.POLLIN | select.POLLPRI)
        for fd, _ in poller.poll(0):            # one closed since: POLLNVAL, recv fails
            c = by_fd[fd]
            try:
                if c.recv(1, socket.MSG_PEEK | socket.MSG_DONTWAIT) == b'':
                    gone.append(c)
            except (BlockingIOError, socket.timeout):     # readable, yet no data: alive
                pass
            except OSError:
                gone.append(c)
        self._drop(gone)
        return len(clients) - len(gone)

    def broadcast(self, data):
        """Send ``data`` (bytes) to every client; returns how many got it."""
        with self._send_lock:
            self._last_send_s = time.monotonic()
            with self._lock:
                clients = list(self._clients)
            sent, gone = 0, []
            for c in clients:
                try:
                    c.sendall(data)
                    sent += 1
                except OSError:
                    gone.append(c)
            self._drop(gone)
        return sent

    def idle_s(self):
        """Wall time since the last :meth:`broadcast` (or since the server was made)."""
        return time.monotonic() - self._last_send_s

    def _drop(self, gone):
        """Forget and close the client sockets ``gone``."""
        if not gone:
            return
        with self._lock:
            for c in gone:
                if c in self._clients:
                    self._clients.remove(c)
                    self.dropped += 1
        for c in gone:
            try:
                c.close()
            except OSError:
                pass

    @property
    def closed(self):
        """Whether :meth:`close` was called."""
        return self._closed.is_set()

    def close(self):
        self._closed.set()
        sock, self._sock = self._sock, None
        if sock is not None:
            try:
                sock.close()
            except OSError:
                pass
        self._drop_all()

    def _drop_all(self):
        """Forget and close every client, between two broadcasts (never inside a send)."""
        with self._send_lock, self._lock:
            clients, self._clients = self._clients, []
        for c in clients:
            try:
                c.close()
            except OSError:
                pass
