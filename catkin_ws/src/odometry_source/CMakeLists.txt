cmake_minimum_required(VERSION 3.0.2)
project(odometry_source)

find_package(catkin REQUIRED COMPONENTS dynamic_reconfigure message_generation std_msgs)
catkin_python_setup()
add_message_files(FILES RunStatus.msg)
generate_messages(DEPENDENCIES std_msgs)
# the controller and its gains, live (generated from p2p_nav_core.control's controllers)
generate_dynamic_reconfigure_options(cfg/OdometrySource.cfg)

catkin_package(CATKIN_DEPENDS dynamic_reconfigure message_runtime std_msgs)
catkin_install_python(PROGRAMS scripts/${PROJECT_NAME}
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  # Every test/*.test is a rostest (unit tests are pytest: see ./scripts/test.sh).
  file(GLOB _rostests RELATIVE ${PROJECT_SOURCE_DIR} test/*.test)
  foreach(_t ${_rostests})
    add_rostest(${_t})
  endforeach()
endif()
