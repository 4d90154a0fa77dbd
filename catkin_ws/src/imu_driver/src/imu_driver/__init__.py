"""Heading service Angle (imu_driver/Angle): yaw and turn rate from the sensor_msgs/Imu of the Razor 9DoF IMU."""
