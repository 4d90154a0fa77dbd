"""The package.xml files tell the truth about the Python the workspace runs (issue 11).

Every Python file of the workspace is parsed with ``ast`` (package src/, scripts/ and
test/ files, extensionless scripts with a python shebang, the top-level scripts/ and
conftest.py; the top-level files belong to the p2p_nav bringup package). Each imported
module (top level or inside a function) that is not in the standard library and not one
of the workspace's own packages is mapped to its dependency key (MODULE_KEYS). The test
fails when

* a file imports a third-party module that its package.xml does not declare (a module
  imported only by test files may be a test_depend; one imported by anything else must be
  a buildtool/build/exec depend), naming the module, the key, the package.xml and the
  file:line of the import;
* a package.xml declares a key that nothing of that package imports or otherwise uses.
  The other uses are the few explicit rules of :func:`other_uses` (CMakeLists.txt,
  launch and .test files, programs the package runs) and, for what no rule can see, a
  justification in JUSTIFIED;
* a workspace package imports another one without declaring it.

ROS-free: reads files only.
"""
import ast
import importlib.util
import os
import re
import sys
import sysconfig

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, '..', '..', '..', '..'))
SRC = os.path.join(REPO, 'catkin_ws', 'src')
ROOT_PACKAGE = 'p2p_nav'          # owner of scripts/ and conftest.py at the top level


def _load_deps():
    spec = importlib.util.spec_from_file_location('p2p_deps', os.path.join(REPO, 'scripts',
                                                                        'deps.py'))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


deps = _load_deps()

# Third-party module -> the dependency keys that provide it (any one of them will do).
MODULE_KEYS = {
    'yaml': ('python3-yaml',),
    'numpy': ('python3-numpy',),
    'pyproj': ('python3-pyproj',),
    'matplotlib': ('python3-matplotlib',),
    'serial': ('python3-serial',),
    'gpiozero': ('python3-gpiozero',),
    'spidev': ('python3-spidev',),
    'filterpy': ('python3-filterpy',),
    'shapely': ('python3-shapely',),
    'osqp': ('python3-osqp',),
    'scipy': ('python3-scipy',),
    'pytest': ('python3-pytest',),
    'hypothesis': ('python3-hypothesis',),
    'setuptools': ('python3-setuptools',),
    # catkin's own Python library: catkin depends on it on every platform
    'catkin_pkg': ('python3-catkin-pkg', 'catkin'),
    'rospy': ('rospy',),
    'genpy': ('genpy',),
    'rosgraph': ('rosgraph',),
    'roslib': ('roslib',),
    'rosnode': ('rosnode',),
    'rospkg': ('python3-rospkg',),
    'rosbag': ('rosbag',),
    'rostest': ('rostest',),
    'roslaunch': ('roslaunch',),
    'tf2_ros': ('tf2_ros',),
    'std_msgs': ('std_msgs',),
    'geometry_msgs': ('geometry_msgs',),
    'sensor_msgs': ('sensor_msgs',),
    'nav_msgs': ('nav_msgs',),
    'tf2_msgs': ('tf2_msgs',),
    'rosgraph_msgs': ('rosgraph_msgs',),
    'diagnostic_msgs': ('diagnostic_msgs',),
    'visualization_msgs': ('visualization_msgs',),
    'dynamic_reconfigure': ('dynamic_reconfigure',),
    'diagnostic_updater': ('diagnostic_updater',),
}

# Programs a package runs (a string constant in its Python, a command in its shell
# scripts) -> the key that provides the program.
PROGRAM_KEYS = {'rosrun': 'rosbash', 'roslaunch': 'roslaunch', 'roscore': 'roslaunch',
                'rosmaster': 'rosmaster', 'rostest': 'rostest', 'rosbag': 'rosbag',
                'rospack': 'rospack', 'rviz': 'rviz', 'catkin_make': 'catkin'}

# (package, key): why the key is declared although no rule above sees it used.
JUSTIFIED = {
    ('p2p_nav', 'keyboard_steering'):
        'the bringup installs every node of the robot; keyboard_steering is started by '
        'hand (rosrun keyboard_steering keyboard_steering), by no launch file',
    ('p2p_nav_testing', 'keyboard_steering'):
        'terminal.py runs the real keyboard_steering on a pseudo-terminal (rosrun '
        'keyboard_steering keyboard_steering) for the teleop and teach rostests',
    ('p2p_nav_core', 'python3-jinja2'):
        'osqp (control/mpc.py) requires it and imports it on import; declared so that apt '
        'installs it and pip, run with dependencies, does not fetch it from PyPI',
    ('p2p_nav_core', 'python3-joblib'):
        'a requirement of osqp (control/mpc.py); declared so that apt installs it and '
        'pip, run with dependencies, does not fetch it (and cloudpickle) from PyPI',
    ('p2p_nav', 'dynamic_reconfigure'):
        'test/rt_sim_reconfigure.py runs its dynparam tool (rosrun dynamic_reconfigure '
        'dynparam set), as a user does',
}


# ------------------------------------------------------------------------------ scanning

def _is_python(path):
    if path.endswith('.py'):
        return True
    if os.path.splitext(path)[1]:
        return False
    try:
        with open(path, 'rb') as f:
            first = f.readline(200)
    except OSError:
        return False
    return first.startswith(b'#!') and b'python' in first


def _shell_scripts_and_python(top, recurse=True):
    """(python files, other text scripts) under ``top``, no symlinks, no caches."""
    py, sh = [], []
    for dirpath, dirnames, filenames in os.walk(top):
        dirnames[:] = sorted(d for d in dirnames if d not in ('__pycache__', 'data')
                             and not os.path.islink(os.path.join(dirpath, d)))
        for name in sorted(filenames):
            path = os.path.join(dirpath, name)
            if os.path.islink(path):
                continue
            if _is_python(path):
                py.append(path)
            elif name.endswith('.sh') or (not os.path.splitext(name)[1]
                                          and _first_line(path).startswith('#!')):
                sh.append(path)
        if not recurse:
            break
    return py, sh


def _first_line(path):
    try:
        with open(path, 'rb') as f:
            return f.readline(200).decode('ascii', 'replace')
    except OSError:
        return ''


def workspace_files():
    """{package: {'python': [...], 'shell': [...], 'dir': path or None}}."""
    out = {}
    for name in sorted(os.listdir(SRC)):
        d = os.path.join(SRC, name)
        if os.path.isfile(os.path.join(d, 'package.xml')):
            py, sh = _shell_scripts_and_python(d)
            out[name] = {'python': py, 'shell': sh, 'dir': d}
    py, sh = _shell_scripts_and_python(os.path.join(REPO, 'scripts'), recurse=False)
    root_py = [os.path.join(REPO, n) for n in sorted(os.listdir(REPO))
               if n.endswith('.py') and os.path.isfile(os.path.join(REPO, n))]
    ci_py, ci_sh = _shell_scripts_and_python(os.path.join(REPO, '.ci'), recurse=False)
    out[ROOT_PACKAGE]['python'] += py + root_py + ci_py
    out[ROOT_PACKAGE]['shell'] += sh + ci_sh
    return out


def is_test_file(path):
    rel = os.path.relpath(path, REPO).split(os.sep)
    return 'test' in rel[:-1] or rel[-1] == 'conftest.py'


def imports_of(path):
    """[(top-level module, line)] of every absolute import in the file."""
    with open(path, encoding='utf-8') as f:
        tree = ast.parse(f.read(), path)
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name.split('.')[0], node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.append((node.module.split('.')[0], node.lineno))
    return out


_STDLIB_DIR = os.path.realpath(sysconfig.get_paths()['stdlib'])


def is_stdlib(module):
    names = getattr(sys, 'stdlib_module_names', None)      # Python >= 3.10
    if names is not None:
        return module in names
    if module in sys.builtin_module_names:
        return True
    spec = importlib.util.find_spec(module)
    origin = getattr(spec, 'origin', None) or ''
    return (origin == 'built-in' or origin == 'frozen'
            or (os.path.realpath(origin).startswith(_STDLIB_DIR)
                and 'packages' not in origin))


def own_modules(files):
    """Python modules of the workspace -> the catkin package they belong to (the
    packages' src/ Python packages, their generated msg/srv modules, test helpers)."""
    out = {}
    for pkg, info in files.items():
        out[pkg] = pkg                                 # generated <pkg>.msg / <pkg>.srv
        src = os.path.join(info['dir'], 'src')
        if os.path.isdir(src):
            for name in os.listdir(src):
                if os.path.isfile(os.path.join(src, name, '__init__.py')):
                    out[name] = pkg
    return out


def local_module(module, path):
    """A module next to the importing file (a test helper, conftest)."""
    d = os.path.dirname(path)
    return (os.path.isfile(os.path.join(d, module + '.py'))
            or os.path.isdir(os.path.join(d, module)))


def declarations():
    """{package: {key: set(kinds)}} of every package.xml, and the package.xml paths."""
    out, paths = {}, {}
    for path in deps.package_xml_files(SRC):
        name, kinds = deps.read_package(path)
        paths[name] = path
        for kind, key in kinds:
            out.setdefault(name, {}).setdefault(key, set()).add(kind)
    return out, paths


_FIND_PACKAGE = re.compile(r'find_package\s*\(([^)]*)\)', re.S)
_CATKIN_DEPENDS = re.compile(r'CATKIN_DEPENDS([^)]*)\)', re.S)
_PKG_ATTR = re.compile(r'\bpkg="([^"$]+)"|\$\(find ([A-Za-z0-9_]+)\)')


def other_uses(pkg, info):
    """{key: reason} of the uses no import shows: the explicit rules."""
    used = {}
    d = info['dir']
    cmake = os.path.join(d, 'CMakeLists.txt')
    text = open(cmake).read() if os.path.isfile(cmake) else ''
    text = re.sub(r'#[^\n]*', '', text)
    for m in _FIND_PACKAGE.finditer(text):
        words = m.group(1).split()
        used.setdefault(words[0], 'find_package in CMakeLists.txt')
        if 'COMPONENTS' in words:
            for w in words[words.index('COMPONENTS') + 1:]:
                used.setdefault(w, 'a catkin component in CMakeLists.txt')
    for m in _CATKIN_DEPENDS.finditer(text):
        for w in m.group(1).split():
            used.setdefault(w, 'catkin_package(CATKIN_DEPENDS) in CMakeLists.txt')
    if re.search(r'\b(add_message_files|add_service_files|generate_messages)\s*\(', text):
        used.setdefault('message_generation', 'msg/srv generation in CMakeLists.txt')
    # launch and rostest files: the packages they start, rostest running the .test files
    for sub in ('launch', 'test'):
        folder = os.path.join(d, sub)
        if not os.path.isdir(folder):
            continue
        for name in sorted(os.listdir(folder)):
            if not name.endswith(('.launch', '.test')):
                continue
            content = open(os.path.join(folder, name)).read()
            for m in _PKG_ATTR.finditer(content):
                used.setdefault(m.group(1) or m.group(2), f'{sub}/{name}')
            if name.endswith('.launch'):
                used.setdefault('roslaunch', f'launch/{name} is run with roslaunch')
            if name.endswith('.test'):
                used.setdefault('rostest', f'test/{name} is run with rostest')
    for key, prog, where, _ in program_uses(info):
        used.setdefault(key, f'{where} runs {prog}')
    return used


def program_uses(info):
    """[(key, program, file:line, from a test file)] of the programs a package runs: in
    its Python, a list or tuple literal starting with a program name (the argv of
    ``subprocess.Popen(['rosrun', ...])``); in its shell scripts, a command word."""
    out = []
    for path in info['python']:
        with open(path, encoding='utf-8') as f:
            tree = ast.parse(f.read(), path)
        for n in ast.walk(tree):
            if not (isinstance(n, (ast.List, ast.Tuple)) and n.elts):
                continue
            first = n.elts[0]
            if isinstance(first, ast.Constant) and first.value in PROGRAM_KEYS:
                out.append((PROGRAM_KEYS[first.value], first.value,
                            f'{os.path.relpath(path, REPO)}:{n.lineno}', is_test_file(path)))
    for path in info['shell']:
        with open(path, errors='replace') as f:
            for i, line in enumerate(f, 1):
                line = line.split('#', 1)[0]
                for prog, key in PROGRAM_KEYS.items():
                    if re.search(r'(^|[\s;&|(`"])' + re.escape(prog) + r'(["\s;)]|$)', line):
                        out.append((key, prog, f'{os.path.relpath(path, REPO)}:{i}', True))
    return out


# ---------------------------------------------------------------------------- analysis

def problems():
    files = workspace_files()
    declared, xml_paths = declarations()
    own = own_modules(files)
    missing, unused = [], []
    used_keys = {pkg: {} for pkg in files}              # key -> where
    for pkg, info in files.items():
        have = declared.get(pkg, {})
        xml = os.path.relpath(xml_paths[pkg], REPO)
        for path in info['python']:
            rel = os.path.relpath(path, REPO)
            test = is_test_file(path)
            for module, line in imports_of(path):
                if module == '__future__' or is_stdlib(module) or local_module(module, path):
                    continue
                if module in own:
                    keys = (own[module],)
                    if own[module] == pkg:
                        continue
                elif module in MODULE_KEYS:
                    keys = MODULE_KEYS[module]
                else:
                    missing.append(f'{rel}:{line}: imports {module!r}, which is neither the '
                                   f'standard library, nor the workspace, nor in '
                                   f'MODULE_KEYS of {os.path.relpath(__file__, REPO)}: add '
                                   f'its dependency key there and declare it in {xml}')
                    continue
                for k in keys:
                    used_keys[pkg].setdefault(k, f'{rel}:{line}')
                ok_kinds = [have.get(k, set()) for k in keys]
                if test:
                    ok = any(ok_kinds)
                else:
                    ok = any(kinds - {'test_depends'} for kinds in ok_kinds)
                if not ok:
                    what = 'a test_depend' if test else 'an exec_depend (or build/buildtool)'
                    extra = (f' (only as test_depend: {rel} is not a test)'
                             if any(ok_kinds) else '')
                    missing.append(f'{rel}:{line}: imports {module!r} (key '
                                   f'{" or ".join(keys)}), which {xml} does not declare as '
                                   f'{what}{extra}')
        for key, prog, where, test in program_uses(info):
            kinds = have.get(key, set())
            if not (kinds if test else kinds - {'test_depends'}):
                what = 'declare' if test else 'declare as an exec_depend'
                missing.append(f'{where}: runs {prog!r} (key {key}), which {xml} does not '
                               f'{what}')
        uses = other_uses(pkg, info)
        for key in sorted(have):
            if key in used_keys[pkg] or key in uses or (pkg, key) in JUSTIFIED:
                continue
            unused.append(f'{xml}: declares {key!r} ({", ".join(sorted(have[key]))}), but '
                          f'nothing in {pkg} imports or uses it: remove it, or justify it '
                          f'in JUSTIFIED of {os.path.relpath(__file__, REPO)}')
    return missing, unused


def test_every_import_is_declared():
    missing, _ = problems()
    assert not missing, 'undeclared dependencies:\n  ' + '\n  '.join(missing)


def test_every_declaration_is_used():
    _, unused = problems()
    assert not unused, 'declared but unused:\n  ' + '\n  '.join(unused)


def test_justifications_are_still_needed():
    declared, _ = declarations()
    for (pkg, key), why in JUSTIFIED.items():
        assert key in declared.get(pkg, {}), f'JUSTIFIED ({pkg}, {key}): no longer declared'
        assert why


def test_module_keys_are_in_the_table():
    # every key a module maps to resolves on both platforms (scripts/deps.py KEYS)
    for module, keys in MODULE_KEYS.items():
        for k in keys:
            assert k in deps.KEYS, (module, k)
    for key in PROGRAM_KEYS.values():
        assert key in deps.KEYS, key


def test_the_scan_sees_the_workspace():
    """The scanner finds what it must (a scan that finds nothing proves nothing)."""
    files = workspace_files()
    rel = {os.path.relpath(p, REPO) for info in files.values() for p in info['python']}
    for must in ('conftest.py', 'scripts/deps.py', 'scripts/evaluate_run',
                 'catkin_ws/src/motor_driver/src/motor_driver/hardware.py',
                 'catkin_ws/src/motor_driver/test/test_driver.py',
                 'catkin_ws/src/motor_driver/scripts/motor_driver',
                 'catkin_ws/src/motor_driver/setup.py',
                 'catkin_ws/src/p2p_nav/scripts/record_run'):
        assert must in rel, must
    assert 'scripts/sim.sh' in {os.path.relpath(p, REPO) for p in files['p2p_nav']['shell']}
    assert ('gpiozero', ) == tuple(m for m, _ in imports_of(os.path.join(
        SRC, 'motor_driver', 'src', 'motor_driver', 'hardware.py')) if m == 'gpiozero')[:1]


def test_stdlib_detection():
    for m in ('os', 'sys', 'xmlrpc', 'http', 'dataclasses', 'importlib'):
        assert is_stdlib(m), m
    for m in ('yaml', 'numpy', 'rospy', 'pytest'):
        assert not is_stdlib(m), m


@pytest.mark.parametrize('module, key', [('gpiozero', 'python3-gpiozero'),
                                         ('filterpy', 'python3-filterpy')])
def test_a_dropped_declaration_is_caught(monkeypatch, module, key):
    """Without its declaration, an imported module is reported with its key, the
    package.xml and the file that imports it."""
    real = deps.read_package

    def without(path, use_catkin_pkg=None):
        name, kinds = real(path, use_catkin_pkg)
        return name, [(k, d) for k, d in kinds if d != key]

    monkeypatch.setattr(deps, 'read_package', without)
    missing, _ = problems()
    hits = [m for m in missing if f"imports {module!r}" in m]
    assert hits, missing
    assert all(key in m and 'package.xml' in m for m in hits), hits
