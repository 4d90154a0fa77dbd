"""Exponential reconnect back-off, shared by every link that reconnects.

The GNSS link (reach_rs_driver) and the NTRIP caster link (ntrip_client) both retry a lost
connection: at once would hammer a receiver that is booting or a caster that refused us,
never would leave the robot without corrections, so the wait starts short, doubles after
each failed attempt up to a cap, and starts short again once a link delivered data.
"""


class Backoff:
    """Exponential back-off: ``initial_s``, doubling, capped at ``max_s`` (seconds).

    ``next()`` is the wait before the next attempt; ``reset()`` after a good connection.
    """

    def __init__(self, initial_s, max_s):
        if not 0 < initial_s <= max_s:
            raise ValueError(f'back-off needs 0 < initial_s <= max_s, got {initial_s!r}, '
                             f'{max_s!r}')
        self.initial_s = float(initial_s)
        self.max_s = float(max_s)
        self._next = self.initial_s

    def next(self):
        """The wait (s) before the next attempt; the one after it doubles, up to the cap."""
        delay = self._next
        self._next = min(self._next * 2.0, self.max_s)
        return delay

    def reset(self):
        """After a good connection: the next wait is ``initial_s`` again."""
        self._next = self.initial_s
