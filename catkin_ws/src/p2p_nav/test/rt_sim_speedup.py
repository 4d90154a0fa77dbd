#!/usr/bin/env python3
"""The same sim run at speedup 1 and at speedup N gives the same result within tolerance.

Two runs cannot share one launch, so this checker starts each run itself, exactly as a user
would (roslaunch p2p_nav sim.launch ... summary_file:=...), each with its own roscore on a
free port and a free NMEA port, one after the other, and compares the two summaries that
sim_monitor writes.

Params: track (file), seed, speedup_fast (5), run_wall_timeout_s (per run), tol_max_error_m,
tol_rms_m, tol_time_s (sim s), max_error_m (both runs), plus extra_args (more sim.launch
arguments, space-separated).
"""
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import unittest

import rosgraph
import rospy
import rostest
import yaml

from p2p_nav_testing.sim_check import param

PKG = 'p2p_nav'


def free_port():
    """A TCP port free right now (bound to port 0 by the kernel, then released)."""
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    s.bind(('127.0.0.1', 0))
    port = s.getsockname()[1]
    s.close()
    return port


def _stop(proc, grace_s=20.0):
    """SIGINT (as Ctrl-C) to a process group we started, then SIGKILL if it hangs."""
    if proc is None or proc.poll() is not None:
        return
    try:
        os.killpg(proc.pid, signal.SIGINT)
        proc.wait(timeout=grace_s)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=5.0)
    except ProcessLookupError:
        pass


def run_sim(args, workdir, name, wall_timeout_s):
    """One sim.launch run with its own master; returns (summary dict or None, log path)."""
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI=f'http://localhost:{port}')
    env.pop('ROS_NAMESPACE', None)
    summary = os.path.join(workdir, f'{name}.yaml')
    log_path = os.path.join(workdir, f'{name}.log')
    core = launch = None
    with open(log_path, 'w') as log:
        try:
            core = subprocess.Popen(['roscore', '-p', str(port)], env=env, stdout=log,
                                    stderr=subprocess.STDOUT, start_new_session=True)
            master = rosgraph.Master('/sim_speedup_check', master_uri=env['ROS_MASTER_URI'])
            deadline = time.monotonic() + 30.0
            while True:
                try:
                    master.getPid()
                    break
                except OSError:
                    if time.monotonic() > deadline or core.poll() is not None:
                        raise RuntimeError(f'roscore on port {port} did not come up')
                    time.sleep(0.2)
            cmd = ['roslaunch', PKG, 'sim.launch', f'summary_file:={summary}',
                   f'gps_port:={free_port()}'] + args
            log.write('$ ' + ' '.join(cmd) + '\n')
            log.flush()
            launch = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT,
                                      start_new_session=True)
            try:
                launch.wait(timeout=wall_timeout_s)
            except subprocess.TimeoutExpired:
                log.write(f'\n*** run did not end within {wall_timeout_s} s (wall)\n')
        finally:
            _stop(launch)
            _stop(core)
    if not os.path.exists(summary):
        return None, log_path
    with open(summary) as f:
        return yaml.safe_load(f), log_path


class SimSpeedup(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('sim_speedup_check')
        cls.p = staticmethod(param)
        p = param
        cls.workdir = tempfile.mkdtemp(prefix='p2p_sim_speedup_')
        base = [f'track:={p("track")}', f'seed:={p("seed")}', 'use_sim_time:=true']
        base += str(p('extra_args', '')).split()
        timeout = float(p('run_wall_timeout_s'))
        cls.runs = {}
        for sp in (1, p('speedup_fast', 5)):
            cls.runs[sp] = run_sim(base + [f'speedup:={sp}'], cls.workdir, f'speedup_{sp}',
                                   timeout)
        cls.fast = p('speedup_fast', 5)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.workdir, ignore_errors=True)

    def _summary(self, sp):
        s, log = self.runs[sp]
        if s is None:
            with open(log) as f:
                tail = f.read()[-3000:]
            self.fail(f'the run at speedup {sp} wrote no summary; end of its log:\n{tail}')
        return s

    def test_1_both_finish(self):
        for sp in (1, self.fast):
            s = self._summary(sp)
            self.assertTrue(s['finished'], f'speedup {sp}: {s}')
            self.assertTrue(s['stopped_after_end'], f'speedup {sp}: {s}')
            self.assertLessEqual(s['cross_track']['max_abs_error_m'],
                                 float(self.p('max_error_m')))

    def test_2_same_result(self):
        a, b = self._summary(1), self._summary(self.fast)
        ca, cb = a['cross_track'], b['cross_track']
        print(f'MEASURED speedup 1: max {ca["max_abs_error_m"]:.4f} m RMS '
              f'{ca["rms_error_m"]:.4f} m time {a["time_s"]} s; speedup {self.fast}: max '
              f'{cb["max_abs_error_m"]:.4f} m RMS {cb["rms_error_m"]:.4f} m time '
              f'{b["time_s"]} s', flush=True)
        self.assertAlmostEqual(ca['max_abs_error_m'], cb['max_abs_error_m'],
                               delta=float(self.p('tol_max_error_m')))
        self.assertAlmostEqual(ca['rms_error_m'], cb['rms_error_m'],
                               delta=float(self.p('tol_rms_m')))
        self.assertAlmostEqual(a['time_s'], b['time_s'], delta=float(self.p('tol_time_s')))
        self.assertAlmostEqual(a['distance_driven_m'], b['distance_driven_m'], delta=0.1)


if __name__ == '__main__':
    rostest.rosrun(PKG, 'sim_speedup_check', SimSpeedup, sys.argv)
