cmake_minimum_required(VERSION 3.0.2)
project(fake_robot)

find_package(catkin REQUIRED)
catkin_python_setup()

catkin_package()
catkin_install_python(PROGRAMS scripts/${PROJECT_NAME} scripts/sim_monitor scripts/fleet_monitor
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  # Every test/*.test is a rostest (unit tests are pytest: see ./scripts/test.sh).
  file(GLOB _rostests RELATIVE ${PROJECT_SOURCE_DIR} test/*.test)
  foreach(_t ${_rostests})
    add_rostest(${_t})
  endforeach()
endif()
