"""One BLAS thread for numpy: set before numpy is imported.

numpy's OpenBLAS starts a worker thread per core when it loads and, between the small
matrix operations of a 6-state Kalman filter, those workers spin in ``sched_yield``: one
node burnt a whole core of this 2-core machine (104 %, 82 % of it system time) for nothing,
and on the robot's 4-core Raspberry Pi three threads would spin beside the control loop.
The matrices here are 6 x 6; one thread is the fastest anyway. OpenBLAS reads the variable
only once, when it loads, so :func:`limit_blas_threads` must run before the first
``import numpy`` of the process: the node runner (p2p_nav_runtime.node) calls it before it
imports the node's module, and each tool before its imports.
"""
import os

#: numpy's BLAS thread pools, each limited to one thread unless the user set it.
BLAS_THREAD_VARIABLES = ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS')


def limit_blas_threads(environ=None):
    """Set each of :data:`BLAS_THREAD_VARIABLES` to 1 unless it is already set.

    A user's own value wins. ``environ``: the mapping to change (default ``os.environ``).
    Returns the names it set.
    """
    env = os.environ if environ is None else environ
    done = []
    for name in BLAS_THREAD_VARIABLES:
        if name not in env:
            env[name] = '1'
            done.append(name)
    return done
