"""The constants of sensor_msgs/NavSatStatus, NavSatFix and reach_rs_driver/GnssStatus, without ROS.

Written once for the parser (which maps GGA qualities to them), odometry_source's fix checks
and measure_gps_pos's log filter; reach_rs_driver's rostest compares them with the message
definitions.
"""
STATUS_NO_FIX = -1                  # NavSatStatus: no position
STATUS_FIX = 0                      # unaugmented fix
STATUS_SBAS_FIX = 1                 # satellite-based augmentation
STATUS_GBAS_FIX = 2                 # ground-based augmentation (RTK, as nmea_navsat_driver)
SERVICE_GPS = 1                     # NavSatStatus.service bit
COVARIANCE_TYPE_UNKNOWN = 0         # NavSatFix.position_covariance_type
COVARIANCE_TYPE_APPROXIMATED = 1
COVARIANCE_TYPE_DIAGONAL_KNOWN = 2
COVARIANCE_TYPE_KNOWN = 3

# reach_rs_driver/GnssStatus.fix_type: the receiver's own fix type (parse.FIX_TYPE_BY_QUALITY)
FIX_NONE = 'none'
FIX_SINGLE = 'single'
FIX_DGPS = 'dgps'
FIX_RTK_FIXED = 'rtk_fixed'
FIX_RTK_FLOAT = 'rtk_float'
FIX_DEAD_RECKONING = 'dead_reckoning'
FIX_OTHER = 'other'
