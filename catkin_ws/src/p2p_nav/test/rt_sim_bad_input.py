#!/usr/bin/env python3
"""Checker of sim_bad_input.test: ./scripts/sim.sh with a bad input ends at once and says why.

Each case runs sim.sh on a master of its own (a free port) and must exit non-zero within
~max_wall_s, with the failing node's message among its last 3 lines of output. Cases
(~cases): [sim.sh arguments, the text the last lines must hold]; a ``{geojson}`` in an
argument is replaced by a small GeoJSON track written for the test.
"""
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time
import unittest

import rospy
import rostest

from p2p_nav_testing.sim_check import param
from p2p_nav_testing.sim_runs import free_port

PKG = 'p2p_nav'
REPO = pathlib.Path(__file__).resolve().parents[4]
GEOJSON = '{"type": "LineString", "coordinates": [[3.7, 51.0], [3.7001, 51.0]]}'


class SimBadInput(unittest.TestCase):
    def test_each_bad_input_ends_the_run_at_once_with_the_reason(self):
        rospy.init_node('sim_bad_input_check')
        max_wall_s = float(param('max_wall_s'))
        tmp = tempfile.mkdtemp(prefix='p2p_bad_input_')
        self.addCleanup(shutil.rmtree, tmp, True)
        geojson = os.path.join(tmp, 'field.geojson')
        pathlib.Path(geojson).write_text(GEOJSON)
        failures = []
        for args, expect in param('cases'):
            args = [a.replace('{geojson}', geojson) for a in args]
            env = dict(os.environ, ROS_MASTER_URI=f'http://127.0.0.1:{free_port()}')
            t0 = time.monotonic()
            out = subprocess.run([str(REPO / 'scripts' / 'sim.sh')] + args,
                                 stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                 env=env, timeout=120)
            wall = time.monotonic() - t0
            last = out.stdout.rstrip('\n').splitlines()[-3:]
            print(f'MEASURED sim.sh {" ".join(args)}: exit {out.returncode} after {wall:.1f} s; '
                  f'last lines:\n  ' + '\n  '.join(last), flush=True)
            if out.returncode == 0:
                failures.append(f'{args}: exit 0')
            if wall > max_wall_s:
                failures.append(f'{args}: {wall:.1f} s > {max_wall_s:g} s')
            if not any(expect in line for line in last):
                failures.append(f'{args}: {expect!r} not in the last 3 lines {last}')
        self.assertEqual(failures, [])


if __name__ == '__main__':
    rostest.rosrun(PKG, 'sim_bad_input_check', SimBadInput, sys.argv)
