"""LTC1661 dual DAC on SPI and the motor drivers' direction/stop GPIO lines of the robot, driven from steering_topic, failing safe."""
