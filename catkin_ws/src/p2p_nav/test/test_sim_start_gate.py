"""sim.launch's start gate (fake_robot ~wait_for_advertised) names only what the graph it
starts advertises: a name nobody advertises would hold the clock at the start for
~wait_for_subscribers_s (10 s of wall time) and then start without the gate. Loaded by
roslaunch's own loader, no master (as test_defaults)."""
import pathlib

import pytest

LAUNCH = pathlib.Path(__file__).resolve().parents[1] / 'launch'

# Who advertises what the gate waits for, at the end of its start-up.
ADVERTISED_BY = {'fix': 'reach_rs_driver', 'Angle': 'imu_driver', 'point': 'point_creator'}


def load(launch, argv=()):
    """The nodes (namespace + name) and parameters a launch file gives."""
    xmlloader = pytest.importorskip('roslaunch.xmlloader')
    from roslaunch.config import ROSLaunchConfig
    cfg = ROSLaunchConfig()
    xmlloader.XmlLoader().load(str(LAUNCH / launch), cfg, argv=[launch] + list(argv),
                               verbose=False)
    nodes = {(n.namespace.rstrip('/') + '/' + n.name) for n in cfg.nodes}
    return nodes, {k: p.value for k, p in cfg.params.items()}


def advertiser(name):
    """The node that advertises the resolved topic/service ``name``: ns/X for
    ns/X/parameter_updates (its dynamic_reconfigure server), else ADVERTISED_BY."""
    head, _, last = name.rpartition('/')
    if last == 'parameter_updates':
        return head
    return f'{head}/{ADVERTISED_BY[last]}'


def gate(nodes, params):
    """(fake_robot's full name, [resolved wait_for_advertised names]) for each fake_robot."""
    out = []
    for node in sorted(n for n in nodes if n.endswith('/fake_robot')):
        ns = node[:-len('/fake_robot')]
        names = params.get(f'{node}/wait_for_advertised') or []
        out.append((node, [n if n.startswith('/') else f'{ns}/{n}' for n in names],
                    params.get(f'{node}/wait_for_gps_client')))
    return out


@pytest.mark.parametrize('launch, argv', [
    ('sim.launch', []),
    ('sim.launch', ['autopilot:=false']),
    ('sim.launch', ['motor_driver:=true', 'respawn:=true', 'input:=cmd_vel']),
    ('sim.launch', ['ns:=robot7']),
    ('teach.launch', ['sim:=true']),
    ('fleet.launch', ['n:=3']),
])
def test_every_name_the_start_waits_for_has_a_node_that_advertises_it(launch, argv):
    nodes, params = load(launch, argv)
    gates = gate(nodes, params)
    assert gates, f'{launch} {argv}: no fake_robot'
    for fake_robot, names, gps_client in gates:
        assert names, f'{fake_robot}: waits for nothing to be advertised'
        assert gps_client is True, f'{fake_robot}: does not wait for its GPS driver'
        for name in names:
            assert advertiser(name) in nodes, (
                f'{launch} {argv}: {fake_robot} waits for {name}, which no node of the '
                f'launch advertises ({advertiser(name)} is not started)')
    if launch == 'fleet.launch':                # the clock owner waits for every robot
        owner = dict((f, n) for f, n, _ in gates)['/robot1/fake_robot']
        for k in (1, 2, 3):
            assert f'/robot{k}/odometry_source/parameter_updates' in owner, owner


def test_the_gate_covers_the_motion_chain():
    """With the autopilot, the nodes whose output starts the motion are all waited for;
    without it, there is no point_creator or odometry_source to wait for."""
    _, names, _ = gate(*load('sim.launch'))[0]
    assert {advertiser(n) for n in names} == {
        '/reach_rs_driver', '/imu_driver', '/point_creator', '/odometry_source',
        '/drive_controller'}
    _, names, _ = gate(*load('sim.launch', ['autopilot:=false']))[0]
    assert {advertiser(n) for n in names} == {'/reach_rs_driver', '/imu_driver',
                                               '/drive_controller'}


# What in each node's start-up advertises the name (its source), and what must come after
# it there: nothing the first motion needs.
SOURCES = LAUNCH.parents[1]


@pytest.mark.parametrize('node, advertises', [
    ('reach_rs_driver', "Publisher('fix'"),
    ('imu_driver', "Service('Angle'"),
    ('point_creator', "Service('point'"),
    ('odometry_source', 'StrictServer('),
    ('drive_controller', 'StrictServer('),
])
def test_the_nodes_advertise_those_names(node, advertises):
    text = (SOURCES / node / 'src' / node / 'node.py').read_text()
    assert advertises in text, f'{node}/node.py no longer has {advertises}'
