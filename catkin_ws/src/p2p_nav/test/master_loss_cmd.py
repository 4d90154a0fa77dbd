#!/usr/bin/env python3
"""Helper of rt_master_loss.py (not a test): publishes cmd_vel (geometry_msgs/Twist,
linear.x = ~speed_mps, default 0.3) every 0.05 s of wall time until it is killed."""
import time

import rospy
from geometry_msgs.msg import Twist


def main():
    rospy.init_node('master_loss_cmd')
    msg = Twist()
    msg.linear.x = float(rospy.get_param('~speed_mps', 0.3))
    pub = rospy.Publisher('cmd_vel', Twist, queue_size=1)
    while not rospy.is_shutdown():
        pub.publish(msg)
        time.sleep(0.05)


if __name__ == '__main__':
    main()
