cmake_minimum_required(VERSION 3.0.2)
project(p2p_nav)

find_package(catkin REQUIRED COMPONENTS roslaunch)
# src/p2p_nav: the closed loop set up from config/ (scripts/benchmark_controllers)
catkin_python_setup()
catkin_package()

# launch/, config/, rviz/ and data/ live here; the top-level folders of the repository are
# links to them, so `roslaunch p2p_nav x.launch` and `roslaunch launch/x.launch` reach the
# same file (and roslaunch-check finds the package of every launch file).
# robot.launch is checked in dry run: its real-IMU branch includes razor_imu_9dof, which
# is not packaged for Debian (install it from source on the robot).
file(GLOB _launch_files RELATIVE ${PROJECT_SOURCE_DIR} launch/*.launch)
foreach(_f ${_launch_files})
  if(_f STREQUAL "launch/robot.launch")
    roslaunch_add_file_check(${_f} USE_TEST_DEPENDENCIES IGNORE_UNSET_ARGS dry_run:=true)
  else()
    roslaunch_add_file_check(${_f} USE_TEST_DEPENDENCIES IGNORE_UNSET_ARGS)
  endif()
endforeach()

# The run recorder (launch/record.launch) and the fault campaign (launch/faults.launch).
catkin_install_python(PROGRAMS scripts/record_run scripts/fault_campaign scripts/rviz_track
  scripts/fleet_tracks scripts/rviz_fleet
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(DIRECTORY config data launch rviz
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  file(GLOB _rostests RELATIVE ${PROJECT_SOURCE_DIR} test/*.test)
  foreach(_t ${_rostests})
    add_rostest(${_t})
  endforeach()
endif()
