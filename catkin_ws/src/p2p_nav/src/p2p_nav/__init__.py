"""The bringup package's Python: the ROS-free closed loop set up as sim.launch sets up the graph."""
