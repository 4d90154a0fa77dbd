"""scripts/ros_env.sh: ROS over loopback unless the user chose the network (issue 11).

Sourced by sim.sh, test.sh and fault_report after setup. Runs bash with a clean
environment; needs the built workspace (catkin_ws/devel/setup.bash).
"""
import os
import shutil
import subprocess

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, '..', '..', '..', '..'))
ROS_ENV = os.path.join(REPO, 'scripts', 'ros_env.sh')
NAMES = ('ROS_IP', 'ROS_HOSTNAME', 'ROS_MASTER_URI')

pytestmark = pytest.mark.skipif(
    shutil.which('bash') is None
    or not os.path.isfile(os.path.join(REPO, 'catkin_ws', 'devel', 'setup.bash')),
    reason='needs bash and the built workspace (./scripts/setup.sh)')


def sourced(**user):
    env = {k: v for k, v in os.environ.items() if k not in NAMES}
    env.update(user)
    script = ('set -euo pipefail; . "$1"; '
              'for n in ROS_IP ROS_HOSTNAME ROS_MASTER_URI; do echo "$n=${!n-<unset>}"; done; '
              'echo "PATH0=${PATH%%:*}"; echo "PKG=$ROS_PACKAGE_PATH"; '
              'case "$-" in *u*) echo nounset=yes;; esac')
    out = subprocess.run(['bash', '-c', script, 'bash', ROS_ENV], env=env, check=True,
                         stdout=subprocess.PIPE, text=True).stdout
    return dict(line.split('=', 1) for line in out.split())


def test_loopback_when_the_user_set_nothing():
    got = sourced()
    assert got['ROS_IP'] == '127.0.0.1'
    assert got['ROS_HOSTNAME'] == '<unset>'
    # not the roslaunch hook's http://localhost:11311
    assert got['ROS_MASTER_URI'] == 'http://127.0.0.1:11311'
    assert got['PATH0'] == '/usr/bin'
    assert os.path.join(REPO, 'catkin_ws', 'src') in got['PKG'].split(':')
    assert got['nounset'] == 'yes'          # the caller's set -u survives


@pytest.mark.parametrize('user', [
    {'ROS_MASTER_URI': 'http://robot:11311'},
    {'ROS_IP': '192.168.1.20'},
    {'ROS_HOSTNAME': 'laptop.local'},
    {'ROS_MASTER_URI': 'http://robot:11311', 'ROS_IP': '192.168.1.20'},
])
def test_the_users_network_is_left_alone(user):
    got = sourced(**user)
    for name in NAMES:
        if name in user:
            assert got[name] == user[name], name
    # nothing added: ROS_HOSTNAME set by the user is not joined by a loopback ROS_IP
    assert got['ROS_IP'] == user.get('ROS_IP', '<unset>')
    assert got['ROS_HOSTNAME'] == user.get('ROS_HOSTNAME', '<unset>')
    if 'ROS_MASTER_URI' not in user:
        assert got['ROS_MASTER_URI'] == 'http://localhost:11311'    # ROS's own default
