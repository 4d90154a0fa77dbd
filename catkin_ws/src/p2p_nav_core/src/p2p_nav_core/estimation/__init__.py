"""State estimation of odometry_source: the Kalman filter (eqs. 6-9), the IMU heading, the checks of GPS measurements and the fix gate."""
