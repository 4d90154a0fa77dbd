"""The node runner and its guarded timer, driven with a fake ``ros`` (no master needed)."""
import os
import re
import signal
import sys
import textwrap
import time

import pytest

from p2p_nav_runtime import master_watch
from p2p_nav_runtime import node as runner
from p2p_nav_core.blas import limit_blas_threads
from p2p_nav_runtime.node import (EXIT_BAD_PARAMETER, EXIT_HARDWARE, EXIT_INTERNAL_ERROR,
                                  EXIT_MASTER_LOST, EXIT_OK, Runtime, load_class, main)
from p2p_nav_runtime.params import ParamError


class FakeTimer:
    def __init__(self, duration, callback, oneshot=False):
        self.period_s, self.callback, self.oneshot = duration, callback, oneshot
        self.stopped = False

    def shutdown(self):
        self.stopped = True


class FakeRos:
    """What the runner uses of rospy; ``spin`` fires every timer once, ``script`` first."""

    def __init__(self, params=None, script=None):
        self.params = {'~master_lost_after_s': 0.0}     # no master watch
        self.params.update(params or {})
        self.events = []
        self.timers = []
        self.hooks = []
        self.shutdown_reason = None
        self.script = script

    def init_node(self, name):
        self.events.append(('init', name))

    def get_name(self):
        return '/test_node'

    def get_param(self, name, default):
        return self.params.get(name, default)

    def Duration(self, s):  # noqa: N802 -- rospy's name
        return s

    def Timer(self, duration, callback, oneshot=False, reset=False):  # noqa: N802 -- rospy's
        assert reset, 'a guarded timer must survive ROS time moving backwards'
        t = FakeTimer(duration, callback, oneshot)
        self.timers.append(t)
        return t

    def on_shutdown(self, hook):
        self.hooks.append(hook)

    def is_shutdown(self):
        return self.shutdown_reason is not None

    def signal_shutdown(self, reason):
        if self.shutdown_reason is None:
            self.shutdown_reason = reason
            for hook in self.hooks:
                hook()

    def spin(self):
        self.events.append(('spin',))
        if self.script:
            self.script(self)
        for t in list(self.timers):
            t.callback(None)
        self.signal_shutdown('spin ended')

    def logfatal(self, text):
        self.events.append(('fatal', text))

    def logerr(self, text):
        self.events.append(('error', text))

    def texts(self, kind):
        return [e[1] for e in self.events if e[0] == kind]


class Driving:
    """A node that drives until it is told otherwise, and records its outputs."""

    def __init__(self, runtime):
        self.runtime = runtime
        self.outputs = []
        self.timer = runtime.timer(0.05, self._cycle)
        self.fail_with = runtime.params.raw('fail_with', None)
        self.outputs.append('driving')

    def _cycle(self, _event):
        if self.fail_with:
            raise RuntimeError(self.fail_with)
        self.outputs.append('cycle')

    def safe_output(self):
        self.outputs.append('zero')

    def close(self):
        self.outputs.append('closed')


def run(cls, ros):
    codes = []
    main('test_node', cls, ros=ros, master_uri='http://127.0.0.1:1/', exit=codes.append)
    assert len(codes) == 1
    return codes[0]


def test_normal_run_ends_with_the_safe_output_then_close():
    ros = FakeRos()
    made = []

    def factory(runtime):
        made.append(Driving(runtime))
        return made[0]

    assert run(factory, ros) == EXIT_OK
    assert made[0].outputs == ['driving', 'cycle', 'zero', 'closed']
    assert ros.timers[0].period_s == 0.05
    assert ros.texts('fatal') == []


@pytest.fixture
def armed(monkeypatch):
    """The runner's hard-exit timers, recorded when started instead of run (a real one
    would end pytest): each start's (interval, function, args)."""
    started = []
    monkeypatch.setattr(runner.threading, 'Timer', lambda *a: type(
        'T', (), {'daemon': True, 'start': lambda self: started.append(a)})())
    return started


def test_an_exception_in_a_timer_writes_the_safe_output_logs_and_exits_1(armed):
    started = armed
    ros = FakeRos({'~fail_with': 'injected bug'})
    made = []

    def factory(runtime):
        made.append(Driving(runtime))
        return made[0]

    assert run(factory, ros) == EXIT_INTERNAL_ERROR
    # zero at once on the failure, and again (idempotent) by the shutdown hook
    assert made[0].outputs == ['driving', 'zero', 'zero', 'closed']
    fatal = ros.texts('fatal')
    assert len(fatal) == 1
    assert 'RuntimeError: injected bug' in fatal[0] and 'Traceback' in fatal[0]
    assert '_cycle' in fatal[0]                       # where it happened
    assert ros.shutdown_reason.startswith('internal error in ')
    # the hard exit is armed with the same code, in case the shutdown hangs
    assert started and started[0][2] == (EXIT_INTERNAL_ERROR,)


class EagerRos(FakeRos):
    """A rospy whose timers fire as soon as they exist: a timer thread that fires while the
    node's constructor is still running (a reconfigure server after the timer takes a few
    master calls; under load, longer than a period)."""

    def Timer(self, duration, callback, oneshot=False, reset=False):  # noqa: N802 -- rospy's
        t = super().Timer(duration, callback, oneshot, reset)
        callback(None)
        return t


def test_timers_start_once_the_node_is_ready_so_a_first_cycle_failure_writes_the_zero(
        armed):
    started = armed     # the hard exit the failure arms
    ros = EagerRos({'~fail_with': 'bug in the first cycle'})
    made = []

    def factory(runtime):
        made.append(Driving(runtime))
        assert ros.timers == [], 'a timer started inside the constructor'
        return made[0]

    assert run(factory, ros) == EXIT_INTERNAL_ERROR
    # the failing first cycle wrote the zero, and the shutdown hook zero and close
    assert made[0].outputs[:4] == ['driving', 'zero', 'zero', 'closed']
    assert len(ros.texts('fatal')) == 1 and 'bug in the first cycle' in ros.texts('fatal')[0]
    assert started and started[0][2] == (EXIT_INTERNAL_ERROR,)


def test_a_timer_shut_down_before_the_start_never_starts_and_later_ones_start_at_once():
    ros = FakeRos()
    rt = Runtime('n', ros)
    cancelled = rt.timer(0.1, lambda _e: None)
    kept = rt.timer(0.2, lambda _e: None)
    cancelled.shutdown()
    assert ros.timers == []
    rt.start()
    assert [t.period_s for t in ros.timers] == [0.2]
    rt.timer(0.3, lambda _e: None)                  # after the start: at once
    assert [t.period_s for t in ros.timers] == [0.2, 0.3]
    kept.shutdown()
    assert ros.timers[0].stopped


class BadParameter:
    def __init__(self, runtime):
        runtime.params.number('rate_hz', 0.0, positive=True)


class BadFile(Exception):
    pass


class BadInput:
    BAD_INPUT = (BadFile,)

    def __init__(self, runtime):
        raise BadFile('track.csv line 3: not a latitude')


class NoSpi(Exception):
    pass


class NoHardware:
    HARDWARE_ERRORS = (NoSpi,)

    def __init__(self, runtime):
        raise NoSpi('/dev/spidev0.0: no such device')


class Bug:
    def __init__(self, runtime):
        return {}['missing']


class Fine:
    def __init__(self, runtime):
        pass


@pytest.mark.parametrize('cls, code, text', [
    (BadParameter, EXIT_BAD_PARAMETER, '~rate_hz must be a finite number > 0, got 0.0'),
    (BadInput, EXIT_BAD_PARAMETER, 'track.csv line 3'),
    (NoHardware, EXIT_HARDWARE, 'hardware unavailable: /dev/spidev0.0'),
    (Bug, EXIT_INTERNAL_ERROR, "KeyError: 'missing'"),
    (Fine, EXIT_BAD_PARAMETER, '~master_lost_after_s must be 0 (off) or >= the ping'),
])
def test_start_up_errors_exit_with_their_documented_code(cls, code, text):
    ros = FakeRos({'~master_lost_after_s': 0.1} if cls is Fine else None)
    assert run(cls, ros) == code
    fatal = ros.texts('fatal')
    assert len(fatal) == 1 and text in fatal[0], fatal
    assert ('spin',) not in ros.events              # nothing ran
    assert_hooks_do_nothing(ros)


def assert_hooks_do_nothing(ros):
    """The runner's shutdown hook, in before the constructor, has no node to stop after a
    failed start (and the watch, stopped, no exit to make)."""
    assert len(ros.hooks) == 1
    before = list(ros.events)
    ros.hooks[0]()
    assert ros.events == before


class MasterGone:
    """A node whose start asks the master, which is gone (rospy.set_param's error)."""

    def __init__(self, runtime):
        raise ConnectionResetError(104, 'Connection reset by peer')


def test_a_master_lost_at_start_is_logged_as_a_loss_and_exits_3():
    ros = FakeRos()
    assert run(MasterGone, ros) == EXIT_MASTER_LOST     # nothing listens on port 1
    errors = ros.texts('error')
    assert len(errors) == 1, errors
    assert errors[0].startswith('/test_node: ROS master at http://127.0.0.1:1/ lost at start')
    # the form rt_master_loss.py's LOST_LINE looks for in every node's log
    assert re.match(r'/\w+: ROS master at \S+ (lost|was restarted)', errors[0])
    assert 'ConnectionResetError' in errors[0]
    assert ros.texts('fatal') == []
    assert ('spin',) not in ros.events
    assert_hooks_do_nothing(ros)


class HangsOnTheMaster:
    """A constructor in a master call that never returns until rospy is shut down (rospy's
    calls have no timeout), and then fails as rospy's do."""

    def __init__(self, runtime):
        deadline = time.monotonic() + 10.0
        while not runtime.ros.is_shutdown() and time.monotonic() < deadline:
            time.sleep(0.01)
        raise RuntimeError('publish() to a closed topic')


def test_the_watch_runs_during_the_constructor_and_ends_a_start_hung_on_a_lost_master(
        monkeypatch):
    hard_exits = []     # the watch's deadline exit (a real one would end pytest)
    monkeypatch.setattr(master_watch, '_hard_exit', hard_exits.append)
    ros = FakeRos({'~master_lost_after_s': 0.25})      # nothing listens on port 1
    t0 = time.monotonic()
    assert run(HangsOnTheMaster, ros) == EXIT_MASTER_LOST
    assert time.monotonic() - t0 < 5.0                 # lost after 0.25 s, not the 10 s
    assert 'lost: no answer for' in ros.shutdown_reason
    errors = ros.texts('error')
    assert any('lost at start' in e and 'RuntimeError' in e for e in errors), errors
    assert ros.texts('fatal') == []                    # not reported as a bug
    assert ('spin',) not in ros.events
    # the runner's hook, in before the watch started, ran the watch's: the exit with 3
    # (patched here); and the watch's deadline exit is armed should a hook hang
    deadline = time.monotonic() + 3.0 + master_watch.HARD_EXIT_AFTER_S
    while len(hard_exits) < 2 and time.monotonic() < deadline:
        time.sleep(0.05)
    assert hard_exits == [EXIT_MASTER_LOST, EXIT_MASTER_LOST]


def test_an_os_error_at_start_with_the_master_up_is_a_bug(monkeypatch):
    monkeypatch.setattr(runner, 'master_answers', lambda *_args: True)
    ros = FakeRos()
    assert run(MasterGone, ros) == EXIT_INTERNAL_ERROR
    fatal = ros.texts('fatal')
    assert len(fatal) == 1 and 'unexpected error at start: ConnectionResetError' in fatal[0]
    assert ros.texts('error') == []


class Looping:
    """A node with its own loop (fake_robot is the clock)."""

    def __init__(self, runtime):
        self.runtime = runtime
        self.outputs = []

    def run(self):
        self.outputs.append('looped')
        if self.runtime.params.raw('fail', False):
            raise ValueError('loop bug')

    def safe_output(self):
        self.outputs.append('zero')


@pytest.mark.parametrize('fail, code, outputs', [
    (False, EXIT_OK, ['looped', 'zero']),
    (True, EXIT_INTERNAL_ERROR, ['looped', 'zero', 'zero']),
])
def test_run_replaces_spin_and_is_guarded(monkeypatch, fail, code, outputs):
    monkeypatch.setattr(runner, 'HARD_EXIT_AFTER_S', 3600.0)
    ros = FakeRos({'~fail': fail})
    made = []

    def factory(runtime):
        made.append(Looping(runtime))
        return made[0]

    assert run(factory, ros) == code
    assert ('spin',) not in ros.events
    assert made[0].outputs == outputs
    assert ros.is_shutdown()


def test_a_failing_safe_output_is_logged_and_the_shutdown_goes_on():
    ros = FakeRos()
    rt = Runtime('n', ros)

    class Broken:
        def safe_output(self):
            raise OSError('SPI gone')

    rt.bind(Broken())
    rt.fail(ValueError('first'), 'cycle')
    rt.fail(ValueError('second'), 'cycle')          # only logged
    assert rt.exit_code == EXIT_INTERNAL_ERROR and str(rt.failure) == 'first'
    errors = ros.texts('error')
    assert any('safe output failed: OSError: SPI gone' in e for e in errors)
    assert any('another error in cycle' in e and 'second' in e for e in errors)
    assert len(ros.texts('fatal')) == 1


def test_guard_passes_results_and_arguments_through():
    rt = Runtime('n', FakeRos())
    assert rt.guard(lambda a, b=0: a + b)(2, b=3) == 5
    assert rt.failure is None


def test_limit_blas_threads_keeps_what_the_user_set():
    env = {'OMP_NUM_THREADS': '4'}
    assert limit_blas_threads(env) == ['OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS']
    assert env == {'OMP_NUM_THREADS': '4', 'OPENBLAS_NUM_THREADS': '1', 'MKL_NUM_THREADS': '1'}


def test_the_class_is_imported_after_the_blas_threads_are_limited(tmp_path, monkeypatch):
    (tmp_path / 'blas_probe_node.py').write_text(textwrap.dedent('''
        import os
        SEEN = os.environ.get('OPENBLAS_NUM_THREADS')

        class Node:
            def __init__(self, runtime):
                self.seen = SEEN
    '''))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delenv('OPENBLAS_NUM_THREADS', raising=False)
    monkeypatch.setattr(os, 'environ', dict(os.environ))   # restored after the test
    assert run('blas_probe_node:Node', FakeRos()) == EXIT_OK
    assert sys.modules['blas_probe_node'].SEEN == '1'


def test_a_node_module_that_does_not_import_is_an_internal_error():
    ros = FakeRos()
    assert run('no_such_module_xyz:Node', ros) == EXIT_INTERNAL_ERROR
    assert "No module named 'no_such_module_xyz'" in ros.texts('fatal')[0]


@pytest.mark.parametrize('spec', ['no_colon', ':Cls', 'mod:', ''])
def test_load_class_names_the_expected_form(spec):
    with pytest.raises(ValueError, match='package.module:Class'):
        load_class(spec)


def test_param_error_is_the_bad_parameter_path():
    assert issubclass(ParamError, ValueError)


def test_help_prints_the_node_module_doc_and_exits_0_without_starting(capsys):
    ros = FakeRos()
    codes = []
    main('test_node', Driving, ros=ros, master_uri='http://127.0.0.1:1/',
         exit=codes.append, argv=['test_node', '--help'])
    assert codes == [0]
    assert ros.events == []                     # not even init_node
    out = capsys.readouterr().out
    assert out.startswith(__doc__.strip().splitlines()[0])
    assert '_param:=value' in out


def test_exit_soon_ends_a_process_that_a_thread_holds(tmp_path):
    # a non-daemon thread blocked for good (as rospy's registration thread in an XML-RPC
    # call that is never answered): sys.exit alone would wait for it; exit_soon ends the
    # process with the code within the grace
    import subprocess
    import time
    script = tmp_path / 'held.py'
    script.write_text(textwrap.dedent('''
        import sys, threading
        from p2p_nav_runtime.node import exit_soon
        threading.Thread(target=threading.Event().wait).start()
        exit_soon(3, grace_s=0.5)
        sys.exit(3)
    '''))
    started = time.monotonic()
    done = subprocess.run([sys.executable, str(script)], timeout=20, env=dict(os.environ))
    took = time.monotonic() - started
    assert done.returncode == 3
    assert took < 10.0, f'{took:.1f} s'


def test_exit_soon_does_not_touch_a_process_that_exits_by_itself(tmp_path):
    import subprocess
    script = tmp_path / 'free.py'
    script.write_text(textwrap.dedent('''
        import sys
        from p2p_nav_runtime.node import exit_soon
        exit_soon(3, grace_s=5.0)
        sys.exit(0)
    '''))
    assert subprocess.run([sys.executable, str(script)], timeout=20).returncode == 0


QUICK_EXIT_SCRIPT = '''
import atexit, os, signal, sys, threading, time
from p2p_nav_runtime.node import QuickExit


class Core:
    def __init__(self):
        self.hooks = []

    def add_shutdown_hook(self, hook):
        self.hooks.append(hook)


class Ros:
    """rospy's shutdown as it matters here: the flag, its own hooks (one slow), then a join
    that takes its time."""

    def __init__(self):
        self.core = Core()
        self.flag = False

    def is_shutdown(self):
        return self.flag

    def signal_shutdown(self, reason):
        print('shutdown:', reason, flush=True)
        self.flag = True
        for hook in self.core.hooks:
            hook(reason)
        threading.Event().wait()            # rospy's thread join, here for ever


def unregister(reason):                     # rospy's own hook, before the runner's
    time.sleep(1.0)                         # longer than spin's 0.5 s poll
    print('unregistered', flush=True)


ros = Ros()
ros.core.add_shutdown_hook(unregister)
quick = QuickExit(ros).install()
atexit.register(lambda: print('atexit ran', flush=True))
threading.Thread(target=threading.Event().wait).start()    # a thread that holds the process
os.kill(os.getpid(), signal.SIGINT)
quick.spin()
print('spin returned', flush=True)
quick.exit(lambda: 5, grace_s=30.0)
'''


def run_script(tmp_path, text):
    import subprocess
    import time
    script = tmp_path / 'quick.py'
    script.write_text(text)
    started = time.monotonic()
    done = subprocess.run([sys.executable, str(script)], timeout=60, capture_output=True,
                          text=True, env=dict(os.environ))
    return done, time.monotonic() - started


def test_quick_exit_ends_the_process_once_the_hooks_ran_not_after_the_joins(tmp_path):
    # SIGINT: the shutdown runs in a thread of its own, spin() returns, and the process
    # ends with the node's code once rospy's hooks have run (the slow one included) and
    # the atexit handlers after them; neither the never-ending join in signal_shutdown nor
    # a non-daemon thread holds it, nor does the 30 s grace
    done, took = run_script(tmp_path, QUICK_EXIT_SCRIPT)
    assert done.returncode == 5, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0] == f'shutdown: signal-{int(signal.SIGINT)}'
    assert sorted(lines[1:3]) == ['spin returned', 'unregistered']
    assert lines[3:] == ['atexit ran']
    assert took < 10.0, f'{took:.1f} s'


def test_quick_exit_waits_at_most_the_grace_for_hooks_that_never_end(tmp_path):
    # rospy's hooks never end (here: they never run, so nothing sets done): the process
    # ends all the same, after the grace
    done, took = run_script(tmp_path, QUICK_EXIT_SCRIPT.replace(
        '            hook(reason)\n', '            pass\n').replace(
        'grace_s=30.0', 'grace_s=1.0'))
    assert done.returncode == 5, done.stderr
    assert done.stdout.splitlines() == [f'shutdown: signal-{int(signal.SIGINT)}',
                                        'spin returned', 'atexit ran']
    assert took >= 1.0
