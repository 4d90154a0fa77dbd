"""Whole sim runs started as a user starts them, for the rostests that compare two runs.

Two runs cannot share one launch, so a checker starts each run itself (``roslaunch p2p_nav
sim.launch ... summary_file:=...``), each with its own roscore on a free port and a free
NMEA port, one after the other, and compares the summaries sim_monitor writes.
"""
import os
import signal
import socket
import subprocess
import time

import rosgraph
import yaml

PKG = 'p2p_nav'


def free_port():
    """A TCP port free right now (bound to port 0 by the kernel, then released)."""
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    s.bind(('127.0.0.1', 0))
    port = s.getsockname()[1]
    s.close()
    return port


def stop_process_group(proc, grace_s=20.0):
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
            master = rosgraph.Master('/sim_runs', master_uri=env['ROS_MASTER_URI'])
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
            stop_process_group(launch)
            stop_process_group(core)
    if not os.path.exists(summary):
        return None, log_path
    with open(summary) as f:
        return yaml.safe_load(f), log_path
