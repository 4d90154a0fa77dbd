<?xml version="1.0"?>
<package format="3">
  <name>p2p_nav</name>
  <version>0.1.0</version>
  <description>Bringup of p2p_nav, GPS + IMU point-to-point navigation for small field robots: launch files, configuration, rviz layout, example tracks and the graph-level rostests.</description>
  <maintainer email="p2p-nav@example.org">p2p_nav developers</maintainer>
  <license>MIT</license>
  <url type="repository">https://github.com/axelwillekens/Point-to-Point-Navigation</url>
  <author>Axel Willekens (original design)</author>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend condition="$ROS_PYTHON_VERSION == 3">python3-setuptools</buildtool_depend>
  <build_depend>roslaunch</build_depend>

  <exec_depend>p2p_nav_core</exec_depend>
  <exec_depend>p2p_nav_runtime</exec_depend>
  <exec_depend>reach_rs_driver</exec_depend>
  <exec_depend>imu_driver</exec_depend>
  <exec_depend>point_creator</exec_depend>
  <exec_depend>odometry_source</exec_depend>
  <exec_depend>drive_controller</exec_depend>
  <exec_depend>motor_driver</exec_depend>
  <exec_depend>keyboard_steering</exec_depend>
  <exec_depend>measure_gps_pos</exec_depend>
  <exec_depend>ntrip_client</exec_depend>
  <exec_depend>fake_robot</exec_depend>
  <exec_depend>roslaunch</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>rosgraph</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rosmaster</exec_depend>
  <exec_depend>p2p_nav_testing</exec_depend>
  <exec_depend>roslib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>p2p_nav_testing</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>rosnode</test_depend>
  <test_depend>rosgraph_msgs</test_depend>
  <test_depend>tf2_msgs</test_depend>
  <test_depend>python3-rospkg</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>rosmaster</test_depend>
  <test_depend>rospack</test_depend>
  <test_depend>rosbash</test_depend>
  <test_depend>dynamic_reconfigure</test_depend>
</package>
