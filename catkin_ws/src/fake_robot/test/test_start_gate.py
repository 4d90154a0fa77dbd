"""What fake_robot's start gate reads from the master's system state (no master needed).

``advertised`` and ``subscribed_elsewhere`` take getSystemState()'s answer, a triple of
(publishers, subscribers, services), each a list of [name, [node, ...]]."""
from fake_robot.node import advertised, subscribed_elsewhere

STATE = (
    [['/fix', ['/reach_rs_driver']], ['/robot2/ground_truth', ['/robot2/fake_robot']],
     ['/gone', []]],                                       # a topic without publishers
    [['/robot2/ground_truth', ['/robot2/sim_monitor']], ['/robot3/ground_truth',
                                                          ['/robot3/sim_monitor']]],
    [['/point', ['/point_creator']],
     ['/odometry_source/set_parameters', ['/odometry_source']]],
)


def test_advertised_counts_topics_with_a_publisher_and_services():
    names = {'/fix', '/point', '/odometry_source/set_parameters', '/gone', '/Angle'}
    assert advertised(names, STATE) == {'/fix', '/point', '/odometry_source/set_parameters'}
    assert advertised({'/Angle'}, STATE) == set()
    assert advertised(set(), STATE) == set()


def test_a_master_that_did_not_answer_counts_nothing():
    assert advertised({'/fix'}, None) == set()
    assert subscribed_elsewhere({'/robot2/sim_monitor'}, None) == set()


def test_a_monitor_elsewhere_counts_once_its_ground_truth_has_a_publisher():
    got = subscribed_elsewhere({'/robot2/sim_monitor', '/robot3/sim_monitor'}, STATE)
    assert got == {'/robot2/sim_monitor'}       # /robot3/ground_truth has no publisher yet
