"""State estimation (Kalman filter, paper eqs. 6-9) and path-tracking control (Sliding Mode Control, paper eq. 5) publishing cmd_vel, odom and TF map -> base_link."""
