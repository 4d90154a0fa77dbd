<?xml version="1.0"?>
<package format="3">
  <name>ntrip_client</name>
  <version>0.1.0</version>
  <description>NTRIP client: RTCM 3 corrections from an NTRIP caster (v1 or v2, GGA for VRS mount points) to a GNSS receiver that does not fetch its own, on serial or TCP.</description>
  <maintainer email="p2p-nav@example.org">p2p_nav developers</maintainer>
  <license>MIT</license>
  <url type="repository">https://github.com/axelwillekens/Point-to-Point-Navigation</url>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend condition="$ROS_PYTHON_VERSION == 3">python3-setuptools</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>p2p_nav_core</exec_depend>
  <exec_depend>p2p_nav_runtime</exec_depend>
  <exec_depend>python3-serial</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>p2p_nav_testing</test_depend>
  <test_depend>diagnostic_msgs</test_depend>
  <test_depend>rosbash</test_depend>
</package>
