cmake_minimum_required(VERSION 3.16)
project(pruning_description)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# kdl_parser brings orocos_kdl and urdfdom with it; xmlrpcpp is the parameter tree's type.
find_package(catkin REQUIRED COMPONENTS kdl_parser xmlrpcpp)
find_package(Eigen3 REQUIRED)
find_package(orocos_kdl REQUIRED)
find_package(urdfdom REQUIRED)
find_package(yaml-cpp REQUIRED)
catkin_python_setup()
catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${PROJECT_NAME}
  CATKIN_DEPENDS kdl_parser xmlrpcpp
  DEPENDS EIGEN3 orocos_kdl urdfdom)

include_directories(include)
include_directories(SYSTEM ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIR} ${orocos_kdl_INCLUDE_DIRS}
  ${urdfdom_INCLUDE_DIRS})

# ROS-free C++ core shared by the simulator and the servo: the arm's kinematics from the URDF,
# Eigen <-> KDL frames, the camera intrinsics type, the cut plane and the blade's alignment with
# it, the parameter reader and its YAML loader.
add_library(${PROJECT_NAME}
  src/arm_kinematics.cpp
  src/cut_plane.cpp
  src/eigen_kdl.cpp
  src/param_reader.cpp
  src/yaml_params.cpp)
target_link_libraries(${PROJECT_NAME} PUBLIC ${catkin_LIBRARIES} ${orocos_kdl_LIBRARIES}
  ${urdfdom_LIBRARIES} PRIVATE ${YAML_CPP_LIBRARIES})
target_compile_options(${PROJECT_NAME} PRIVATE -Wall -Wextra)

catkin_install_python(PROGRAMS scripts/generate_urdf
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(TARGETS ${PROJECT_NAME}
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY config launch urdf DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  # The tests read the committed URDF and YAML files straight from the source tree.
  catkin_add_gtest(${PROJECT_NAME}_kinematics_test test/kinematics_test.cpp test/param_reader_test.cpp)
  target_compile_definitions(${PROJECT_NAME}_kinematics_test PRIVATE
    PRUNING_URDF_PATH="${PROJECT_SOURCE_DIR}/urdf/ur5e_pruning.urdf")
  target_link_libraries(${PROJECT_NAME}_kinematics_test ${PROJECT_NAME} gtest_main)
  add_rostest(test/robot_state_publisher.test)
endif()
