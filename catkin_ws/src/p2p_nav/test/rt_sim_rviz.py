#!/usr/bin/env python3
"""rviz with rviz/p2p_nav.rviz during a sim run, headless: starts Xvfb (on a display it
picks itself, -displayfd) and rviz with LIBGL_ALWAYS_SOFTWARE=1, waits until the robot has
driven min_progress_m and rviz has had min_render_wall_s, saves a screenshot (ImageMagick
`import -window root`, again every 2 s until it shows the run or wall_timeout_s is up) and
checks that it shows the run: many colours, and in the 3D view the colours of the reference path
(green), the ground truth (red) and the raw GPS fixes (magenta) of the config.

The PNG is written to docs/rviz_sim.png of the repository when the environment variable
P2P_RVIZ_SCREENSHOT is 1 (or to the path it gives). Skipped when Xvfb, rviz or ImageMagick
is missing (setup.sh with P2P_WITH_GUI=0).

Params: wall_timeout_s, min_progress_m, min_render_wall_s, min_colours, min_pixels.
"""
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

import rospkg
import rospy
import rostest

from p2p_nav_testing.sim_check import SimRecorder, param

PKG = 'p2p_nav'
# Colours of rviz/p2p_nav.rviz (RGB) and the 3D view of its 1280x800 window (x, y, w, h).
COLOURS = {'reference path': (0, 220, 0), 'ground truth': (255, 40, 40),
           'raw GPS fixes': (255, 0, 255)}
VIEW = (370, 70, 890, 690)
TOOLS = ('Xvfb', 'rviz', 'import', 'convert')


def _kill(proc, grace_s=10.0):
    if proc is None or proc.poll() is not None:
        return
    proc.send_signal(signal.SIGTERM)
    try:
        proc.wait(timeout=grace_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=5.0)


def count_colour(png, rgb, fuzz_pct=12, crop=None):
    """Pixels of ``png`` within ``fuzz_pct`` of ``rgb`` (ImageMagick)."""
    colour = 'rgb(%d,%d,%d)' % rgb
    cmd = ['convert', png]
    if crop:
        cmd += ['-crop', '%dx%d+%d+%d' % (crop[2], crop[3], crop[0], crop[1]), '+repage']
    cmd += ['-alpha', 'off', '-fuzz', f'{fuzz_pct}%', '-fill', 'black', '+opaque', colour,
            '-fill', 'white', '-opaque', colour, '-format', '%[fx:round(mean*w*h)]', 'info:']
    return int(float(subprocess.check_output(cmd, text=True).strip()))


def unique_colours(png):
    return int(subprocess.check_output(['convert', png, '-format', '%k', 'info:'],
                                       text=True).strip())


def shows_the_run(png):
    """The criteria of the tests below, all at once."""
    return unique_colours(png) >= int(param('min_colours')) and all(
        count_colour(png, rgb, crop=VIEW) >= int(param('min_pixels'))
        for rgb in COLOURS.values())


class SimRviz(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('sim_rviz_check')
        cls.missing = [t for t in TOOLS if shutil.which(t) is None]
        cls.tmp = tempfile.mkdtemp(prefix='p2p_rviz_')
        cls.png = os.path.join(cls.tmp, 'rviz_sim.png')
        cls.xvfb = cls.rviz = None
        cls.error = None
        if cls.missing:
            return
        cls.rec = SimRecorder()
        try:
            cls._run()
        finally:
            _kill(cls.rviz)
            _kill(cls.xvfb)

    @classmethod
    def _run(cls):
        r, w = os.pipe()
        cls.xvfb = subprocess.Popen(['Xvfb', '-displayfd', str(w), '-screen', '0',
                                     '1280x800x24', '-nolisten', 'tcp'], pass_fds=(w,),
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(w)
        with os.fdopen(r) as f:
            display = f.readline().strip()
        if not display:
            cls.error = 'Xvfb did not report a display'
            return
        env = dict(os.environ, DISPLAY=':' + display, LIBGL_ALWAYS_SOFTWARE='1')
        config = os.path.join(rospkg.RosPack().get_path(PKG), 'rviz', 'p2p_nav.rviz')
        log = open(os.path.join(cls.tmp, 'rviz.log'), 'w')
        cls.rviz = subprocess.Popen(['rviz', '-d', config, '__name:=rviz_screenshot'], env=env,
                                    stdout=log, stderr=subprocess.STDOUT)
        t_start = time.monotonic()
        timeout = float(param('wall_timeout_s'))
        progress = float(param('min_progress_m'))
        rec = cls.rec
        moved = rec.wait_for(lambda: len(rec.truth) > 1 and _driven(rec.truth) >= progress,
                             timeout)
        if not moved:
            cls.error = f'the robot did not drive {progress} m within {timeout} s'
            return
        rest = float(param('min_render_wall_s')) - (time.monotonic() - t_start)
        if rest > 0:
            time.sleep(rest)
        # software rendering on a busy machine may not have drawn everything yet: take a
        # screenshot every 2 s until it shows the run or the time is up (the tests check
        # the last one)
        cls.shots = 0
        while True:
            if cls.rviz.poll() is not None:
                cls.error = f'rviz exited with {cls.rviz.returncode}; log in {log.name}'
                return
            subprocess.run(['import', '-window', 'root', cls.png], env=env, check=True,
                           timeout=60)
            cls.shots += 1
            if shows_the_run(cls.png) or time.monotonic() - t_start > timeout:
                break
            time.sleep(2.0)
        print(f'MEASURED screenshot {cls.shots} taken '
              f'{time.monotonic() - t_start:.1f} s after rviz started', flush=True)
        target = os.environ.get('P2P_RVIZ_SCREENSHOT', '')
        if target:
            if target == '1':
                repo = os.path.realpath(os.path.join(rospkg.RosPack().get_path(PKG),
                                                     '..', '..', '..'))
                target = os.path.join(repo, 'docs', 'rviz_sim.png')
            shutil.copyfile(cls.png, target)
            print(f'screenshot written to {target}', flush=True)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def setUp(self):
        if self.missing:
            why = f'not installed: {", ".join(self.missing)} (P2P_WITH_GUI=0?)'
            print(f'SKIPPED: {why}', flush=True)                  # scripts/test.sh shows it
            self.skipTest(why)
        self.assertIsNone(self.error, self.error)
        self.assertTrue(os.path.exists(self.png), 'no screenshot was taken')

    def test_1_screenshot_is_not_trivial(self):
        n = unique_colours(self.png)
        print(f'MEASURED screenshot: {n} colours', flush=True)
        self.assertGreaterEqual(n, int(param('min_colours')))

    def test_2_shows_the_run(self):
        need = int(param('min_pixels'))
        for name, rgb in COLOURS.items():
            px = count_colour(self.png, rgb, crop=VIEW)
            print(f'MEASURED {name}: {px} pixels', flush=True)
            self.assertGreaterEqual(px, need, f'{name} (rgb {rgb}) is not in the 3D view')


def _driven(truth):
    (_, x0, y0, _), (_, x1, y1, _) = truth[0], truth[-1]
    return ((x1 - x0) ** 2 + (y1 - y0) ** 2) ** 0.5


if __name__ == '__main__':
    rostest.rosrun(PKG, 'sim_rviz_check', SimRviz, sys.argv)
