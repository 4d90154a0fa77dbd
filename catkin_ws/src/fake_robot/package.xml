<?xml version="1.0"?>
<package format="3">
  <name>fake_robot</name>
  <version>0.1.0</version>
  <description>Hardware stand-in for simulation: differential-drive plant driven by the DAC values, Reach-like NMEA over TCP, Razor-like IMU, ground truth, sim clock; and sim_monitor, which ends a sim run and reports its cross-track error.</description>
  <maintainer email="p2p-nav@example.org">p2p_nav developers</maintainer>
  <license>MIT</license>
  <url type="repository">https://github.com/axelwillekens/Point-to-Point-Navigation</url>
  <author>Axel Willekens (original design)</author>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend condition="$ROS_PYTHON_VERSION == 3">python3-setuptools</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>p2p_nav_core</exec_depend>
  <exec_depend>p2p_nav_runtime</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>p2p_nav_testing</test_depend>
</package>
