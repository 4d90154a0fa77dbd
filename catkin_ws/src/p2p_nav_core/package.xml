<?xml version="1.0"?>
<package format="3">
  <name>p2p_nav_core</name>
  <version>0.1.0</version>
  <description>ROS-free core library of p2p_nav: geodesy, waypoints, polylines, Kalman filter, controllers, kinematics, DAC, NMEA parsing and run evaluation. Pure functions and small classes, unit-tested with pytest.</description>
  <maintainer email="p2p-nav@example.org">p2p_nav developers</maintainer>
  <license>MIT</license>
  <url type="repository">https://github.com/axelwillekens/Point-to-Point-Navigation</url>
  <author>Axel Willekens (original design)</author>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend condition="$ROS_PYTHON_VERSION == 3">python3-setuptools</buildtool_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-pyproj</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-shapely</exec_depend>
  <!-- filterpy: test_kalman checks estimation/kalman.py's predict and update against it.
       Packaged by neither Debian nor Ubuntu: scripts/deps.py resolves the key to the pinned
       PyPI requirement of scripts/requirements-pip.txt. -->
  <test_depend>python3-filterpy</test_depend>
  <!-- control/mpc.py: OSQP (pinned from PyPI: packaged by neither Debian nor Ubuntu 20.04)
       and scipy.sparse for its matrices. jinja2 and joblib are osqp's own requirements
       (osqp imports jinja2 on import): declared so that they come from apt, and pip, which
       setup.sh runs with dependencies, finds them installed and adds osqp alone. -->
  <exec_depend>python3-osqp</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-jinja2</exec_depend>
  <exec_depend>python3-joblib</exec_depend>
  <!-- rosbag is imported lazily, only to read recorded runs. -->
  <exec_depend>rosbag</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>genpy</test_depend>
  <test_depend>dynamic_reconfigure</test_depend>
  <test_depend>std_msgs</test_depend>
  <test_depend>geometry_msgs</test_depend>
  <test_depend>sensor_msgs</test_depend>
  <test_depend>nav_msgs</test_depend>
</package>
