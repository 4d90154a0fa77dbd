cmake_minimum_required(VERSION 3.0.2)
project(p2p_nav)

find_package(catkin REQUIRED COMPONENTS roslaunch)
catkin_package()

# launch/, config/, rviz/ and data/ are links to the top-level folders of the repository,
# so `roslaunch p2p_nav x.launch` and `roslaunch launch/x.launch` reach the same file.
file(GLOB _launch_files RELATIVE ${PROJECT_SOURCE_DIR} launch/*.launch)
foreach(_f ${_launch_files})
  roslaunch_add_file_check(${_f} USE_TEST_DEPENDENCIES IGNORE_UNSET_ARGS)
endforeach()

# The run recorder used by launch/record.launch.
catkin_install_python(PROGRAMS scripts/record_run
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
