"""A TCP server that streams NMEA sentences to every connected client, like a Reach
receiver's "TCP server" position output. ROS-free."""
import socket
import threading


class NmeaServer:
    """Listens on ``host:port`` (port 0 = any free port, see :attr:`port`); every
    :meth:`broadcast` goes to all clients connected at that moment. A client that does
    not take the data within ``send_timeout_s`` or has gone away is dropped."""

    def __init__(self, host, port, send_timeout_s=0.2):
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self._sock.bind((host, int(port)))
            self._sock.listen(4)
        except OSError:
            self._sock.close()
            raise
        self._sock.settimeout(0.2)
        self.host = host
        self.port = self._sock.getsockname()[1]
        self.send_timeout_s = send_timeout_s
        self._clients = []
        self._lock = threading.Lock()
        self._closed = threading.Event()
        self.accepted = 0
        self.dropped = 0
        self._thread = threading.Thread(target=self._accept_loop, name='nmea_accept',
                                        daemon=True)
        self._thread.start()

    def _accept_loop(self):
        while not self._closed.is_set():
            try:
                conn, _ = self._sock.accept()
            except socket.timeout:
                continue
            except OSError:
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

    def broadcast(self, data):
        """Send ``data`` (bytes) to every client; returns how many got it."""
        with self._lock:
            clients = list(self._clients)
        sent, gone = 0, []
        for c in clients:
            try:
                c.sendall(data)
                sent += 1
            except OSError:
                gone.append(c)
        if gone:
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
        return sent

    def close(self):
        self._closed.set()
        try:
            self._sock.close()
        except OSError:
            pass
        with self._lock:
            clients, self._clients = self._clients, []
        for c in clients:
            try:
                c.close()
            except OSError:
                pass
