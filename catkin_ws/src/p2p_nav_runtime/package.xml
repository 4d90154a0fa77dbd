<?xml version="1.0"?>
<package format="3">
  <name>p2p_nav_runtime</name>
  <version>0.1.0</version>
  <description>What every p2p_nav node shares of ROS: validated parameter reading, the master watch, a service call with a timeout, the guarded timer and the one node runner (init, construct, spin, safe output on shutdown, documented exit codes).</description>
  <maintainer email="p2p-nav@example.org">p2p_nav developers</maintainer>
  <license>MIT</license>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend condition="$ROS_PYTHON_VERSION == 3">python3-setuptools</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>diagnostic_updater</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>dynamic_reconfigure</exec_depend>
  <exec_depend>rosgraph</exec_depend>
  <exec_depend>p2p_nav_core</exec_depend>
  <test_depend>python3-pytest</test_depend>
</package>
