<?xml version="1.0"?>
<package format="3">
  <name>drive_controller</name>
  <version>0.1.0</version>
  <description>Differential-drive kinematics: cmd_vel to left/right wheel speeds and LTC1661 DAC values on steering_topic, with command timeout and stop latch.</description>
  <maintainer email="p2p-nav@example.org">p2p_nav developers</maintainer>
  <license>MIT</license>
  <url type="repository">https://github.com/axelwillekens/Point-to-Point-Navigation</url>
  <author>Axel Willekens (original design)</author>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend condition="$ROS_PYTHON_VERSION == 3">python3-setuptools</buildtool_depend>
  <depend>dynamic_reconfigure</depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>p2p_nav_core</exec_depend>
  <exec_depend>p2p_nav_runtime</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>p2p_nav_testing</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>rosbash</test_depend>
</package>
