"""Simulation: the robot plant with its GPS and IMU models and faults (fake_robot), the
ROS-free closed loop over the nodes' code (closed_loop) and the paper's Simulink study."""
