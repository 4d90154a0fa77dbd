"""The ROS runtime of the p2p_nav nodes (rospy): parameters, master watch, timed service, node runner."""
