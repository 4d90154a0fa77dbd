#!/usr/bin/python3
"""What the p2p_nav workspace needs, from its package.xml files: apt and pip, per platform.

The package.xml files are the truth (as rosdep treats them elsewhere). This tool reads
every dependency of every package.xml in catkin_ws/src (buildtool, build, build_export,
buildtool_export, exec and test depends, ``condition`` attributes evaluated with
ROS_VERSION=1, ROS_PYTHON_VERSION=3), drops the workspace's own packages, and resolves
each key with the one table below (KEYS) for the platform:

  debian   Debian 12/13 with Debian's own ROS 1 packages (ROS_DISTRO=Debian)
  noetic   Ubuntu 20.04 with ROS Noetic in /opt/ros/noetic

A key resolves to apt packages, or to a PyPI requirement of scripts/requirements-pip.txt
(pinned ``name==version`` with its import name). PLATFORM_EXTRAS are what the platform
itself needs beyond the keys (build tools, ros-environment on Debian 13, ...). A key
missing from the table is an error naming the package.xml and the key.

  deps.py platform                 the platform of this machine (debian or noetic)
  deps.py [--platform P] list      every declared key, where it is declared, what it is
  deps.py [--platform P] resolve   apt packages and pip requirements, one per line
  deps.py [--platform P] missing   what is not installed, one per line ("apt NAME",
                                   "pip REQUIREMENT IMPORT"); exit 0 when nothing is
                                   missing, 1 when something is

P2P_WITH_GUI=0 leaves out the GUI keys (rviz) and the GUI extras. Reads package.xml with
catkin_pkg; on a fresh machine without it, with a small parser of its own that gives the
same result (unit-tested). ROS-free; run it with /usr/bin/python3.
"""
import argparse
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
SRC = os.path.join(REPO, 'catkin_ws', 'src')
REQUIREMENTS = os.path.join(HERE, 'requirements-pip.txt')
PLATFORMS = ('debian', 'noetic')
CONDITION_CONTEXT = {'ROS_VERSION': '1', 'ROS_PYTHON_VERSION': '3'}
DEPEND_KINDS = ('buildtool_depends', 'buildtool_export_depends', 'build_depends',
                'build_export_depends', 'exec_depends', 'test_depends')


def _ros(name, debian):
    """A ROS package: Debian's package names, and ros-noetic-<name> on Noetic."""
    return {'debian': list(debian), 'noetic': ['ros-noetic-' + name.replace('_', '-')]}


def _same(name):
    """A key that is the distribution's package name on Debian and on Ubuntu 20.04."""
    return {'debian': [name], 'noetic': [name]}


# The one table: dependency key -> {platform: [apt package | 'pip:<name>']}. 'pip:<name>'
# is the line of scripts/requirements-pip.txt whose requirement is <name>==<version>.
# Debian splits a ROS package into its Python module (python3-*), its msg/CMake files
# (ros-*, lib*-dev) and tools; the names were read off Debian 12 with dpkg -S.
KEYS = {
    # build
    'catkin': _ros('catkin', ['catkin']),
    'message_generation': _ros('message_generation', ['ros-message-generation']),
    'message_runtime': _ros('message_runtime', ['ros-message-runtime']),
    'python3-setuptools': _same('python3-setuptools'),
    'python3-catkin-pkg': _same('python3-catkin-pkg'),
    # ROS client library and tools
    'rospy': _ros('rospy', ['python3-rospy']),
    'genpy': _ros('genpy', ['python3-genpy']),
    'rosgraph': _ros('rosgraph', ['python3-rosgraph']),
    'roslib': _ros('roslib', ['python3-roslib']),
    'rosnode': _ros('rosnode', ['python3-rosnode']),
    'python3-rospkg': _same('python3-rospkg'),
    'rosbash': _ros('rosbash', ['rosbash']),                   # rosrun
    'rospack': _ros('rospack', ['rospack-tools']),             # rospack
    'rosmaster': _ros('rosmaster', ['python3-rosmaster']),     # rosmaster
    'roslaunch': _ros('roslaunch', ['python3-roslaunch']),     # roslaunch, roscore, cmake
    'rostest': _ros('rostest', ['python3-rostest', 'librostest-dev']),   # rostest, cmake
    'rosbag': _ros('rosbag', ['python3-rosbag']),              # module and rosbag record
    'tf2_ros': _ros('tf2_ros', ['python3-tf2-ros']),
    'rviz': _ros('rviz', ['rviz']),
    # live tuning: the Python server/client and dynparam, and the CMake macro that generates
    # <Name>Config.py from a .cfg (it pulls in roscpp's headers: the generator writes C++ too)
    'dynamic_reconfigure': _ros('dynamic_reconfigure',
                                ['python3-dynamic-reconfigure',
                                 'libdynamic-reconfigure-config-init-mutex-dev']),
    'diagnostic_updater': _ros('diagnostic_updater', ['python3-diagnostic-updater']),
    # messages; libstd-msgs-dev has std_msgsConfig.cmake for generate_messages(std_msgs)
    'std_msgs': _ros('std_msgs', ['ros-std-msgs', 'python3-std-msgs', 'libstd-msgs-dev']),
    'geometry_msgs': _ros('geometry_msgs', ['ros-geometry-msgs', 'python3-geometry-msgs']),
    'sensor_msgs': _ros('sensor_msgs', ['ros-sensor-msgs', 'python3-sensor-msgs']),
    'nav_msgs': _ros('nav_msgs', ['ros-nav-msgs', 'python3-nav-msgs']),
    'tf2_msgs': _ros('tf2_msgs', ['ros-tf2-msgs', 'python3-tf2-msgs']),
    'rosgraph_msgs': _ros('rosgraph_msgs', ['python3-rosgraph-msgs']),
    'diagnostic_msgs': _ros('diagnostic_msgs', ['ros-diagnostic-msgs', 'python3-diagnostic-msgs']),
    'visualization_msgs': _ros('visualization_msgs',
                               ['ros-visualization-msgs', 'python3-visualization-msgs']),
    # Python libraries (rosdep keys are Debian's package names)
    'python3-numpy': _same('python3-numpy'),
    'python3-pyproj': _same('python3-pyproj'),
    'python3-yaml': _same('python3-yaml'),
    'python3-matplotlib': _same('python3-matplotlib'),
    'python3-serial': _same('python3-serial'),
    'python3-gpiozero': _same('python3-gpiozero'),
    # Debian has spidev since 2022 (bookworm); Ubuntu 20.04 has none
    'python3-spidev': {'debian': ['python3-spidev'], 'noetic': ['pip:spidev']},
    'python3-pytest': _same('python3-pytest'),
    'python3-hypothesis': _same('python3-hypothesis'),
    # not packaged by Debian or Ubuntu 20.04
    'python3-filterpy': {'debian': ['pip:filterpy'], 'noetic': ['pip:filterpy']},
    # the shapely 2 API (offset_curve): Debian 12's python3-shapely is 1.8 and Ubuntu
    # 20.04's 1.7, so the pinned 2.0.6 from PyPI everywhere (wheels for cp38..cp313,
    # x86_64 and aarch64)
    'python3-shapely': {'debian': ['pip:shapely'], 'noetic': ['pip:shapely']},
    # the MPC's QP solver: not packaged by Debian or Ubuntu 20.04; the pinned 1.1.3 has
    # wheels for cp38, cp311 and cp313 on x86_64 and aarch64. Its requirements (numpy,
    # scipy, jinja2, joblib, setuptools) are keys of their own, installed by apt first
    'python3-osqp': {'debian': ['pip:osqp'], 'noetic': ['pip:osqp']},
    'python3-scipy': _same('python3-scipy'),
    'python3-jinja2': _same('python3-jinja2'),
    'python3-joblib': _same('python3-joblib'),
}

# Keys left out with P2P_WITH_GUI=0 (the rviz screenshot test is then skipped).
GUI_KEYS = ('rviz',)

# What the platform needs that no package.xml says, each with its reason.
PLATFORM_EXTRAS = {
    'debian': {
        'base': [
            # Debian 13's catkin does not pull it in; without its profile.d hooks
            # ROS_PACKAGE_PATH stays empty after sourcing devel/setup.bash
            'ros-environment',
            'cmake', 'g++', 'make',      # catkin_make (a catkin project compiles C/C++)
            'python3-pip',               # installs scripts/requirements-pip.txt
            'catkin-lint',               # developers' lint of package.xml / CMakeLists.txt
            # command-line tools the README and docs/interfaces.md have users run
            'python3-rosmsg',            # rossrv show point_creator/GetPoint
            'python3-rostopic',          # rostopic pub sim_fault ...
        ],
        'gui': ['xvfb', 'imagemagick'],  # sim_rviz screenshot test: Xvfb, import, convert
    },
    'noetic': {
        'base': ['cmake', 'g++', 'make', 'python3-pip', 'python3-catkin-lint',
                 'python3-dev',          # pip builds spidev (C) from source on Ubuntu 20.04
                 'ros-noetic-rosmsg', 'ros-noetic-rostopic'],
        'gui': ['xvfb', 'imagemagick'],
    },
}


class DepsError(Exception):
    """A declaration the table cannot resolve, or an unreadable input."""


# ----------------------------------------------------------------------------- package.xml

class Dep:
    """One declared dependency: ``key`` in package ``package`` (file ``path``), ``kind``
    as catkin_pkg names it (e.g. exec_depends)."""

    def __init__(self, path, package, kind, key):
        self.path, self.package, self.kind, self.key = path, package, kind, key

    def __repr__(self):
        return f'Dep({self.package}, {self.kind}, {self.key})'


def package_xml_files(src=SRC):
    out = []
    for name in sorted(os.listdir(src)):
        path = os.path.join(src, name, 'package.xml')
        if os.path.isfile(path):
            out.append(path)
    return out


def _read_with_catkin_pkg(path):
    from catkin_pkg.package import parse_package
    pkg = parse_package(path)
    pkg.evaluate_conditions(dict(CONDITION_CONTEXT))
    deps = []
    for kind in DEPEND_KINDS:
        for d in getattr(pkg, kind):
            if d.evaluated_condition is not False:
                deps.append((kind, d.name))
    return pkg.name, deps


_CONDITION = re.compile(r'^\s*\$(\w+)\s*(==|!=)\s*(\w+)\s*$')
_TAGS = {'buildtool_depend': ['buildtool_depends'],
         'buildtool_export_depend': ['buildtool_export_depends'],
         'build_depend': ['build_depends'], 'build_export_depend': ['build_export_depends'],
         'exec_depend': ['exec_depends'], 'test_depend': ['test_depends'],
         'depend': ['build_depends', 'build_export_depends', 'exec_depends'],
         'run_depend': ['build_export_depends', 'exec_depends']}


def _condition_holds(text, path):
    if text is None:
        return True
    m = _CONDITION.match(text)
    if not m:
        raise DepsError(f'{path}: condition {text!r} needs catkin_pkg '
                        f'(install python3-catkin-pkg)')
    value = CONDITION_CONTEXT.get(m.group(1), '')
    return (value == m.group(3)) == (m.group(2) == '==')


def _read_without_catkin_pkg(path):
    """package.xml format 2/3 read with ElementTree: the dependency tags and simple
    ``$VAR == value`` conditions (enough for a fresh machine; catkin_pkg reads the rest)."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        raise DepsError(f'{path}: {e}') from e
    deps = []
    for el in root:
        for kind in _TAGS.get(el.tag, ()):
            if _condition_holds(el.get('condition'), path):
                # catkin_pkg lists a kind's own tags first, then the <depend> ones
                deps.append((kind, el.tag == 'depend', (el.text or '').strip()))
    order = {k: i for i, k in enumerate(DEPEND_KINDS)}
    deps.sort(key=lambda d: (order[d[0]], d[1]))  # catkin_pkg's order: by kind, then file
    deps = [(kind, key) for kind, _, key in deps]
    return root.findtext('name').strip(), deps


def read_package(path, use_catkin_pkg=None):
    """(package name, [(kind, key)]) of one package.xml."""
    if use_catkin_pkg is None:
        try:
            import catkin_pkg.package  # noqa: F401
            use_catkin_pkg = True
        except ImportError:
            use_catkin_pkg = False
    return (_read_with_catkin_pkg if use_catkin_pkg else _read_without_catkin_pkg)(path)


def declared(src=SRC, use_catkin_pkg=None):
    """(workspace package names, [Dep]) with the workspace's own packages dropped."""
    read = [(path,) + read_package(path, use_catkin_pkg) for path in package_xml_files(src)]
    own = {name for _, name, _ in read}
    deps = [Dep(path, name, kind, key) for path, name, kinds in read
            for kind, key in kinds if key not in own]
    return own, deps


# ---------------------------------------------------------------------------- resolution

def read_requirements(path=REQUIREMENTS):
    """{name: (requirement, import name)} of the requirements file ('name==version
    import-name' per line, # comments)."""
    out = {}
    with open(path) as f:
        for n, line in enumerate(f, 1):
            line = line.split('#', 1)[0].strip()
            if not line:
                continue
            parts = line.split()
            if len(parts) != 2 or not re.match(r'^[A-Za-z0-9_.-]+==[A-Za-z0-9_.]+$', parts[0]):
                raise DepsError(f'{path}:{n}: want "name==version import-name", got {line!r}')
            out[parts[0].split('==')[0].lower()] = (parts[0], parts[1])
    return out


def with_gui():
    return os.environ.get('P2P_WITH_GUI', '1') != '0'


def resolve(deps, platform, gui=True, requirements=None):
    """(apt packages, [(requirement, import name)]) for ``deps`` and the platform's
    extras, each once, in a stable order."""
    if platform not in PLATFORMS:
        raise DepsError(f'unknown platform {platform!r} (one of {", ".join(PLATFORMS)})')
    reqs = read_requirements() if requirements is None else requirements
    apt, pip = [], []
    for d in deps:
        if d.key not in KEYS:
            raise DepsError(f'{d.path}: dependency key {d.key!r} ({d.kind[:-1]}) is not '
                            f'in the table of scripts/deps.py (KEYS): add what it is on '
                            f'{" and ".join(PLATFORMS)}')
        if d.key in GUI_KEYS and not gui:
            continue
        for item in KEYS[d.key][platform]:
            if item.startswith('pip:'):
                name = item[4:]
                if name not in reqs:
                    raise DepsError(f'{d.path}: {d.key!r} is pip {name!r} on {platform}, '
                                    f'which scripts/requirements-pip.txt does not pin')
                if reqs[name] not in pip:
                    pip.append(reqs[name])
            elif item not in apt:
                apt.append(item)
    extras = PLATFORM_EXTRAS[platform]
    for item in extras['base'] + (extras['gui'] if gui else []):
        if item not in apt:
            apt.append(item)
    return apt, pip


def detect_platform(os_release='/etc/os-release', noetic_setup='/opt/ros/noetic/setup.bash'):
    info = {}
    try:
        with open(os_release) as f:
            for line in f:
                k, _, v = line.strip().partition('=')
                info[k] = v.strip('"')
    except OSError as e:
        raise DepsError(f'cannot read {os_release}: unknown platform') from e
    if os.path.isfile(noetic_setup) or (info.get('ID') == 'ubuntu'
                                        and info.get('VERSION_ID') == '20.04'):
        return 'noetic'
    if info.get('ID') == 'debian' or 'debian' in info.get('ID_LIKE', '').split():
        return 'debian'
    raise DepsError(f'unsupported platform {info.get("PRETTY_NAME", "unknown")}: use '
                    f'Debian 12/13 or Ubuntu 20.04 with ROS Noetic')


# ---------------------------------------------------------------------- what is missing

def missing_apt(names):
    if not names:
        return []
    proc = subprocess.run(['dpkg-query', '-W', '-f=${Package} ${Status}\\n'] + list(names),
                          stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    installed = {line.split()[0].split(':')[0] for line in proc.stdout.splitlines()
                 if line.endswith(' install ok installed')}
    return [n for n in names if n not in installed]


PIP_CHECK = '''
import importlib, importlib.metadata, sys
importlib.import_module(sys.argv[1])
sys.exit(0 if importlib.metadata.version(sys.argv[2]) == sys.argv[3] else 1)
'''


def missing_pip(reqs, python=sys.executable):
    """The requirements not installed at their pinned version for ``python``: an import
    that fails, or another version (a distribution's older package would import)."""
    out = []
    for req, module in reqs:
        name, version = req.split('==')
        ok = subprocess.run([python, '-c', PIP_CHECK, module, name, version],
                            stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL).returncode == 0
        if not ok:
            out.append((req, module))
    return out


# ---------------------------------------------------------------------------------- CLI

def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--platform', choices=PLATFORMS, help='default: this machine\'s')
    ap.add_argument('command', choices=('platform', 'list', 'resolve', 'missing'))
    a = ap.parse_args(argv)
    try:
        platform = a.platform or detect_platform()
        if a.command == 'platform':
            print(platform)
            return 0
        _, deps = declared()
        gui = with_gui()
        if a.command == 'list':
            for d in deps:
                items = KEYS.get(d.key, {}).get(platform, ['?'])
                print(f'{d.package:18s} {d.kind:24s} {d.key:20s} -> {" ".join(items)}')
            return 0
        apt, pip = resolve(deps, platform, gui)
        if a.command == 'missing':
            apt, pip = missing_apt(apt), missing_pip(pip)
        for name in apt:
            print(f'apt {name}')
        for req, module in pip:
            print(f'pip {req} {module}')
        return 1 if a.command == 'missing' and (apt or pip) else 0
    except DepsError as e:
        print(f'deps.py: ERROR: {e}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
