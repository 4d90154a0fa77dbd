<?xml version="1.0"?>
<package format="3">
  <name>odometry_source</name>
  <version>0.1.0</version>
  <description>State estimation (Kalman filter, paper eqs. 6-9) and path-tracking control (Sliding Mode Control, paper eq. 5) publishing cmd_vel, odom and TF map -> base_link.</description>
  <maintainer email="p2p-nav@example.org">p2p_nav developers</maintainer>
  <license>MIT</license>
  <url type="repository">https://github.com/axelwillekens/Point-to-Point-Navigation</url>
  <author>Axel Willekens (original design)</author>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend condition="$ROS_PYTHON_VERSION == 3">python3-setuptools</buildtool_depend>
  <depend>dynamic_reconfigure</depend>
  <build_depend>message_generation</build_depend>
  <depend>std_msgs</depend>
  <build_export_depend>message_runtime</build_export_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>imu_driver</exec_depend>
  <exec_depend>point_creator</exec_depend>
  <exec_depend>reach_rs_driver</exec_depend>
  <exec_depend>p2p_nav_core</exec_depend>
  <exec_depend>p2p_nav_runtime</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rosbash</test_depend>
</package>
