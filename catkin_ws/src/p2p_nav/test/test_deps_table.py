"""scripts/deps.py: its one table resolves every package.xml key on both platforms, to
names that exist; its package.xml reading equals catkin_pkg's; its errors name the file.

ROS-free. The Debian names are checked against this machine's ``apt-cache pkgnames``
(skipped where apt-cache is absent or has no package lists); the Ubuntu 20.04 names
cannot be checked here and follow the rules the tests below pin down.
"""
import importlib.util
import os
import shutil
import subprocess

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, '..', '..', '..', '..'))


def _load_deps():
    spec = importlib.util.spec_from_file_location('p2p_deps', os.path.join(REPO, 'scripts',
                                                                        'deps.py'))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


deps = _load_deps()


def test_every_declared_key_resolves_on_every_platform():
    own, declared = deps.declared()
    assert {'p2p_nav', 'p2p_nav_core', 'motor_driver'} <= own
    assert declared and not any(d.key in own for d in declared)
    for platform in deps.PLATFORMS:
        apt, pip = deps.resolve(declared, platform)
        assert apt and len(apt) == len(set(apt))
        assert ('filterpy==1.4.5', 'filterpy') in pip, pip


def test_the_gpiozero_case_resolves():
    # issue 11: motor_driver declares python3-gpiozero and python3-spidev; both reach apt
    _, declared = deps.declared()
    apt, _ = deps.resolve(declared, 'debian')
    assert 'python3-gpiozero' in apt and 'python3-spidev' in apt
    assert 'python3-sklearn' not in apt and 'python3-nmea2' not in apt


def test_osqp_is_pip_and_its_requirements_apt():
    # control/mpc.py: osqp pinned from PyPI; what pip would otherwise fetch with it
    # (setup.sh runs pip with dependencies) is installed by apt before pip runs
    _, declared = deps.declared()
    for platform in deps.PLATFORMS:
        apt, pip = deps.resolve(declared, platform)
        assert ('osqp==1.1.3', 'osqp') in pip, (platform, pip)
        assert {'python3-numpy', 'python3-scipy', 'python3-jinja2', 'python3-joblib',
                'python3-setuptools'} <= set(apt), (platform, apt)
        assert not {'scipy', 'jinja2', 'joblib', 'numpy'} & {r.split('==')[0] for r, _ in pip}


def test_debian_13_gets_ros_environment():
    apt, _ = deps.resolve([], 'debian')
    assert 'ros-environment' in apt


def test_table_entries_are_well_formed():
    reqs = deps.read_requirements()
    for key, by_platform in deps.KEYS.items():
        assert set(by_platform) == set(deps.PLATFORMS), key
        for platform, items in by_platform.items():
            assert items, (key, platform)
            for item in items:
                if item.startswith('pip:'):
                    assert item[4:] in reqs, (key, platform, item)
                else:
                    assert item == item.lower() and ' ' not in item, (key, item)
        if key.startswith('python3-'):
            # rosdep's Python keys are Debian's package names (or pip where Debian has none)
            assert by_platform['debian'] in ([key], ['pip:' + key[len('python3-'):]]), key
        else:
            # ROS packages: ros-noetic-<name with dashes> on Noetic
            assert by_platform['noetic'] == ['ros-noetic-' + key.replace('_', '-')], key


def test_every_requirement_is_used_by_the_table():
    used = {item[4:] for by in deps.KEYS.values() for items in by.values() for item in items
            if item.startswith('pip:')}
    reqs = deps.read_requirements()
    assert set(reqs) == used
    for name, (req, module) in reqs.items():
        assert req.startswith(name + '==') and module.isidentifier(), (req, module)


def _apt_names():
    if shutil.which('apt-cache') is None:
        pytest.skip('no apt-cache on this machine')
    names = set(subprocess.run(['apt-cache', 'pkgnames'], stdout=subprocess.PIPE,
                               stderr=subprocess.DEVNULL, text=True).stdout.split())
    if len(names) < 1000:
        pytest.skip('apt has no package lists (run apt-get update)')
    return names


def test_every_debian_name_exists():
    names = _apt_names()
    wanted = {item for by in deps.KEYS.values() for item in by['debian']
              if not item.startswith('pip:')}
    wanted |= set(deps.PLATFORM_EXTRAS['debian']['base'] + deps.PLATFORM_EXTRAS['debian']['gui'])
    missing = sorted(wanted - names)
    assert not missing, f'not in this machine\'s apt lists: {missing}'


def test_gui_keys_and_extras_follow_p2p_with_gui(monkeypatch):
    _, declared = deps.declared()
    with_gui, _ = deps.resolve(declared, 'debian', gui=True)
    without, _ = deps.resolve(declared, 'debian', gui=False)
    assert {'rviz', 'xvfb', 'imagemagick'} <= set(with_gui)
    assert not {'rviz', 'xvfb', 'imagemagick'} & set(without)
    monkeypatch.setenv('P2P_WITH_GUI', '0')
    assert deps.with_gui() is False
    monkeypatch.delenv('P2P_WITH_GUI')
    assert deps.with_gui() is True


def test_a_key_missing_from_the_table_names_the_file_and_the_key():
    dep = deps.Dep('/ws/src/foo/package.xml', 'foo', 'exec_depends', 'python3-frobnicate')
    with pytest.raises(deps.DepsError) as e:
        deps.resolve([dep], 'debian')
    assert '/ws/src/foo/package.xml' in str(e.value) and "'python3-frobnicate'" in str(e.value)


def test_a_pip_key_without_a_pinned_requirement_is_an_error():
    dep = deps.Dep('/ws/src/foo/package.xml', 'foo', 'exec_depends', 'python3-filterpy')
    with pytest.raises(deps.DepsError) as e:
        deps.resolve([dep], 'debian', requirements={})
    assert 'filterpy' in str(e.value) and 'requirements-pip.txt' in str(e.value)


def test_requirements_lines_must_be_pinned(tmp_path):
    bad = tmp_path / 'req.txt'
    bad.write_text('filterpy>=1.4   filterpy\n')
    with pytest.raises(deps.DepsError, match=r'req.txt:1'):
        deps.read_requirements(str(bad))


def test_reader_without_catkin_pkg_equals_catkin_pkg():
    pytest.importorskip('catkin_pkg')
    for path in deps.package_xml_files():
        assert deps.read_package(path, use_catkin_pkg=False) == \
            deps.read_package(path, use_catkin_pkg=True), path


def test_conditions(tmp_path):
    xml = tmp_path / 'package.xml'
    xml.write_text('<?xml version="1.0"?>\n<package format="3"><name>foo</name>'
                   '<version>0.0.0</version><description>d</description>'
                   '<maintainer email="m@example.org">m</maintainer><license>MIT</license>'
                   '<buildtool_depend>catkin</buildtool_depend>'
                   '<exec_depend condition="$ROS_PYTHON_VERSION == 2">python-yaml</exec_depend>'
                   '<exec_depend condition="$ROS_PYTHON_VERSION == 3">python3-yaml</exec_depend>'
                   '<depend>rospy</depend></package>\n')
    want = ('foo', [('buildtool_depends', 'catkin'), ('build_depends', 'rospy'),
                    ('build_export_depends', 'rospy'), ('exec_depends', 'python3-yaml'),
                    ('exec_depends', 'rospy')])
    assert deps.read_package(str(xml), use_catkin_pkg=False) == want
    if importlib.util.find_spec('catkin_pkg') is not None:
        assert deps.read_package(str(xml), use_catkin_pkg=True) == want


@pytest.mark.parametrize('os_release, noetic_setup, want', [
    ('ID=debian\nVERSION_ID="12"\n', False, 'debian'),
    ('ID=debian\nVERSION_ID="13"\n', False, 'debian'),
    ('ID=raspbian\nID_LIKE=debian\n', False, 'debian'),
    ('ID=ubuntu\nVERSION_ID="20.04"\nID_LIKE=debian\n', False, 'noetic'),
    ('ID=ubuntu\nVERSION_ID="22.04"\nID_LIKE=debian\n', True, 'noetic'),
    ('ID=fedora\nVERSION_ID="40"\n', False, None),
])
def test_detect_platform(tmp_path, os_release, noetic_setup, want):
    f = tmp_path / 'os-release'
    f.write_text(os_release)
    setup = tmp_path / 'setup.bash'
    if noetic_setup:
        setup.write_text('')
    if want is None:
        with pytest.raises(deps.DepsError, match='unsupported'):
            deps.detect_platform(str(f), str(setup))
    else:
        assert deps.detect_platform(str(f), str(setup)) == want


def test_cli_resolve_and_missing_exit_codes(capsys, monkeypatch):
    assert deps.main(['--platform', 'debian', 'resolve']) == 0
    out = capsys.readouterr().out.split('\n')
    assert 'apt python3-gpiozero' in out and 'pip filterpy==1.4.5 filterpy' in out
    monkeypatch.setattr(deps, 'missing_apt', lambda names: ['python3-gpiozero'])
    monkeypatch.setattr(deps, 'missing_pip', lambda reqs: [])
    assert deps.main(['--platform', 'debian', 'missing']) == 1
    assert capsys.readouterr().out == 'apt python3-gpiozero\n'
    monkeypatch.setattr(deps, 'missing_apt', lambda names: [])
    assert deps.main(['--platform', 'debian', 'missing']) == 0
    assert capsys.readouterr().out == ''
