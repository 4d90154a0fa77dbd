cmake_minimum_required(VERSION 3.0.2)
project(reach_rs_driver)

find_package(catkin REQUIRED COMPONENTS message_generation std_msgs)
catkin_python_setup()
# the receiver's own fix type, satellites, HDOP and age of corrections (gnss_status)
add_message_files(FILES GnssStatus.msg)
generate_messages(DEPENDENCIES std_msgs)

catkin_package(CATKIN_DEPENDS message_runtime std_msgs)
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
