<?xml version="1.0"?>
<package format="3">
  <name>p2p_nav_testing</name>
  <version>0.1.0</version>
  <description>Test-only code of p2p_nav: a ROS clock owned by a test (sim_clock), the rostest harness the node tests share, the sim checkers of the graph tests and the fault campaign.</description>
  <maintainer email="p2p-nav@example.org">p2p_nav developers</maintainer>
  <license>MIT</license>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend condition="$ROS_PYTHON_VERSION == 3">python3-setuptools</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>p2p_nav_core</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rosgraph</exec_depend>
  <!-- sim_runs starts whole runs: roscore and roslaunch -->
  <exec_depend>roslaunch</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>keyboard_steering</exec_depend>
  <exec_depend>rosbash</exec_depend>
  <test_depend>python3-pytest</test_depend>
</package>
