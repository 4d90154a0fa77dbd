"""p2p_nav_core is ROS-free: no file of it imports rospy, and importing every module of the
library loads no rospy (a subprocess, so that nothing else of the test run counts).

Reading a bag (runs.bagio) imports rosbag, and rosbag imports rospy, when a bag is read: a
lazy import inside the function, so logs, tracks and everything else need no ROS.
"""
import ast
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
SRC = ROOT / 'src'
ROS_RUNTIME = ('rospy', 'rosgraph', 'rosnode', 'rosservice', 'tf2_ros')


def python_files():
    return sorted(p for p in ROOT.rglob('*.py') if 'build' not in p.parts)


def test_no_file_of_the_core_imports_the_ros_runtime():
    bad = []
    for path in python_files():
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module]
            bad += [f'{path.relative_to(ROOT)}:{node.lineno}: {n}' for n in names
                    if n.split('.')[0] in ROS_RUNTIME]
    assert bad == [], 'the core imports the ROS runtime:\n' + '\n'.join(bad)


def test_importing_every_module_loads_no_rospy():
    modules = sorted('.'.join(p.relative_to(SRC).with_suffix('').parts).replace('.__init__', '')
                     for p in (SRC / 'p2p_nav_core').rglob('*.py'))
    code = ('import importlib, sys\n'
            f'for m in {modules!r}:\n'
            '    importlib.import_module(m)\n'
            f'print(sorted(n for n in sys.modules if n.split(".")[0] in {ROS_RUNTIME!r}))\n')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert len(modules) > 20
    assert out == '[]', f'importing the core loaded {out}'
