#!/usr/bin/env python3
"""multi_machine.test's laptop with a wrong address: ROS_HOSTNAME names a host nobody can
resolve, the classic one-way-topic setup.

It registers with the master (XML-RPC to the master's address: works), subscribes to
`odom` once the master lists its publisher (it connects out to the robot's publisher:
works) and publishes `stop_topic` true at 5 Hz (the robot would have to connect back to
this node's advertised address, which does not resolve: nothing arrives). What it
received and sent goes to the parameter server (~odom_count, ~stop_count), the one way it
can report.

It waits for `odom` because the master could not tell it about a publisher that comes
later (publisherUpdate goes to its address too): subscribed before the robot's nodes, it
would never receive anything. For the same reason it keeps wall time, not the sim's
/clock, whose publisher it never hears of.
"""
import time

import rosgraph
import rospy
from nav_msgs.msg import Odometry
from std_msgs.msg import Bool


def main():
    rospy.init_node('misconfigured_laptop')
    master = rosgraph.Master(rospy.get_name())
    odom = rospy.resolve_name('odom')
    while not rospy.is_shutdown() and odom not in dict(master.getPublishedTopics('/')):
        time.sleep(0.2)
    counts = {'odom': 0}

    def on_odom(_msg):
        counts['odom'] += 1

    rospy.Subscriber('odom', Odometry, on_odom, queue_size=10)
    pub = rospy.Publisher('stop_topic', Bool, queue_size=10)
    sent = 0
    while not rospy.is_shutdown():
        pub.publish(Bool(data=True))
        sent += 1
        rospy.set_param('~odom_count', counts['odom'])
        rospy.set_param('~stop_count', sent)
        time.sleep(0.2)


if __name__ == '__main__':
    main()
