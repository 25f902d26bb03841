cmake_minimum_required(VERSION 3.16)
project(pruning_description)

find_package(catkin REQUIRED)
if(CATKIN_ENABLE_TESTING)
  # kdl_parser and urdf bring orocos_kdl and urdfdom with them.
  find_package(catkin REQUIRED COMPONENTS kdl_parser rostest urdf)
  find_package(Eigen3 REQUIRED)
endif()
catkin_python_setup()
catkin_package()

catkin_install_python(PROGRAMS scripts/generate_urdf
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY config launch urdf DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  # The kinematics test reads the committed URDF straight from the source tree.
  catkin_add_gtest(${PROJECT_NAME}_kinematics_test test/kinematics_test.cpp)
  target_compile_definitions(${PROJECT_NAME}_kinematics_test PRIVATE
    PRUNING_URDF_PATH="${PROJECT_SOURCE_DIR}/urdf/ur5e_pruning.urdf")
  target_include_directories(${PROJECT_NAME}_kinematics_test SYSTEM PRIVATE
    ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIR})
  target_link_libraries(${PROJECT_NAME}_kinematics_test ${catkin_LIBRARIES} gtest_main)
  add_rostest(test/robot_state_publisher.test)
endif()
