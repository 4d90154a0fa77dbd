cmake_minimum_required(VERSION 3.0.2)
project(point_creator)

find_package(catkin REQUIRED COMPONENTS dynamic_reconfigure message_generation)
catkin_python_setup()
add_service_files(FILES GetPoint.srv)
generate_messages()
# arrlength, d_switch, d_e_switch, live (generated from point_creator.config.LIVE)
generate_dynamic_reconfigure_options(cfg/PointCreator.cfg)

catkin_package(CATKIN_DEPENDS dynamic_reconfigure message_runtime)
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
