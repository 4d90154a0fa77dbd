<?xml version="1.0"?>
<package format="3">
  <name>media_export</name>
  <version>0.1.0</version>
  <description>
    The placeholder package rviz asks rospack for at start (its Ogre media paths are
    exported through it). Debian's rviz does not ship it, so rviz printed
    "[rospack] Error: no such package media_export"; with this package on
    ROS_PACKAGE_PATH the lookup finds it and exports nothing. On Ubuntu with Noetic the
    system's ros-noetic-media-export does the same; this one shadows it harmlessly.
  </description>
  <maintainer email="p2p-nav@example.org">p2p_nav developers</maintainer>
  <license>MIT</license>

  <buildtool_depend>catkin</buildtool_depend>
</package>
