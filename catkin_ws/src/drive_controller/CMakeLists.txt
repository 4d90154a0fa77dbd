cmake_minimum_required(VERSION 3.0.2)
project(drive_controller)

find_package(catkin REQUIRED COMPONENTS dynamic_reconfigure)
catkin_python_setup()
# dac_max (the speed limit), allow_reverse, cmd_timeout_s, live (drive_controller.config.LIVE)
generate_dynamic_reconfigure_options(cfg/DriveController.cfg)

catkin_package(CATKIN_DEPENDS dynamic_reconfigure)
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
