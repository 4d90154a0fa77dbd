"""The one node runner of p2p_nav: init, construct, spin, safe output, documented exit codes.

Every node's script is two lines that name the node and its class::

    from p2p_nav_runtime.node import main
    main('odometry_source', 'odometry_source.node:OdometrySourceNode')

:func:`main`

1. limits numpy's BLAS to one thread (:func:`p2p_nav_core.blas.limit_blas_threads`)
   *before* the node's module is imported, which is why the script names the class instead
   of importing it: OpenBLAS reads ``OPENBLAS_NUM_THREADS`` once, when numpy loads, and
   otherwise starts a worker per core that spins in ``sched_yield`` between the filter's
   small matrix operations (one node burnt a whole core of the two here);
2. ``init_node``; registers its one shutdown hook (step 5); starts the master watch
   (:mod:`p2p_nav_runtime.master_watch`, exit :data:`EXIT_MASTER_LOST`: before the
   constructor, whose master calls have no timeout); constructs the class with a
   :class:`Runtime` (its parameters, guarded timers). A failure to start, once the watch
   noticed a lost master, is that loss (below); else a bad parameter or input file
   (:class:`~p2p_nav_runtime.params.ParamError`, or an exception type the class lists in
   ``BAD_INPUT``) is logged as fatal and the process exits with
   :data:`EXIT_BAD_PARAMETER`; missing hardware (``HARDWARE_ERRORS``) with
   :data:`EXIT_HARDWARE`; a call to the master that failed because it is gone
   (:data:`MASTER_CALL_ERRORS`, and the master does not answer now: killed while the node
   was starting) is logged as the master watch logs a loss and exits with
   :data:`EXIT_MASTER_LOST`;
   anything else with :data:`EXIT_INTERNAL_ERROR`;
3. binds the node (its safe output is the failure path's), and only then starts the
   timers the constructor made (:meth:`Runtime.start`): a cycle that fails while the
   constructor still ran (a dynamic_reconfigure server takes a few master calls) found no
   node to write the safe output with, and the process ended silent;
4. spins: ``node.run()`` when the class has one (fake_robot is the clock; keyboard_steering
   reads the terminal), else ``rospy.spin()``;
5. on shutdown, calls ``node.safe_output()`` (zero motion), ``node.close()`` and then the
   master watch's hook (a lost master: the zero leaves, exit 3); once
   the node has ended and rospy's own shutdown hooks have run (unregistered from the master,
   connections closed), the process exits at once, without waiting for rospy's threads
   (:class:`QuickExit`), and within :data:`EXIT_GRACE_S` whatever thread still holds it;
6. an unexpected exception in a guarded callback (every :meth:`Runtime.timer`, and
   ``node.run``) writes the safe output at once, logs the traceback as fatal and ends the
   process with :data:`EXIT_INTERNAL_ERROR`, so that roslaunch's ``respawn`` brings the node
   back. rospy's own ``Timer`` has no try/except: an exception would end the timer's thread
   and leave the node alive and silent, which roslaunch never respawns.

Exit codes, the same for every node (docs/interfaces.md): 0 normal end, 1 internal error
(a bug: respawn helps), 2 bad parameter or input file (fix the configuration: respawn does
not help), 3 ROS master lost, 4 hardware unavailable (SPI/GPIO).

The node protocol, all optional but ``__init__``: ``__init__(self, runtime)``,
``safe_output(self)`` (must be idempotent: it runs on a failure and again at shutdown),
``close(self)``, ``run(self)``, and the class attributes ``BAD_INPUT`` and
``HARDWARE_ERRORS`` (tuples of exception types).

``ros`` is the rospy module, duck-typed, so the unit tests drive the runner with a fake.
"""
import atexit
import http.client
import importlib
import logging
import os
import signal
import sys
import threading
import traceback

from p2p_nav_core.blas import limit_blas_threads
from p2p_nav_runtime.master_watch import (EXIT_CODE_MASTER_LOST, _hard_exit, master_answers,
                                          node_watch)
from p2p_nav_runtime.params import ParamError, Params

EXIT_OK = 0
EXIT_INTERNAL_ERROR = 1
EXIT_BAD_PARAMETER = 2
EXIT_MASTER_LOST = EXIT_CODE_MASTER_LOST
EXIT_HARDWARE = 4

#: After a failure, the process ends this long later even if the shutdown hangs (s, wall).
HARD_EXIT_AFTER_S = 2.0

# What a call to a master that went away raises (refused, reset, cut off mid-answer), and
# how long main() gives the master to connect (twice that to answer: master_answers) before
# it calls a start that failed on one a master loss, when the node has no watch (with one:
# its lost_after_s) (s; the watch's default: a slow master is not a lost one)
MASTER_CALL_ERRORS = (OSError, http.client.HTTPException)
MASTER_ANSWER_S = 1.0
EXIT_GRACE_S = 2.0   # the process ends this long after the node ended, whatever thread holds it


def exit_soon(code, grace_s=EXIT_GRACE_S):
    """End the process with ``code`` within ``grace_s`` even if a thread keeps it alive.

    For after the node has ended (rospy is shut down): Python's exit waits for every
    non-daemon thread, and rospy's registration thread is one (it makes XML-RPC calls to
    other nodes without a timeout). Once on a fresh machine fake_robot outlived roslaunch's
    15 s SIGINT timeout that way: its log shows rospy shut down at the SIGINT, and the
    process alive until the SIGKILL. A daemon timer ends the process with the same code
    instead; a process that exits by itself first never sees it fire."""
    timer = threading.Timer(grace_s, _hard_exit, (code,))
    timer.daemon = True
    timer.start()
    return timer


class QuickExit:
    """End a rospy process as soon as rospy's shutdown hooks have run, not 0.6-1 s later.

    rospy's ``signal_shutdown`` runs the hooks (the node's, then its own: unregister from
    the master, close the servers and connections) and then joins its registration thread,
    which polls every 0.5 s and, woken by the unregistering before the shutdown flag is up,
    usually sleeps a whole poll more; then sleeps 0.1 s ("hack for now"). The SIGINT
    handler runs all that in the main thread, and ``rospy.spin()`` then finishes its own
    0.5 s sleep. Every node took 0.9-1.0 s to end after roslaunch's SIGINT, a quarter of a
    field line at speedup 20.

    :meth:`install` (after ``init_node``) puts a hook behind rospy's own, which sets
    :attr:`done`, and replaces rospy's SIGINT/SIGTERM handler by one that only writes the
    signal to a pipe (async-signal-safe: no lock is taken in the handler); a daemon thread
    reads it and runs ``signal_shutdown``, so the main thread goes on: ``spin`` and a node's
    ``run()`` return when they see the shutdown. :meth:`exit` then waits for :attr:`done`
    (the node's hooks wrote the safe output and closed it, rospy unregistered and closed its
    connections), runs the ``atexit`` handlers (log files, gpiozero's pins) and ends the
    process with the node's code. What is skipped is only rospy's thread join and sleep.
    A hook that hangs is bounded by :func:`exit_soon`'s grace once ``run()`` or ``spin``
    has returned; a client hook that hangs keeps rospy from raising its shutdown flag, as
    it always did."""

    def __init__(self, ros):
        self.ros = ros
        self.done = threading.Event()
        self._read_fd = self._write_fd = None

    def install(self):
        """Hook in behind rospy's own shutdown hooks and take over SIGINT and SIGTERM."""
        self.ros.core.add_shutdown_hook(lambda reason: self.done.set())
        self._read_fd, self._write_fd = os.pipe()
        threading.Thread(target=self._shutdown_on_signal, name='signal_shutdown',
                         daemon=True).start()
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._on_signal)
        return self

    def _on_signal(self, signum, frame):
        os.write(self._write_fd, bytes((signum,)))

    def _shutdown_on_signal(self):
        signum = os.read(self._read_fd, 1)[0]
        self.ros.signal_shutdown(f'signal-{signum}')

    def spin(self):
        """``rospy.spin()`` that returns as soon as the shutdown has begun."""
        while not self.ros.is_shutdown():
            self.done.wait(0.5)

    def exit(self, code_of, grace_s=EXIT_GRACE_S):
        """Wait (at most ``grace_s``) for rospy's hooks, then end the process with the code
        ``code_of()`` gives then (a failure in a hook may still have set it)."""
        self.done.wait(grace_s)
        code = code_of()
        exit_soon(code)             # should an atexit handler hang
        run_exit_handlers = getattr(atexit, '_run_exitfuncs', logging.shutdown)
        run_exit_handlers()
        _hard_exit(code)


class GuardedTimer:
    """A timer of :meth:`Runtime.timer`: its ``rospy.Timer`` is made by :meth:`start`.

    ``make`` returns the rospy timer. :meth:`shutdown` before the start means it never
    starts; after it, it shuts the rospy timer down (what nodes call in ``close``)."""

    def __init__(self, make):
        self._make = make
        self._timer = None
        self._stopped = False
        self._lock = threading.Lock()

    def start(self):
        with self._lock:
            if not self._stopped and self._timer is None:
                self._timer = self._make()

    def shutdown(self):
        with self._lock:
            self._stopped = True
            timer = self._timer
        if timer is not None:
            timer.shutdown()


class Runtime:
    """What a node gets from the runner: its name, parameters, guarded timers, the failure
    path. ``ros`` is rospy (or a test's fake).

    Timers made before :meth:`start` wait for it; the runner calls it once the node is
    constructed and bound and the shutdown hooks are in (so the first failing cycle writes
    the node's safe output and the shutdown runs its hooks); later ones start at once."""

    def __init__(self, name, ros):
        self.name = name
        self.ros = ros
        self.params = Params(lambda n, d: ros.get_param('~' + n, d))
        self.exit_code = EXIT_OK
        self.failure = None             # the exception that ended the node, if any
        self._node = None
        self._lock = threading.Lock()
        self._on_failure = []
        self._pending = []              # timers made before start(); None once started

    def bind(self, node):
        """The node whose ``safe_output`` a failure writes (the runner calls this)."""
        self._node = node

    def on_failure(self, callback):
        """Run ``callback()`` after a failure's safe output, before the shutdown."""
        self._on_failure.append(callback)

    def guard(self, fn, where=None):
        """``fn`` wrapped so that an exception ends the node through :meth:`fail`."""
        label = where or getattr(fn, '__qualname__', repr(fn))

        def guarded(*args, **kwargs):
            try:
                return fn(*args, **kwargs)
            except Exception as exc:  # noqa: BLE001 -- any error: safe output, then exit
                self.fail(exc, label)
                return None
        return guarded

    def timer(self, period_s, callback, oneshot=False):
        """A :class:`GuardedTimer` over a ``rospy.Timer`` (ROS time) whose callback is
        guarded; it starts with :meth:`start` (at once after it).

        ``reset=True``: when ROS time moves backwards (a restarted sim clock, a bag played in
        a loop) the timer starts over instead of raising out of its thread, which would end
        it as silently as an exception in the callback."""
        timer = GuardedTimer(lambda: self.ros.Timer(
            self.ros.Duration(period_s), self.guard(callback), oneshot=oneshot, reset=True))
        with self._lock:
            if self._pending is not None:
                self._pending.append(timer)
                return timer
        timer.start()
        return timer

    def start(self):
        """Start the timers made so far (the runner calls it when the node is ready)."""
        with self._lock:
            pending, self._pending = self._pending or [], None
        for timer in pending:
            timer.start()

    def fail(self, exc, where):
        """An unexpected exception: safe output now, fatal log with the traceback, exit
        with :data:`EXIT_INTERNAL_ERROR` (once; later failures are only logged)."""
        with self._lock:
            first = self.failure is None
            if first:
                self.failure = exc
                self.exit_code = EXIT_INTERNAL_ERROR
        text = ''.join(traceback.format_exception(type(exc), exc, exc.__traceback__))
        if not first:
            self.ros.logerr(f'{self.name}: another error in {where} while stopping: '
                            f'{type(exc).__name__}: {exc}')
            return
        for callback in self._on_failure:   # first: the hard exit, should a log call hang
            callback()
        self.write_safe_output()
        self.ros.logfatal(f'{self.name}: unexpected error in {where}: {type(exc).__name__}: '
                          f'{exc}; safe output written, exiting with code '
                          f'{EXIT_INTERNAL_ERROR}\n{text}')
        self.ros.signal_shutdown(f'internal error in {where}: {type(exc).__name__}: {exc}')

    def write_safe_output(self):
        """The node's ``safe_output()``, if it has one; an error there is logged."""
        safe = getattr(self._node, 'safe_output', None)
        if safe is None:
            return
        try:
            safe()
        except Exception as exc:  # noqa: BLE001 -- the shutdown must go on
            self.ros.logerr(f'{self.name}: safe output failed: {type(exc).__name__}: {exc}')


def load_class(spec):
    """``'package.module:Class'`` -> the class (imported now)."""
    module, sep, name = spec.partition(':')
    if not sep or not module or not name:
        raise ValueError(f'node class must be given as "package.module:Class", got {spec!r}')
    return getattr(importlib.import_module(module), name)


def usage(node_class):
    """The ``--help`` text of a node: its module's docstring (parameters, topics, keys)."""
    if isinstance(node_class, str):
        module = importlib.import_module(node_class.split(':', 1)[0])
    else:
        module = sys.modules[node_class.__module__]
    return (module.__doc__ or '').strip() + '\n\nROS arguments: _param:=value, topic:=remapped.'


def _master_lost_at_start(ros, master_uri, exc, exit):
    """The master went while the node was constructing (a call to it failed, and it does
    not answer now): log it as the master watch does, exit :data:`EXIT_MASTER_LOST`.

    Not a bug, so not exit 1 with a traceback: roslaunch respawns the node either way, but
    the log says why. The process ends within :data:`EXIT_GRACE_S` (:func:`exit_soon`;
    only with sys.exit, not a test's ``exit``): rospy's exit hooks would unregister from
    the lost master, without a timeout."""
    if exit is sys.exit:
        exit_soon(EXIT_MASTER_LOST)
    ros.logerr(f'{ros.get_name()}: ROS master at {master_uri} lost at start '
               f'({type(exc).__name__}: {exc}); shutting down')
    return exit(EXIT_MASTER_LOST)


def main(name, node_class, ros=None, master_uri=None, exit=sys.exit, argv=None):
    """Run a node to its end and exit with its code (see the module docstring).

    ``node_class`` is the class or its ``'package.module:Class'`` name (imported after the
    BLAS threads are limited). ``ros`` defaults to rospy, ``master_uri`` to
    ``rosgraph.get_master_uri()``; ``exit`` is called with the code (tests pass their own).
    ``-h`` or ``--help`` in ``argv`` (default sys.argv) prints :func:`usage` and exits 0
    without starting the node.
    """
    limit_blas_threads()
    if any(a in ('-h', '--help') for a in (sys.argv if argv is None else argv)[1:]):
        print(usage(node_class))
        return exit(0)
    if ros is None:
        import rospy as ros  # noqa: N813 -- the duck-typed ``ros`` of this module
    ros.init_node(name)
    if master_uri is None:
        import rosgraph
        master_uri = rosgraph.get_master_uri()
    runtime = Runtime(name, ros)
    node = watch = watch_hook = None

    def on_shutdown():
        """The runner's one shutdown hook, in before the watch starts (rospy drops a hook
        added while its shutdown runs): the node's safe output and close, once it is
        bound, then the master watch's (its zero goes out first)."""
        runtime.write_safe_output()
        close = getattr(node, 'close', None)
        if close is not None:
            try:
                close()
            except Exception as exc:  # noqa: BLE001 -- the other hooks must still run
                ros.logerr(f'{name}: close failed: {type(exc).__name__}: {exc}')
        if watch_hook is not None:
            watch_hook()

    def master_lost():
        return watch is not None and watch.lost_reason is not None

    ros.on_shutdown(on_shutdown)
    bad_input, hardware = (ParamError,), ()     # until the class says more
    try:
        cls = load_class(node_class) if isinstance(node_class, str) else node_class
        bad_input = (ParamError,) + tuple(getattr(cls, 'BAD_INPUT', ()))
        hardware = tuple(getattr(cls, 'HARDWARE_ERRORS', ()))
        # before the constructor: its calls to the master have no timeout, and one that
        # hangs on a lost master is ended by the watch (exit 3, master_watch.node_watch)
        watch, watch_hook = node_watch(ros, master_uri)
        if watch is not None:
            watch.start()                       # both stored: on_shutdown finds the hook
        try:
            node = cls(runtime)
        except BaseException:
            if watch is not None:
                watch.stop(timeout_s=0.0)       # the node does not run
            raise
    except Exception as exc:  # noqa: BLE001 -- sorted: lost master, input, hardware, bug
        answer_s = watch.lost_after_s if watch is not None else MASTER_ANSWER_S
        if master_lost() or (
                isinstance(exc, MASTER_CALL_ERRORS)
                and not master_answers(master_uri, ros.get_name(), answer_s)):
            return _master_lost_at_start(ros, master_uri, exc, exit)
        if isinstance(exc, bad_input):
            ros.logfatal(f'{name}: {exc}')
            return exit(EXIT_BAD_PARAMETER)
        if isinstance(exc, hardware):
            ros.logfatal(f'{name}: hardware unavailable: {exc}')
            return exit(EXIT_HARDWARE)
        text = ''.join(traceback.format_exception(type(exc), exc, exc.__traceback__))
        ros.logfatal(f'{name}: unexpected error at start: {type(exc).__name__}: {exc}\n{text}')
        return exit(EXIT_INTERNAL_ERROR)
    runtime.bind(node)
    hard_exit = threading.Timer(HARD_EXIT_AFTER_S, _hard_exit, (EXIT_INTERNAL_ERROR,))
    hard_exit.daemon = True
    runtime.on_failure(hard_exit.start)
    quick = QuickExit(ros).install() if exit is sys.exit and hasattr(ros, 'core') else None
    runtime.start()
    spin = getattr(node, 'run', None)
    if spin is not None:
        runtime.guard(spin, f'{name}.run')()
        if not ros.is_shutdown():
            ros.signal_shutdown(f'{name}: run() returned')
    elif quick is not None:
        quick.spin()
    else:
        ros.spin()

    def exit_code():
        """The node's code; a lost master's, should the watch's own exit not have come."""
        return EXIT_MASTER_LOST if master_lost() else runtime.exit_code

    if quick is not None:           # a real rospy process, not a test's runner
        quick.exit(exit_code)
    if exit is sys.exit:
        exit_soon(exit_code())
    return exit(exit_code())
