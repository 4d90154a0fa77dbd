<?xml version="1.0"?>
<package format="3">
  <name>reach_rs_driver</name>
  <version>0.1.0</version>
  <description>Emlid Reach RTK-GPS driver: NMEA over TCP or serial to sensor_msgs/NavSatFix (fix, its covariance from GST when sent), reach_rs_driver/GnssStatus (gnss_status: the fix type RTK fixed / float, satellites, HDOP, age of corrections), geometry_msgs/TwistStamped (vel) and sensor_msgs/TimeReference (time_reference).</description>
  <maintainer email="p2p-nav@example.org">p2p_nav developers</maintainer>
  <license>MIT</license>
  <url type="repository">https://github.com/axelwillekens/Point-to-Point-Navigation</url>
  <author>Axel Willekens (original design)</author>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend condition="$ROS_PYTHON_VERSION == 3">python3-setuptools</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>std_msgs</depend>
  <build_export_depend>message_runtime</build_export_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>p2p_nav_core</exec_depend>
  <exec_depend>p2p_nav_runtime</exec_depend>
  <exec_depend>python3-serial</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>rosgraph_msgs</test_depend>
  <test_depend>rosbash</test_depend>
</package>
