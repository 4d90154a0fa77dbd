#!/usr/bin/env python3
"""Checker of sim_teach.test: teach on the sim, then repeat what was taught.

teach.launch sim:=true runs without autopilot. This checker drives it with a scripted key
sequence typed into the real keyboard_steering (on a pseudo-terminal): faster, forward,
a left arc, straight again, stop, quit. Then it stops record_run, which closes the bag
and prints the make_track command (its log has it too); runs that command; and drives
the track it made with ./scripts/sim.sh on a master of its own, which must finish it.

Params: wall_timeout_s; keys: a list of [key, sim seconds to wait after it]; min_track_m
(the taught track must be at least this long); sim_timeout_s (wall, of sim.sh).
"""
import glob
import os
import pathlib
import shlex
import shutil
import subprocess
import sys
import time
import unittest

import rosnode
import rospy
import rostest

from p2p_nav_core.geo.tracks import read_track
from p2p_nav_core.runs.run import teach_command
from p2p_nav_testing.sim_check import SimRecorder, param
from p2p_nav_testing.sim_runs import free_port
from p2p_nav_testing.terminal import NoTerminal, Terminal

PKG = 'p2p_nav'
REPO = pathlib.Path(__file__).resolve().parents[4]


class SimTeach(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('sim_teach_check')
        cls.rec = SimRecorder()
        cls.term, cls.no_terminal = None, None
        try:
            cls.term = Terminal()
        except NoTerminal as e:
            # the fresh-machine chroot mounts /dev but not /dev/pts; every real machine has it
            cls.no_terminal = str(e)

    @classmethod
    def tearDownClass(cls):
        if getattr(cls, 'term', None) is not None:
            cls.term.close()

    def _sleep_sim(self, seconds, wall_s=60.0):
        end_sim = rospy.get_rostime().to_sec() + seconds
        end = time.monotonic() + wall_s
        while rospy.get_rostime().to_sec() < end_sim:
            self.assertLess(time.monotonic(), end, 'sim time stalled')
            time.sleep(0.02)

    def test_teach_drive_becomes_a_track_the_sim_completes(self):
        if self.no_terminal:
            print(f'SKIPPED: {self.no_terminal}', flush=True)     # scripts/test.sh shows it
            self.skipTest(self.no_terminal)
        wall = float(param('wall_timeout_s'))
        end = time.monotonic() + wall
        while rospy.get_rostime().to_sec() <= 0.0 or not self.rec.truth:
            self.assertLess(time.monotonic(), end, 'the sim clock never started')
            time.sleep(0.05)
        self._sleep_sim(1.0)                     # the GPS driver connected, fixes recorded
        self.assertTrue(self.term.wait_ready(), 'keyboard_steering did not start: '
                        + self.term.output.decode(errors='replace')[-600:])
        for key, wait_s in param('keys'):
            self.term.type(key)
            self._sleep_sim(float(wait_s))
        driven = self.rec.distance_driven(0.0, rospy.get_rostime().to_sec())
        self.assertGreater(driven, float(param('min_track_m')),
                           f'keyboard_steering did not drive: '
                           f'{self.term.output.decode(errors="replace")[-600:]}')
        self.term.close()

        # record_run closes the bag and says what to run
        recorder = rospy.resolve_name('record_run')
        bag_dir = rospy.get_param(recorder + '/bag_dir')
        self.addCleanup(shutil.rmtree, bag_dir, True)
        rosnode.kill_nodes([recorder])
        deadline = time.monotonic() + 30.0
        params = glob.glob(os.path.join(bag_dir, '*_teach_params.yaml'))
        self.assertEqual(len(params), 1, os.listdir(bag_dir))
        prefix = params[0][:-len('_params.yaml')]
        while time.monotonic() < deadline and (glob.glob(glob.escape(prefix) + '*.active')
                                               or not glob.glob(glob.escape(prefix) + '*.bag')):
            time.sleep(0.2)
        bags = sorted(glob.glob(glob.escape(prefix) + '*.bag'))
        self.assertTrue(bags, os.listdir(bag_dir))
        command = teach_command(prefix, bags, str(REPO / 'scripts' / 'make_track'))
        log_root = os.environ.get('ROS_LOG_DIR') or os.path.join(
            os.environ.get('ROS_HOME') or os.path.expanduser('~/.ros'), 'log')
        log_dir = os.path.join(log_root, rospy.get_param('/run_id'))
        logs = ''.join(pathlib.Path(f).read_text(errors='replace')
                       for f in glob.glob(os.path.join(log_dir, 'record_run*.log')))
        self.assertIn(command, logs, 'record_run did not give the make_track command')

        out = subprocess.run(shlex.split(command), capture_output=True, text=True, timeout=60)
        self.assertEqual(out.returncode, 0, out.stdout + out.stderr)
        track_file = prefix + '_track.csv'
        track = read_track(track_file)
        print(f'MEASURED drove {driven:.2f} m by keyboard; {command}\n{out.stdout.strip()}',
              flush=True)

        # repeat it: sim.sh on the taught track, on a master of its own
        env = dict(os.environ, ROS_MASTER_URI=f'http://127.0.0.1:{free_port()}')
        env.pop('ROS_NAMESPACE', None)
        sim = subprocess.run([str(REPO / 'scripts' / 'sim.sh'), f'track:={track_file}',
                              'speedup:=3'], capture_output=True, text=True, env=env,
                             timeout=float(param('sim_timeout_s')))
        tail = '\n'.join(sim.stdout.splitlines()[-12:])
        print(f'MEASURED sim.sh on the taught track ({len(track)} points): exit '
              f'{sim.returncode}\n{tail}', flush=True)
        self.assertEqual(sim.returncode, 0, f'{tail}\n{sim.stderr[-2000:]}')


if __name__ == '__main__':
    rostest.rosrun(PKG, 'sim_teach_check', SimTeach, sys.argv)
