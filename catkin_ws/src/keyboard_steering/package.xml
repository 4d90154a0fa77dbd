<?xml version="1.0"?>
<package format="3">
  <name>keyboard_steering</name>
  <version>0.1.0</version>
  <description>Drive the robot by keyboard (the authors' keys and the arrow keys) over the autopilot: teleop_cmd_vel and teleop_lock for drive_controller.</description>
  <maintainer email="p2p-nav@example.org">p2p_nav developers</maintainer>
  <license>MIT</license>
  <url type="repository">https://github.com/axelwillekens/Point-to-Point-Navigation</url>
  <author>Axel Willekens (original design)</author>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend condition="$ROS_PYTHON_VERSION == 3">python3-setuptools</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>p2p_nav_runtime</exec_depend>
  <exec_depend>p2p_nav_core</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>python3-pytest</test_depend>
</package>
