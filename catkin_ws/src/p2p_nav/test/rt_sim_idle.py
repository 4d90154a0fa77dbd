#!/usr/bin/env python3
"""Checker of sim_idle.test: with the robot standing at the end of the track, no node burns
CPU and none has more threads than it should (counted from /proc/PID/task)."""
import os
import sys
import time
import unittest
import xmlrpc.client

import rosgraph
import rospy
import rostest

from p2p_nav_testing.sim_check import SimRecorder, param

PKG = 'p2p_nav'
TICK = os.sysconf('SC_CLK_TCK')


def cpu_ticks(path):
    """utime + stime of a /proc/.../stat file (clock ticks)."""
    with open(path) as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return int(fields[11]) + int(fields[12])


def node_pid(master, name):
    uri = master.lookupNode(name)
    code, _, pid = xmlrpc.client.ServerProxy(uri).getPid('/sim_idle')
    return pid if code == 1 else None


class SimIdle(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('sim_idle')
        cls.rec = SimRecorder()
        cls.ended = cls.rec.wait_summary(float(param('wall_timeout_s')))
        master = rosgraph.Master('/sim_idle')
        names = dict(param('max_threads'))
        cls.pids = {n: node_pid(master, rospy.resolve_name(n)) for n in names}
        window = float(param('idle_window_s'))
        before = {n: cls._sample(p) for n, p in cls.pids.items()}
        t0 = time.monotonic()
        time.sleep(window)
        dt = time.monotonic() - t0
        cls.usage = {}
        for n, p in cls.pids.items():
            after = cls._sample(p)
            node = 100.0 * (after[0] - before[n][0]) / TICK / dt
            threads = {tid: 100.0 * (t - before[n][1].get(tid, t)) / TICK / dt
                       for tid, t in after[1].items()}
            cls.usage[n] = (node, threads)

    @staticmethod
    def _sample(pid):
        tasks = {}
        for tid in os.listdir(f'/proc/{pid}/task'):
            try:
                tasks[tid] = cpu_ticks(f'/proc/{pid}/task/{tid}/stat')
            except OSError:         # a thread that just ended
                pass
        return cpu_ticks(f'/proc/{pid}/stat'), tasks

    def test_0_the_run_ended_standing(self):
        self.assertTrue(self.ended and self.rec.summary['finished'], self.rec.summary)

    def test_1_no_node_burns_cpu_while_idle(self):
        lines, bad = [], []
        for n, (node, threads) in sorted(self.usage.items()):
            worst = max(threads.values()) if threads else 0.0
            lines.append(f'{n} {node:.1f} % (busiest thread {worst:.1f} %, '
                         f'{len(threads)} threads)')
            if node > float(param('max_node_cpu_pct')) \
                    or worst > float(param('max_thread_cpu_pct')):
                bad.append(n)
        print('MEASURED idle CPU: ' + '; '.join(lines), flush=True)
        self.assertEqual(bad, [], '; '.join(lines))

    def test_2_no_node_has_more_threads_than_it_should(self):
        bounds = dict(param('max_threads'))
        counts = {n: len(os.listdir(f'/proc/{p}/task')) for n, p in self.pids.items()}
        print(f'MEASURED threads: {counts}', flush=True)
        over = {n: (c, bounds[n]) for n, c in counts.items() if c > bounds[n]}
        self.assertEqual(over, {}, f'threads (count, bound): {over}')


if __name__ == '__main__':
    rostest.rosrun(PKG, 'sim_idle', SimIdle, sys.argv)
