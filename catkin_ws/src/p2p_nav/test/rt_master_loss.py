#!/usr/bin/env python3
"""rostest (issue 7): the ROS master is lost -> the nodes command zero and exit within 2 s
(a killed master; a frozen one has its own bounds, below).

Each trial starts its OWN master (`rosmaster --core -p <free port>`, ROS_MASTER_URI in the
children's environment; rostest's master only serves this script's parameters) and, as
subprocesses: drive_controller, motor_driver (~dry_run), odometry_source (its cmd_vel
remapped away: without datum and fix it commands zero, which would mix with the test
command; it is here to show that it exits), master_loss_cmd.py (cmd_vel 0.3 m/s, so
steering is non-zero) and master_loss_listener.py (prints steering_topic and
motor_driver/output with wall times). Once steering is the expected non-zero value, the
master is SIGKILLed (or, in the frozen trials, SIGSTOPped: it still accepts connections but
never answers). Asserted per trial: every node process exits within the bound after the
master's end, with master_watch's exit code 3 after logging the loss; the last
steering_topic message the listener saw is [0, 0] (TCPROS connections outlive the master,
so the zero gets through) and the last motor_driver/output (latched, MotorOutput) is
safe=true with both DACs 0.

The frozen trials (a frozen master has the request and never answers: the watch waits twice
as long for it as for a killed one, since a slow master looks the same) run twice: as a
bare rosrun would (bound frozen_max_exit_s: a node's hook may hang in a rospy log call,
which asks the master for a parameter, until master_watch's exit deadline) and with
/rosout_disable_topics_generation set as robot.launch sets it (bound
frozen_param_max_exit_s).

Params (master_loss.test): trials, max_exit_s (worst of the trials), frozen_trials,
frozen_max_exit_s, frozen_param_max_exit_s, speed_mps, moving_steering (hand calculation,
in the .test), moving_tolerance, startup_timeout_s.
"""
import os
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
import unittest
import xmlrpc.client

import rosgraph
import roslib.packages
import rospy
import rostest

from p2p_nav_testing.sim_runs import free_port

PKG = 'p2p_nav'
HERE = os.path.dirname(os.path.abspath(__file__))
EXIT_CODE_MASTER_LOST = 3          # p2p_nav_runtime.master_watch
NODES = [
    # name, package, node type, extra arguments
    ('drive_controller', 'drive_controller', 'drive_controller', []),
    ('motor_driver', 'motor_driver', 'motor_driver', ['_dry_run:=true']),
    ('odometry_source', 'odometry_source', 'odometry_source',
     ['cmd_vel:=odometry_cmd_vel']),
]
# a service each node registers at the end of its constructor: until it is there the node
# is still starting (odometry_source's reconfigure server: on a loaded machine it came
# after the robot was driven, and the master was killed inside the constructor)
STARTED_SERVICES = {'odometry_source': '/odometry_source/set_parameters'}
RESULTS = []                       # (trial, kind, node, noticed_s, exit_s, rc) for the summary
# the watch's error line: "[ERROR] [<wall time>]: /<node>: ROS master at <uri> lost: ..."
LOST_LINE = re.compile(r'\[ERROR\] \[(\d+\.\d+)\]: /\w+: ROS master at \S+ (lost|was restarted)')


class LineReader:
    """Collects the stdout lines of a process, each with its monotonic receipt time."""

    def __init__(self, stream):
        self.lines = []
        self.cond = threading.Condition()
        self.thread = threading.Thread(target=self._run, args=(stream,), daemon=True)
        self.thread.start()

    def _run(self, stream):
        for line in stream:
            with self.cond:
                self.lines.append((time.monotonic(), line.rstrip('\n')))
                self.cond.notify_all()

    def wait_for(self, pred, timeout_s):
        deadline = time.monotonic() + timeout_s
        with self.cond:
            while True:
                for t, line in self.lines:
                    if pred(line):
                        return t, line
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                self.cond.wait(left)

    def snapshot(self):
        with self.cond:
            return list(self.lines)


class Trial:
    """One fresh master with the nodes, the command publisher and the listener."""

    def __init__(self, speed_mps, logdir):
        self.port = free_port()
        self.uri = f'http://127.0.0.1:{self.port}/'
        self.env = dict(os.environ, ROS_MASTER_URI=self.uri)
        self.env.pop('ROS_NAMESPACE', None)
        self.logdir = logdir
        self.procs = {}
        self.logs = {}
        self.master = self._start('master', ['rosmaster', '--core', '-p', str(self.port)])
        self.speed_mps = speed_mps
        self.listener = None

    def _start(self, name, argv, stdout=None):
        path = os.path.join(self.logdir, f'{name}.log')
        self.logs[name] = path
        log = open(path, 'w')
        try:
            return subprocess.Popen(argv, env=self.env, stdin=subprocess.DEVNULL,
                                    stdout=stdout or log, stderr=log, text=True)
        finally:
            log.close()

    def wait_master(self, timeout_s):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            try:
                code, _, pid = xmlrpc.client.ServerProxy(self.uri).getPid('/rt_master_loss')
                if code == 1 and pid == self.master.pid:
                    return True
            except OSError:
                pass
            time.sleep(0.1)
        return False

    def set_params(self, params):
        master = xmlrpc.client.ServerProxy(self.uri)
        for key, value in params.items():
            code, msg, _ = master.setParam('/rt_master_loss', key, value)
            assert code == 1, msg

    def start_graph(self):
        for name, pkg, node_type, args in NODES:
            path = roslib.packages.find_node(pkg, node_type)
            assert path, f'{pkg}/{node_type} not found'
            self.procs[name] = self._start(name, [sys.executable, path[0]] + args)
        listener = self._start('listener', [sys.executable,
                                            os.path.join(HERE, 'master_loss_listener.py')],
                               stdout=subprocess.PIPE)
        self.procs_helpers = {
            'listener': listener,
            'cmd': self._start('cmd', [sys.executable, os.path.join(HERE, 'master_loss_cmd.py'),
                                       f'_speed_mps:={self.speed_mps}']),
        }
        self.listener = LineReader(listener.stdout)

    def registered(self, names):
        """Whether every node of ``names`` is registered and done starting."""
        master = rosgraph.Master('/rt_master_loss', master_uri=self.uri)
        for n in names:
            try:
                master.lookupNode('/' + n)
                if n in STARTED_SERVICES:
                    master.lookupService(STARTED_SERVICES[n])
            except (rosgraph.MasterError, OSError):
                return False
        return True

    def end(self):
        for p in list(self.procs.values()) + list(self.procs_helpers.values()) + [self.master]:
            if p.poll() is None:
                p.kill()
            p.wait()

    def log_text(self, name):
        with open(self.logs[name]) as f:
            return f.read()


class MasterLossTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('rt_master_loss')
        cls.trials = int(rospy.get_param('~trials'))
        cls.max_exit_s = float(rospy.get_param('~max_exit_s'))
        cls.frozen_trials = int(rospy.get_param('~frozen_trials'))
        cls.frozen_max_exit_s = float(rospy.get_param('~frozen_max_exit_s'))
        cls.frozen_param_max_exit_s = float(rospy.get_param('~frozen_param_max_exit_s'))
        cls.speed_mps = float(rospy.get_param('~speed_mps'))
        cls.moving = [int(v) for v in rospy.get_param('~moving_steering')]
        cls.moving_tol = int(rospy.get_param('~moving_tolerance'))
        cls.startup_timeout_s = float(rospy.get_param('~startup_timeout_s'))
        cls.tmp = tempfile.TemporaryDirectory(prefix='rt_master_loss_')

    @classmethod
    def tearDownClass(cls):
        for trial, kind, node, noticed_s, exit_s, rc in RESULTS:
            print(f'[master_loss] trial {trial} {kind}: {node} noticed the loss '
                  f'{noticed_s:.3f} s and exited {exit_s:.3f} s after the master\'s end '
                  f'(rc {rc})', flush=True)
        cls.tmp.cleanup()

    def _moving(self, line):
        parts = line.split()
        if parts[0] != 'steering' or len(parts) != 4:
            return False
        return all(abs(int(v) - m) <= self.moving_tol for v, m in zip(parts[2:], self.moving))

    def _run_trial(self, index, kind, sig, bound_s, params):
        logdir = os.path.join(self.tmp.name, f'{kind}{index}')
        os.makedirs(logdir)
        trial = Trial(self.speed_mps, logdir)
        try:
            self.assertTrue(trial.wait_master(10.0), 'own rosmaster did not come up')
            trial.set_params(params)
            trial.start_graph()
            listener = trial.listener
            self.assertIsNotNone(listener.wait_for(lambda l: l.startswith('output'),
                                                   self.startup_timeout_s),
                                 'no motor_driver/output (MotorOutput) seen: '
                                 + repr(listener.snapshot()[-5:]))
            moving = listener.wait_for(self._moving, self.startup_timeout_s)
            self.assertIsNotNone(moving, f'steering never {self.moving}+-{self.moving_tol}: '
                                         f'{listener.snapshot()[-5:]}')
            deadline = time.monotonic() + self.startup_timeout_s
            while not trial.registered(n for n, *_ in NODES):
                self.assertLess(time.monotonic(), deadline, 'nodes not registered')
                time.sleep(0.2)
            time.sleep(1.0)         # every watch has pinged; the motors are driven
            for name, p in trial.procs.items():
                self.assertIsNone(p.poll(), f'{name} died before the master: '
                                            f'{trial.log_text(name)[-2000:]}')
            before = [line for _, line in listener.snapshot() if line.startswith('steering')]
            self.assertTrue(self._moving(before[-1]), f'steering before the end: {before[-5:]}')

            t_end, t_end_wall = time.monotonic(), time.time()
            trial.master.send_signal(sig)
            exits = {}
            while len(exits) < len(trial.procs) and time.monotonic() < t_end + 4 * bound_s:
                for name, p in trial.procs.items():
                    if name not in exits and p.poll() is not None:
                        exits[name] = (time.monotonic() - t_end, p.returncode)
                time.sleep(0.01)
            time.sleep(0.3)         # anything still in flight reaches the listener
        finally:
            trial.end()
        for name in trial.procs:
            exit_s, rc = exits.get(name, (float('inf'), None))
            lost = LOST_LINE.search(trial.log_text(name))
            noticed_s = float(lost.group(1)) - t_end_wall if lost else float('nan')
            RESULTS.append((index, kind, name, noticed_s, exit_s, rc))
        lines = [line for _, line in listener.snapshot()]
        steering = [line.split()[2:] for line in lines if line.startswith('steering')]
        outputs = [line.split()[2:] for line in lines if line.startswith('output')]
        for name, (exit_s, rc) in exits.items():
            self.assertRegex(trial.log_text(name), LOST_LINE,
                             f'{name} exited without logging the master loss')
            self.assertEqual(rc, EXIT_CODE_MASTER_LOST, f'{name} exit code {rc}: '
                                                        f'{trial.log_text(name)[-2000:]}')
        return exits, steering, outputs

    def _check(self, kind, sig, trials, bound_s, params=None):
        worst = {}
        for i in range(trials):
            exits, steering, outputs = self._run_trial(i, kind, sig, bound_s, params or {})
            self.assertEqual(set(exits), {n for n, *_ in NODES},
                             f'trial {i}: not every node exited within {4 * bound_s:g} s '
                             f'({exits})')
            self.assertEqual(steering[-1], ['0', '0'], f'trial {i}: last steering '
                                                       f'{steering[-5:]}')
            self.assertEqual(outputs[-1][2], '1', f'trial {i}: last motor_driver/output '
                                                  f'{outputs[-3:]} is not safe')
            self.assertEqual(outputs[-1][:2], ['0', '0'])
            for name, (exit_s, _rc) in exits.items():
                worst[name] = max(worst.get(name, 0.0), exit_s)
        for name, exit_s in worst.items():
            self.assertLessEqual(exit_s, bound_s, f'{name} exited {exit_s:.3f} s after the '
                                                  f'master ({kind}; worst of {trials})')

    def test_master_killed(self):
        self._check('killed', signal.SIGKILL, self.trials, self.max_exit_s)

    def test_master_frozen(self):
        self._check('frozen', signal.SIGSTOP, self.frozen_trials, self.frozen_max_exit_s)

    def test_master_frozen_robot_launch(self):
        """As robot.launch sets it: with /rosout_disable_topics_generation set, rospy's
        logging does not ask the (frozen) master, so no node hook hangs in a log call."""
        self._check('frozen_rosout_param_set', signal.SIGSTOP, self.frozen_trials,
                    self.frozen_param_max_exit_s, {'/rosout_disable_topics_generation': False})


if __name__ == '__main__':
    rostest.rosrun(PKG, 'master_loss', MasterLossTest, sys.argv)
