"""Simulation: the robot plant with its GPS and IMU models and faults (fake_robot), and the paper's Simulink study."""
