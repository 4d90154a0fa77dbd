"""Differential-drive kinematics: cmd_vel to left/right wheel speeds and LTC1661 DAC values on steering_topic, with command timeout and stop latch."""
