"""sim_monitor's clean end of a launch: SIGINT to the parent, only when it is roslaunch."""
import subprocess
import sys
import time

from fake_robot.monitor import end_roslaunch


def test_a_roslaunch_parent_gets_sigint_and_ends(tmp_path):
    script = tmp_path / 'roslaunch'
    script.write_text('import signal, sys, time\n'
                      'signal.signal(signal.SIGINT, lambda *a: sys.exit(7))\n'
                      'print("up", flush=True)\n'
                      'time.sleep(30)\n')
    proc = subprocess.Popen([sys.executable, str(script), 'p2p_nav', 'sim.launch'],
                            stdout=subprocess.PIPE)
    try:
        assert proc.stdout.readline() == b'up\n'        # its handler is installed
        assert end_roslaunch(proc.pid) is True
        assert proc.wait(timeout=5) == 7                  # it got SIGINT, as from Ctrl-C
    finally:
        proc.kill()
        proc.wait()


def test_another_parent_is_left_alone():
    proc = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(30)'])
    try:
        assert end_roslaunch(proc.pid) is False
        time.sleep(0.2)
        assert proc.poll() is None
    finally:
        proc.kill()
        proc.wait()
    assert end_roslaunch(2 ** 22 + 12345) is False        # no such process
