"""keyboard_steering on a pseudo-terminal, for the rostests that type keys into it."""
import os
import pty
import subprocess
import threading
import time


class NoTerminal(OSError):
    """The machine has no pseudo-terminal to give keyboard_steering."""


class Terminal:
    """The real keyboard_steering on a pseudo-terminal, typed into with ``type(keys)``.

    Its output is drained into ``output``: a full terminal buffer would block it.
    """

    def __init__(self):
        try:
            master, slave = pty.openpty()
        except OSError as e:        # a chroot without /dev/pts mounted
            raise NoTerminal(f'no pseudo-terminal for keyboard_steering: {e} (is /dev/pts '
                             'mounted?)') from None
        self.master = master
        self.proc = subprocess.Popen(['rosrun', 'keyboard_steering', 'keyboard_steering'],
                                     stdin=slave, stdout=slave, stderr=slave,
                                     close_fds=True, start_new_session=True)
        os.close(slave)
        self.output = bytearray()
        threading.Thread(target=self._drain, daemon=True).start()

    def _drain(self):
        while True:
            try:
                data = os.read(self.master, 1024)
            except OSError:
                return
            if not data:
                return
            self.output += data

    def wait_ready(self, wall_s=30.0, marker=b'AUTOPILOT'):
        """Wait until keyboard_steering shows its first status line: from then on its
        terminal is in cbreak mode and a key is read at once (typed earlier, it would wait
        in the line buffer for a newline). False on timeout or when it ended."""
        end = time.monotonic() + wall_s
        while time.monotonic() < end and self.proc.poll() is None:
            if marker in self.output:
                return True
            time.sleep(0.05)
        return False

    def type(self, keys):
        os.write(self.master, keys.encode())

    def close(self):
        """q, then the end of the process (killed after 5 s); idempotent."""
        if self.master is None:
            return
        if self.proc.poll() is None:
            self.type('q')
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        os.close(self.master)
        self.master = None
