"""A fake NTRIP caster and a fake GNSS receiver for the ntrip_client tests (ROS-free).

:class:`FakeCaster` is a TCP server on 127.0.0.1 (a free port unless one is given) that
serves one mount point the way casters do: a request for another mount point gets the
source table, wrong or missing Basic credentials get 401, a good request gets
``ICY 200 OK`` (NTRIP 1 request) or ``HTTP/1.1 200 OK`` with a chunked body (NTRIP 2
request, ``Ntrip-Version: Ntrip/2.0``). It then streams generated RTCM 3 frames with a
valid CRC (a 1077 each cycle, a 1005 every fifth) at ``rate_hz``, and reads what the
client sends: each NMEA line is checksum-checked and kept in ``ggas`` (valid) or
``bad_lines``. With ``wait_for_gga`` it streams only after a valid GGA, as a VRS mount
point does. :meth:`FakeCaster.stop` closes everything; :meth:`FakeCaster.start` again
listens on the same port.

:class:`FakeReceiver` is a TCP server that collects every byte written to it.
"""
import base64
import socket
import threading
import time

from p2p_nav_core.nmea.write import checksum
from p2p_nav_core.ntrip import rtcm


def _listen(port):
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.bind(('127.0.0.1', port))
    sock.listen(8)
    sock.settimeout(0.2)
    return sock


def _abort(sock):
    try:
        sock.shutdown(socket.SHUT_RDWR)
    except OSError:
        pass
    sock.close()


class _Server:
    """Accept loop and connection bookkeeping shared by the fakes."""

    def __init__(self, port=0):
        self.port = port
        self.lock = threading.Lock()
        self.connections = 0
        self._listener = None
        self._socks = []
        self._stop = threading.Event()
        self._threads = []

    def start(self):
        """Listen (on the same port as before after a stop) and accept in a thread."""
        self._stop.clear()
        self._listener = _listen(self.port)
        self.port = self._listener.getsockname()[1]
        t = threading.Thread(target=self._accept_loop, daemon=True)
        t.start()
        self._threads = [t]
        return self

    def stop(self):
        """Close the listener and every connection."""
        self._stop.set()
        for t in self._threads:
            t.join(2.0)
        with self.lock:
            socks, self._socks = self._socks, []
        for s in socks:
            _abort(s)

    def _accept_loop(self):
        listener = self._listener
        while not self._stop.is_set():
            try:
                conn, _ = listener.accept()
            except socket.timeout:
                continue
            except OSError:
                break
            with self.lock:
                self.connections += 1
                self._socks.append(conn)
            threading.Thread(target=self._serve, args=(conn,), daemon=True).start()
        listener.close()

    def _serve(self, conn):
        raise NotImplementedError


class FakeCaster(_Server):
    """The fake NTRIP caster (see the module docstring)."""

    def __init__(self, mountpoint, username, password, rate_hz=5.0, port=0,
                 wait_for_gga=False):
        super().__init__(port)
        self.mountpoint = mountpoint
        self.auth = 'Basic ' + base64.b64encode(f'{username}:{password}'.encode()).decode()
        self.period_s = 1.0 / rate_hz
        self.wait_for_gga = wait_for_gga
        self.requests = []        # (request line, {header: value}) of every request
        self.answers = []         # the status line of every answer
        self.ggas = []            # valid GGA sentences received (str, no CRLF)
        self.bad_lines = []       # NMEA lines with a bad checksum
        self.frames_sent = 0
        self.streams = 0          # connections that got a 200 and a stream

    def _serve(self, conn):
        conn.settimeout(5.0)
        head = b''
        try:
            while b'\r\n\r\n' not in head and len(head) < 8192:
                data = conn.recv(1024)
                if not data:
                    return
                head += data
        except OSError:
            return
        head, _, rest = head.partition(b'\r\n\r\n')
        lines = head.decode('latin-1').split('\r\n')
        headers = {}
        for line in lines[1:]:
            k, _, v = line.partition(':')
            headers[k.strip().lower()] = v.strip()
        v2 = headers.get('ntrip-version', '') == 'Ntrip/2.0'
        with self.lock:
            self.requests.append((lines[0], headers))
        parts = lines[0].split()
        if len(parts) < 2 or parts[1] != '/' + self.mountpoint:
            if v2:
                answer = (b'HTTP/1.1 200 OK\r\nContent-Type: gnss/sourcetable\r\n\r\n'
                          b'STR;OTHER;\r\nENDSOURCETABLE\r\n')
            else:
                answer = b'SOURCETABLE 200 OK\r\n\r\nSTR;OTHER;\r\nENDSOURCETABLE\r\n'
            return self._answer_and_close(conn, answer)
        if headers.get('authorization') != self.auth:
            status = b'HTTP/1.1 401 Unauthorized' if v2 else b'ICY 401 Unauthorized'
            return self._answer_and_close(conn, status + b'\r\n\r\n')
        if v2:
            answer = (b'HTTP/1.1 200 OK\r\nNtrip-Version: Ntrip/2.0\r\n'
                      b'Content-Type: gnss/data\r\nTransfer-Encoding: chunked\r\n\r\n')
        else:
            answer = b'ICY 200 OK\r\n'
        try:
            conn.sendall(answer)
        except OSError:
            return
        self._note_answer(answer)
        with self.lock:
            self.streams += 1
        got_gga = threading.Event()
        threading.Thread(target=self._read_nmea, args=(conn, rest, got_gga),
                         daemon=True).start()
        self._stream(conn, v2, got_gga)

    def _note_answer(self, answer):
        with self.lock:
            self.answers.append(answer.split(b'\r\n', 1)[0].decode())

    def _answer_and_close(self, conn, answer):
        self._note_answer(answer)
        try:
            conn.sendall(answer)
        except OSError:
            pass
        _abort(conn)

    def _read_nmea(self, conn, buf, got_gga):
        while not self._stop.is_set():
            while b'\n' in buf:
                line, _, buf = buf.partition(b'\n')
                self._check_line(line.strip().decode('latin-1'), got_gga)
            try:
                data = conn.recv(1024)
            except socket.timeout:
                continue
            except OSError:
                return
            if not data:
                return
            buf += data

    def _check_line(self, line, got_gga):
        if not line:
            return
        body, star, cs = line[1:].partition('*')
        ok = line.startswith('$') and star and cs.upper() == checksum(body)
        with self.lock:
            if ok and body[2:5] == 'GGA':
                self.ggas.append(line)
                got_gga.set()
            elif not ok:
                self.bad_lines.append(line)

    def _stream(self, conn, v2, got_gga):
        k = 0
        next_t = time.monotonic()
        while not self._stop.is_set():
            if self.wait_for_gga and not got_gga.is_set():
                got_gga.wait(0.1)
                continue
            data = rtcm.build_message(1077, 120 + k % 50, fill=bytes((k & 0xFF, 0xD3, 7)))
            n = 1
            if k % 5 == 0:
                data = rtcm.build_message(1005, 19, fill=0x42) + data
                n = 2
            if v2:
                data = b'%X\r\n' % len(data) + data + b'\r\n'
            try:
                conn.sendall(data)
            except OSError:
                return
            with self.lock:
                self.frames_sent += n
            k += 1
            next_t += self.period_s
            self._stop.wait(max(0.0, next_t - time.monotonic()))


class FakeReceiver(_Server):
    """A TCP server that collects every byte written to it (``data()``)."""

    def __init__(self, port=0):
        super().__init__(port)
        self._data = bytearray()

    def data(self):
        """A copy of all the bytes received so far."""
        with self.lock:
            return bytes(self._data)

    def _serve(self, conn):
        conn.settimeout(0.2)
        while not self._stop.is_set():
            try:
                chunk = conn.recv(4096)
            except socket.timeout:
                continue
            except OSError:
                return
            if not chunk:
                return
            with self.lock:
                self._data += chunk
