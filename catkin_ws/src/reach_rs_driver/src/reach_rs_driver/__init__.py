"""Emlid Reach RTK-GPS driver: NMEA over TCP or serial to sensor_msgs/NavSatFix (fix), geometry_msgs/TwistStamped (vel) and sensor_msgs/TimeReference (time_reference)."""
