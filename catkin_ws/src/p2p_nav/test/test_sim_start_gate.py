"""The start gate of sim.launch (fake_robot ~wait_for_advertised) names what its graph has.

A name that no node of the launch advertises would hold the clock at the start for
~wait_for_subscribers_s (10 s of wall time) and then start without the gate. The launch
files are read by roslaunch's own loader, with no master (as in test_defaults)."""
import pathlib

import pytest

LAUNCH = pathlib.Path(__file__).resolve().parents[1] / 'launch'

# Who advertises what the gate waits for (besides <node>/set_parameters: that node's
# dynamic_reconfigure server).
ADVERTISED_BY = {'fix': 'reach_rs_driver', 'Angle': 'imu_driver', 'point': 'point_creator',
                 'sim_ready': 'fake_robot'}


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
    """The node that advertises the resolved topic or service ``name``.

    ns/X for ns/X/set_parameters (X's dynamic_reconfigure server), else from ADVERTISED_BY."""
    head, _, last = name.rpartition('/')
    if last == 'set_parameters':
        return head
    assert last in ADVERTISED_BY, f'the start gate waits for {name}: who advertises it?'
    return f'{head}/{ADVERTISED_BY[last]}'


def gate(nodes, params):
    """Each fake_robot's (full name, resolved wait_for_advertised, wait_for_gps_client)."""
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
def test_every_name_the_start_waits_for_has_a_node_that_advertises_it(launch, argv,
                                                                      tmp_path):
    if launch == 'fleet.launch':                # where its fleet_tracks writes the tracks
        argv = argv + [f'track_dir:={tmp_path}']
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
    if launch == 'fleet.launch':       # the clock owner waits for every other robot's gate
        owner = dict((f, n) for f, n, _ in gates)['/robot1/fake_robot']
        assert '/robot1/odometry_source/set_parameters' in owner, owner
        for k in (2, 3):
            assert f'/robot{k}/sim_ready' in owner, owner
        for k in (1, 2, 3):     # no robot gives up its gate before the owner: 10 + 3 n s
            assert params[f'/robot{k}/fake_robot/wait_for_subscribers_s'] == 19.0


def test_the_gate_covers_the_motion_chain():
    """The gate waits for every node whose output starts the motion.

    Without the autopilot there is no point_creator or odometry_source to wait for."""
    _, names, _ = gate(*load('sim.launch'))[0]
    assert {advertiser(n) for n in names} == {
        '/reach_rs_driver', '/imu_driver', '/point_creator', '/odometry_source',
        '/drive_controller'}
    _, names, _ = gate(*load('sim.launch', ['autopilot:=false']))[0]
    assert {advertiser(n) for n in names} == {'/reach_rs_driver', '/imu_driver',
                                               '/drive_controller'}


# The line of each node's source that advertises the name the gate waits for (a rename
# there must be made in sim.launch too).
SOURCES = LAUNCH.parents[1]


@pytest.mark.parametrize('node, advertises', [
    ('reach_rs_driver', "Publisher('fix'"),
    ('imu_driver', "Service('Angle'"),
    ('point_creator', "Service('point'"),
    ('odometry_source', 'StrictServer('),
    ('drive_controller', 'StrictServer('),
    ('fake_robot', "Publisher('sim_ready'"),
])
def test_the_nodes_advertise_those_names(node, advertises):
    """Each name the gate waits for is still advertised by its node's source."""
    text = (SOURCES / node / 'src' / node / 'node.py').read_text()
    assert advertises in text, f'{node}/node.py no longer has {advertises}'
