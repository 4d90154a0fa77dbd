"""A test's sockets numbered above select's FD_SETSIZE (1024).

A long-running node with many files open gets descriptors of 1024 and above, which
``select.select`` refuses with ValueError; ``select.poll`` takes any. The tests of code
that waits on a socket open its sockets inside :func:`above_fd_setsize`.
"""
import contextlib
import gc
import os
import resource

FD_SETSIZE = 1024


@contextlib.contextmanager
def above_fd_setsize(first_fd=1100, skip=None):
    """Within the block, every new descriptor of this process is above ``first_fd``.

    Raises the soft RLIMIT_NOFILE as far as needed, fills the lower numbers with
    /dev/null, and holds the garbage collector (a socket of an earlier test freed under
    the block would give a low number back). ``skip(reason)`` is called (pytest.skip)
    when the hard limit does not allow it; without it, RuntimeError. All restored after,
    the collector as it was.
    """
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    want = first_fd + 100
    if hard != resource.RLIM_INFINITY and hard < want:
        reason = f'RLIMIT_NOFILE hard limit {hard} < {want}: no descriptor above {FD_SETSIZE}'
        if skip is None:
            raise RuntimeError(reason)
        skip(reason)
    if soft != resource.RLIM_INFINITY and soft < want:
        resource.setrlimit(resource.RLIMIT_NOFILE, (want, hard))
    fillers = []
    collecting = gc.isenabled()
    gc.collect()
    gc.disable()
    try:
        while not fillers or fillers[-1] < first_fd:     # whatever this process has open
            fillers.append(os.open(os.devnull, os.O_RDONLY))
        yield
    finally:
        for fd in fillers:
            os.close(fd)
        if collecting:
            gc.enable()
        resource.setrlimit(resource.RLIMIT_NOFILE, (soft, hard))
